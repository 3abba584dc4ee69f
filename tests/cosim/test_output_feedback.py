"""Representative cases: the bundled MPC + UKF at 12 bits where the set point falls awkwardly
in an encoder code and with an empty gripper; the filter as it was before fails both (so these can fail)."""

import json
import math

import pytest

from cosim.cli import main

SCENARIOS = __import__("pathlib").Path(__file__).resolve().parents[2] / "scenarios"
Q12 = 2 * math.pi / 4096
BEFORE = [  # the paper's estimator and cost
    "controller.estimator.ukf.update_rate=controller",
    "controller.estimator.ukf.measurement=point",
    "controller.estimator.ukf.friction=sigmoid",
    "controller.mpc.Q_arm=[0, 0]",
]


def run(tmp_path, name, sets):
    out = tmp_path / name
    code = main(
        [
            "run",
            str(SCENARIOS / "mpc_ukf_switched_12bit.yaml"),
            "--out",
            str(out),
            "--quiet",
            *sum((["--set", s] for s in sets), []),
        ]
    )
    s = json.loads((out / "summary.json").read_text())
    return code, {x["name"]: x["value"] for x in s["specs"]}


@pytest.mark.parametrize(
    "case, sets, before_fails_by",
    [
        ("three_eighths_code", [f"sensors.zero_offset_rad={3 / 8 * Q12!r}"], 1.5e-5),
        ("empty_gripper", ["plant.parameters.M_L=0.0"], 1.0e-3),
    ],
)
def test_bundled_mpc_ukf_holds_where_the_old_filter_failed(tmp_path, case, sets, before_fails_by):
    code, specs = run(tmp_path, case, sets)
    assert code == 0, specs
    assert max(specs["abs_error_extended"], specs["abs_error_retracted"]) < 9.7e-6  # the switched LTI's worst
    assert specs["line_error"] < 1e-4
    code, old = run(tmp_path, case + "_before", sets + BEFORE)
    assert code == 1 and max(old.values()) > before_fails_by


@pytest.mark.parametrize(
    "override, key",
    [
        ("controller.estimator.ukf.friction=viscous", "controller.estimator.ukf.friction"),
        ("controller.estimator.ukf.friction_walk_std=-1e-3", "controller.estimator.ukf.friction_walk_std"),
        ("controller.estimator.ukf.friction_init_std=0", "controller.estimator.ukf.friction_init_std"),
        ("controller.estimator.ukf.estimate_frictoin=true", "controller.estimator.ukf.estimate_frictoin: unknown key"),
        ("controller.mpc.Q_arm=[-1, 0]", "controller.mpc.Q_arm"),
        ("controller.estimator.ukf.r_scale=3", "r_scale: applies to measurement: point only"),
    ],
)
def test_new_options_are_validated(tmp_path, capsys, override, key):
    code = main(["run", str(SCENARIOS / "mpc_ukf_switched_12bit.yaml"), "--out", str(tmp_path), "--set", override])
    err = capsys.readouterr().err.strip()
    assert code == 2 and key in err and "\n" not in err and "mpc_ukf_switched_12bit.yaml" in err
