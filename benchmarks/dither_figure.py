"""One plant's standstill window with and without the MPC's standstill dither, side by side.

    python benchmarks/dither_figure.py RUN_WITHOUT RUN_WITH docs/figures/estimator/dither.png [--window extended]

Both runs must be of the same plant and sensors (a sweep's two variants at one draw). Per run, over the window
and the 50 ms before it: the load's error, the commands of both motors, and each motor's angle in encoder codes
with its true rate (a motor held by stiction has a rate of exactly zero), so that what the dither does to the
stuck phases and to the encoder's code edges can be seen.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import cosim

LEAD_S = 0.05


def _window(run, name: str) -> tuple[float, float]:
    for s in run.summary["specs"]:
        if s["name"] == f"abs_error_{name}":
            return tuple(s["window"])
    raise SystemExit(f"{run.path}: no spec abs_error_{name}")


def draw(without, with_, out: Path, window: str = "extended") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t0, t1 = _window(without, window)
    q = 2 * np.pi / 2 ** int(cosim.load_scenario(without.scenario).sensors.encoder_bits)
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True, sharey="row")
    for col, (run, title) in enumerate(((without, "without dither"), (with_, "with dither"))):
        ts = run.timeseries
        t = ts["t"].to_numpy()
        m = (t >= t0 - LEAD_S) & (t <= t1)
        worst = max(s["value"] for s in run.summary["specs"] if s["name"] == f"abs_error_{window}")
        ax = axes[0, col]
        ax.plot(t[m], ts["e_abs"].to_numpy()[m] * 1e6, lw=0.8)
        ax.axhline(10.0, color="k", ls="--", lw=0.7)
        ax.axvline(t0, color="0.6", lw=0.7)
        ax.set_title(f"{title}: worst {worst * 1e6:.1f} um")
        ax.set_ylabel("load error [um]")
        ax = axes[1, col]
        for i in (1, 2):
            ax.plot(t[m], ts[f"u{i}"].to_numpy()[m], lw=0.5, label=f"u{i}")
        ax.set_ylabel("command [V]")
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[2, col]
        for i in (1, 2):
            codes = (ts[f"theta_m{i}"].to_numpy()[m] - ts[f"theta_m{i}"].to_numpy()[m][0]) / q
            stuck = ts[f"dtheta_m{i}"].to_numpy()[m] == 0.0
            ax.plot(t[m], codes, lw=0.8, label=f"motor {i} (stuck {100 * stuck.mean():.0f} %)")
        ax.set_ylabel("motor angle [codes]")
        ax.set_xlabel("t [s]")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{window} window: {Path(without.path).name} and {Path(with_.path).name}", fontsize=9)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("without")
    ap.add_argument("with_", metavar="with")
    ap.add_argument("out", type=Path)
    ap.add_argument("--window", default="extended", choices=("extended", "retracted"))
    a = ap.parse_args(argv)
    print(draw(cosim.load_run(a.without), cosim.load_run(a.with_), a.out, a.window))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
