"""Where the four-axis pick and place loses its dwell: the hand, the wrist motor and the shared amplifier.

    python benchmarks/scara4_hand.py results/scara4_offsets --variant ukf [--all] \
        [--figure RUN_DIR docs/figures/scara4_pick_place/hand_miss.png]

For every run of the variant that fails a dwell's x-y spec (every run with ``--all``), per x-y window: the worst
load error and the part of it the hand's angle makes (``E |e_hand|`` at that sample); the estimate's error of the
hand's angle, as an rms over the window and the 50 ms before it; how much of those 50 ms and of the window motor
4 was held by stiction (its true rate exactly zero) and was served (its command non-zero: an unserved motor gets
exactly 0 V); and the longest run of samples in which the lift had the shared amplifier. ``--figure``: one run's
hand, wrist motor and commands around its worst dwell.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

import cosim
from cosim.results.metrics import sample_rows
from fmu_plant.model.scara4 import Scara4Params

LEAD_S = 0.05  # the end of the descent, where the lift decelerates the carriage and holds the amplifier


def _lever(run) -> float:
    """The load's lever ``E`` from the wrist axis [m], as the run's plant had it."""
    return float(cosim.load_scenario(run.scenario).plant.parameters.get("E", Scara4Params().E))


def _longest(mask: np.ndarray) -> int:
    """The longest run of True in ``mask``."""
    best = cur = 0
    for m in mask:
        cur = cur + 1 if m else 0
        best = max(best, cur)
    return best


def diagnose(run, spec: dict, E: float) -> dict:
    """One x-y window of one run (``spec``: its summary entry)."""
    ts, ctrl = run.timeseries, run.controller
    t0, t1 = spec["window"]
    t = ts["t"].to_numpy()
    win = (t >= t0) & (t <= t1)
    lead = (t >= t0 - LEAD_S) & (t < t0)
    worst = int(np.flatnonzero(win)[np.argmax(ts["e_abs"].to_numpy()[win])])
    hand = E * abs(float(ts["e_hand"].iloc[worst]))
    tc = ctrl["t"].to_numpy()
    rows = sample_rows(ts, tc)
    has = "xhat_3" in ctrl  # on the plant's state (full_state) there is no estimate
    err = ctrl["xhat_3"].to_numpy() - ts["psi"].to_numpy()[rows] if has else np.full(len(tc), np.nan)  # state 3
    cwin, clead = (tc >= t0) & (tc <= t1), (tc >= t0 - LEAD_S) & (tc < t0)
    stuck4 = ts["dtheta_m4"].to_numpy() == 0.0
    served4 = ts["u4"].to_numpy() != 0.0
    lift_only = (ts["u3"].to_numpy() != 0.0) & ~served4
    ratio = int(round((tc[1] - tc[0]) / (t[1] - t[0])))
    span = (t >= t0 - LEAD_S) & (t <= t1)
    return {
        "window": spec["name"], "e_abs_um": spec["value"] * 1e6, "hand_um": hand * 1e6,
        "hand_est_rms_urad": float(np.sqrt(np.mean(err[cwin] ** 2))) * 1e6,
        "hand_est_rms_lead_urad": float(np.sqrt(np.mean(err[clead] ** 2))) * 1e6,
        "m4_stuck_lead": float(stuck4[lead].mean()), "m4_stuck": float(stuck4[win].mean()),
        "m4_served_lead": float(served4[lead].mean()), "m4_served": float(served4[win].mean()),
        "lift_hold_ms": _longest(lift_only[span]) / ratio,
    }  # fmt: skip


def figure(run_dir: Path, out: Path) -> None:
    from cosim.results.figures import plt_module

    run = cosim.load_run(run_dir)
    ts, ctrl, summary = run.timeseries, run.controller, run.summary
    xy = [s for s in summary["specs"] if s["name"].endswith("_xy") and not s["skipped"]]
    spec = max(xy, key=lambda s: s["value"])
    t0, t1 = spec["window"][0] - 0.1, spec["window"][1]
    E = _lever(run)
    t = ts["t"].to_numpy()
    w = (t >= t0) & (t <= t1)
    tc = ctrl["t"].to_numpy()
    cw = (tc >= t0) & (tc <= t1)
    rows = sample_rows(ts, tc)
    plt = plt_module()
    fig, ax = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.95, bottom=0.06, hspace=0.25)
    ax[0].plot(t[w], ts["e_abs"][w] * 1e6, lw=0.8, label="load x-y error")
    ax[0].plot(t[w], E * np.abs(ts["e_hand"][w]) * 1e6, lw=0.8, label="of it the hand's angle, E |e_hand|")
    ax[0].axhline(spec["limit"] * 1e6, color="k", lw=0.6, ls="--")
    ax[0].set_ylabel("[um]")
    psi_ref = ts["psi_ref"].to_numpy()
    ax[1].plot(t[w], (ts["psi"].to_numpy() - psi_ref)[w] * 1e6, lw=0.8, label="hand angle error, true")
    ax[1].plot(tc[cw], (ctrl["xhat_3"].to_numpy() - psi_ref[rows])[cw] * 1e6, lw=0.8, label="as the UKF estimates it")
    ax[1].set_ylabel("[urad]")
    ax[2].plot(t[w], ts["dtheta_m4"][w], lw=0.8, label="motor 4 rate (0: held by stiction)")
    ax[2].set_ylabel("[rad/s]")
    ax[3].plot(t[w], ts["u3"][w], lw=0.7, label="u3, the lift")
    ax[3].plot(t[w], ts["u4"][w], lw=0.7, label="u4, the wrist")
    ax[3].set_ylabel("[V]")
    ax[3].set_xlabel("t [s]")
    for a in ax:
        a.axvspan(spec["window"][0], t1, color="0.9", zorder=0)
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=7)
    scn = cosim.load_scenario(run.scenario)
    M_L = scn.plant.parameters.get("M_L", Scara4Params().M_L)
    codes = np.asarray(scn.sensors.zero_offset_rad, float) / np.asarray(scn.sensors.resolutions(4))
    where = ", ".join(f"{c:.2f}" for c in np.broadcast_to(codes, (4,)))
    ax[0].set_title(f"payload {M_L:g} kg, encoder offsets [{where}] of a code: {spec['name']} "
                    f"{spec['value'] * 1e6:.1f} um (its window shaded)", fontsize=9)  # fmt: skip
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--variant", default=None, help="the sweep's variant (default: every run)")
    ap.add_argument("--all", action="store_true", help="every run, not only the failing ones")
    ap.add_argument("--figure", nargs=2, type=Path, metavar=("RUN_DIR", "PNG"), help="one run's figure")
    a = ap.parse_args()
    table = pd.read_parquet(a.sweep / "sweep.parquet")
    if a.variant is not None:
        table = table[table["variant"] == a.variant]
    out = []
    for _, row in table.iterrows():
        run = cosim.load_run(a.sweep / row["run"])
        E = _lever(run)
        for s in run.summary["specs"]:
            if s["name"].endswith("_xy") and not s["skipped"] and (a.all or not s["passed"]):
                out.append({"run": row["run"], "M_L": row.get("plant.parameters.M_L"), **diagnose(run, s, E)})
    if out:
        print(pd.DataFrame(out).round(2).to_string(index=False))
        d = pd.DataFrame(out)
        print(f"\n{len(d)} windows: the hand's part of the miss {d.hand_um.sum() / d.e_abs_um.sum():.2f}; motor 4 held "
              f"{d.m4_stuck_lead.mean():.2f} of the 50 ms before and {d.m4_stuck.mean():.2f} of the window; the lift "
              f"alone on the amplifier for up to {d.lift_hold_ms.median():.0f} ms (median)")  # fmt: skip
    else:
        print("no failing x-y window")
    if a.figure:
        figure(*a.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
