"""What the UKF gets wrong on a sweep's failing runs: its error against the motors' stick-slip, per window.

    python benchmarks/estimator_diagnosis.py results/robustness --variant mpc_ukf_identified_friction \
        [--all] [--figures docs/figures/estimator]

For every run of the variant that fails a window spec (every run with ``--all``), per window of an ``e_abs``
spec: the true worst load error, the load error the estimate of the arm angles alone makes at that sample
(``|p(theta_hat) - p(theta)|``), the fraction of the window each motor is held by stiction, each motor's mode
and last event (stick, breakaway, reversal) before the worst sample, and the estimate's mean load error while
both, one or neither motor sticks (:mod:`cosim.results.estimation`). ``--figures``: one figure per failing
run, around its worst window.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

import cosim
from cosim.results.estimation import diagnose_window, estimate_load_error, motor_events
from cosim.results.metrics import sample_rows


def _um(v: float) -> str:
    return f"{v * 1e6:.1f}"


def _event(e) -> str:
    return "-" if e is None else f"{e[0]} {e[1]:.3f}"


def _figure(run, d, path: Path, title: str) -> None:
    from cosim.results.figures import plt_module

    ts, ctrl = run.timeseries, run.controller
    tc = ctrl["t"].to_numpy()
    rows = sample_rows(ts, tc)
    lo, hi = d.window[0] - 0.4, d.window[1]
    sel = (tc >= lo) & (tc <= hi)
    p = cosim.load_scenario(run.scenario).plant.parameters
    L, E = p.get("L", 0.30), p.get("E", 0.25)
    theta = ts[["theta1", "theta2"]].to_numpy()[rows]
    e_est = estimate_load_error(ctrl[["xhat_0", "xhat_1"]].to_numpy(), theta, L, E)
    plt = plt_module()
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, constrained_layout=True)
    ax = axes[0]
    ax.plot(tc[sel], ts["e_abs"].to_numpy()[rows][sel] * 1e6, lw=0.9, label="true load error e_abs")
    ax.plot(tc[sel], e_est[sel] * 1e6, lw=0.9, label="load error of the arm estimate |p(theta_hat) - p(theta)|")
    ax.axhline(10, color="k", ls="--", lw=0.8, label="spec 10 um")
    ax.axvspan(*d.window, color="0.9", zorder=0)
    ax.set_ylabel("[um]")
    ax.legend(fontsize=7, loc="upper left")
    for m in range(2):
        v = ts[f"dtheta_m{m + 1}"].to_numpy()[rows]
        ev = motor_events(tc, v)
        axes[1].plot(tc[sel], v[sel], lw=0.8, label=f"motor {m + 1} (true)")
        axes[1].plot(tc[sel], ctrl[f"xhat_{6 + m}"].to_numpy()[sel], lw=0.6, ls=":", label=f"motor {m + 1} (estimate)")
        stuck = ev.stuck & sel
        axes[1].fill_between(tc, m * 0.5 - 1.5, m * 0.5 - 1.1, where=stuck, step="mid", alpha=0.5,
                             label=f"motor {m + 1} stuck")  # fmt: skip
        q = 2 * np.pi / 2 ** run.scenario["sensors"]["encoder_bits"]
        err = (ctrl[f"xhat_{2 + m}"].to_numpy() - ts[f"theta_m{m + 1}"].to_numpy()[rows]) / q
        axes[2].plot(tc[sel], err[sel], lw=0.8, label=f"motor {m + 1} angle")
        arm = n_m = 80.0
        err_arm = (ctrl[f"xhat_{m}"].to_numpy() - theta[:, m]) * arm / q
        axes[2].plot(tc[sel], err_arm[sel], lw=0.8, ls="--", label=f"arm {m + 1} angle x n ({n_m:g})")
    axes[1].set_ylabel("motor rate [rad/s]")
    axes[1].set_ylim(-2, 2)
    axes[1].legend(fontsize=7, ncol=3, loc="upper left")
    axes[2].set_ylabel("estimate error [codes]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(fontsize=7, ncol=2, loc="upper left")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=72)  # small: one figure per failing run goes into the docs
    plt.close(fig)
    print(f"wrote {path}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--variant", default=None, help="the sweep's variant (default: every run)")
    ap.add_argument("--all", action="store_true", help="every run, not only the failing ones")
    ap.add_argument("--by-variant", action="store_true", help="a summary per variant and window instead")
    ap.add_argument("--figures", type=Path, default=None, help="folder for one figure per failing run")
    a = ap.parse_args()
    table = pd.read_parquet(a.sweep / "sweep.parquet")
    if a.variant is not None:
        table = table[table["variant"] == a.variant]
    keys = [c for c in table.columns if c.startswith(("plant.parameters.", "sensors."))]
    lines = ["| run | plant | window | true worst [um] | estimate's load error there | estimate's worst | stuck m1, m2 "
             "| modes at worst | last events m1; m2 | estimate's mean: both stuck / one / none [um] "
             "| breakaways m1, m2 | command RMS m1, m2 [mV] | arm rate RMS 1, 2 [mrad/s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    rows = []
    for _, row in table.iterrows():
        run = cosim.load_run(a.sweep / row["run"])
        specs = [s for s in run.summary["specs"] if s.get("window") and s["signal"] == "e_abs"
                 and (a.all or a.by_variant or not s["passed"])]  # fmt: skip
        plant = ", ".join(f"{k.split('.')[-1]} {row[k]:.3g}" for k in keys)
        stem = f"draw{int(row['draw'])}" if "draw" in row and not pd.isna(row["draw"]) else row["run"]
        worst = None
        for s in specs:
            d = diagnose_window(run, s["name"], tuple(s["window"]))
            rows.append({"variant": row["variant"], "window": d.name, "e": d.e_abs_max, "stuck": np.mean(d.stuck),
                         "breakaways": np.mean(d.breakaways), "u": np.mean(d.u_rms),
                         "ring": np.mean(d.arm_rate_rms)})  # fmt: skip
            m = " / ".join(_um(d.by_mode[k]) if k in d.by_mode else "-"
                           for k in ("both stuck", "one stuck", "both sliding"))  # fmt: skip
            lines.append(f"| {stem} | {plant} | {d.name} | {_um(d.e_abs_max)} | {_um(d.e_est_at_worst)} | "
                         f"{_um(d.e_est_max)} | {d.stuck[0]:.0%}, {d.stuck[1]:.0%} | {', '.join(d.mode_at_worst)} | "
                         f"{_event(d.last_event[0])}; {_event(d.last_event[1])} | {m} | "
                         f"{d.breakaways[0]}, {d.breakaways[1]} | {d.u_rms[0] * 1e3:.1f}, {d.u_rms[1] * 1e3:.1f} | "
                         f"{d.arm_rate_rms[0] * 1e3:.2f}, {d.arm_rate_rms[1] * 1e3:.2f} |")  # fmt: skip
            if worst is None or d.e_abs_max > worst.e_abs_max:
                worst = d
        if a.figures is not None and worst is not None and not row["passed"]:
            _figure(run, worst, a.figures / f"{stem}.png", f"{stem} ({plant}): {worst.name}")
    if a.by_variant:
        g = pd.DataFrame(rows).groupby(["window", "variant"], sort=False)
        out = ["| window | variant | runs | worst [um] | mean [um] | motors stuck | breakaways per motor "
               "| command RMS [mV] | arm rate RMS [mrad/s] |", "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
        for (w, v), p in g:
            out.append(f"| {w} | {v} | {len(p)} | {_um(p.e.max())} | {_um(p.e.mean())} | {p.stuck.mean():.0%} | "
                       f"{p.breakaways.mean():.0f} | {p.u.mean() * 1e3:.1f} | {p.ring.mean() * 1e3:.2f} |")  # fmt: skip
        lines = out
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
