"""LTI and full-state runs reproduce runs recorded before the estimator and cost options of the output-feedback
work landed (tests/data/README.md): those options, all off in these scenarios, change nothing in them."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _recorder():
    spec = importlib.util.spec_from_file_location(
        "record_reference_runs", ROOT / "benchmarks" / "record_reference_runs.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", ["lti_switched_12bit", "mpc_fullstate_switched"])
def test_runs_equal_the_recorded_ones(tmp_path, name):
    rec = _recorder()
    rec.NAMES = (name,)
    new = rec.record(tmp_path)
    with np.load(ROOT / "tests" / "data" / "reference_runs.npz") as old:
        for c in rec.COLUMNS:
            a, b = new[f"{name}.{c}"], old[f"{name}.{c}"]
            # Bit-identical where recorded. OpenBLAS picks its kernels by processor, and another kernel's
            # last bits in the precomputed LTV data go round the MPC's closed loop: measured on another
            # processor 1e-12 rad in theta_m and 3.5e-10 V in u (the same with every kernel choice it offers).
            # An option that changed the behaviour moves u by millivolts.
            assert a.shape == b.shape and np.max(np.abs(a - b)) <= 1e-8 * max(1.0, np.max(np.abs(b))), c
