"""Record the reference runs of ``tests/data/reference_runs.npz`` (see tests/data/README.md).

python benchmarks/record_reference_runs.py
"""

from pathlib import Path

import numpy as np
import pandas as pd

from cosim.cli import main

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("lti_switched_12bit", "mpc_fullstate_switched")
COLUMNS = ("theta1", "theta2", "theta_m1", "theta_m2", "u1", "u2")


def record(out: Path) -> dict[str, np.ndarray]:
    arrays = {}
    for name in NAMES:
        run = out / name
        code = main(
            ["run", str(ROOT / "scenarios" / f"{name}.yaml"), "--out", str(run), "--quiet", "--set", "duration=0.5"]
        )
        assert code in (0, 1), code
        ts = pd.read_parquet(run / "timeseries.parquet")
        for c in COLUMNS:
            arrays[f"{name}.{c}"] = ts[c].to_numpy()
    return arrays


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        np.savez_compressed(ROOT / "tests" / "data" / "reference_runs.npz", **record(Path(tmp)))
    print("wrote tests/data/reference_runs.npz")
