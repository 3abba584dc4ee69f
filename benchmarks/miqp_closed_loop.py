"""Closed-loop agreement of ``backend: cvxpy`` (the MIQP) with ``backend: cvxpy_enum`` (the enumeration).

    python benchmarks/miqp_closed_loop.py [--solver SCIP] [--out results/miqp_closed_loop]

Runs ``mpc_fullstate_switched`` for 0.2 s and ``mpc_fullstate_switched_tight``
for 0.3 s (bounds active from 0.23 s) with both backends through ``cosim run``
and prints, per scenario, the largest command difference over the run, the
steps whose sequences differ, and the mean MIQP solve time.
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
CASES = (("mpc_fullstate_switched", 0.2), ("mpc_fullstate_switched_tight", 0.3))


def run(scenario: str, duration: float, backend: str, solver: str | None, out: Path) -> Path:
    d = out / f"{scenario}_{backend}"
    cmd = ["cosim", "run", str(ROOT / "scenarios" / f"{scenario}.yaml"), "--quiet", "--out", str(d)]
    cmd += ["--set", f"duration={duration}", "--set", f"controller.mpc.backend={backend}"]
    cmd += ["--set", "options.watchdog_s=3600"]  # one MIQP step may take seconds
    if solver:
        cmd += ["--set", f"controller.mpc.solver={solver}"]
    subprocess.run(cmd, check=False)
    return d


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", default="SCIP")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "miqp_closed_loop")
    a = ap.parse_args()
    worst = 0.0
    for scenario, duration in CASES:
        miqp = run(scenario, duration, "cvxpy", a.solver, a.out)
        enum = run(scenario, duration, "cvxpy_enum", None, a.out)
        tm, te = (pd.read_parquet(d / "timeseries.parquet") for d in (miqp, enum))
        cm, ce = (pd.read_parquet(d / "controller.parquet") for d in (miqp, enum))
        if len(tm) != len(te) or len(cm) != len(ce):
            print(f"{scenario}: the runs differ in length ({len(cm)} and {len(ce)} steps): see {miqp} and {enum}")
            return 1
        du = float(np.max(np.abs(tm[["u1", "u2"]].to_numpy() - te[["u1", "u2"]].to_numpy())))
        differ = int((cm["seq"].to_numpy() != ce["seq"].to_numpy()).sum())
        worst = max(worst, du)
        print(
            f"{scenario} ({duration} s, {len(cm)} steps): max |du| = {du:.2e} V, sequences differ in {differ} steps, "
            f"MIQP step {cm['step_time_s'].mean() * 1e3:.0f} ms mean, "
            f"enumeration {ce['step_time_s'].mean() * 1e3:.0f} ms"
        )
    return 0 if worst < 1e-6 else 1


if __name__ == "__main__":
    raise SystemExit(main())
