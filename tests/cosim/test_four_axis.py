"""The four-axis plant through cosim: its scenarios, per-encoder sensors, the open-loop controller, its FMU checks."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import cosim
from cosim.errors import InputError
from cosim.scenario import parse_scenario
from fmu_plant.build import builtin_fmu
from fmu_plant.model.scara4 import Scara4Params, lifted_mass
from tests.cosim.test_scenario import err

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

OPEN4 = {
    "name": "t4",
    "duration": 0.05,
    "plant": {"model": "scara4"},
    "sensors": {"encoder_bits": [12, 12, 16, 16]},
    "trajectory": {"kind": "extend_retract"},
    "controller": {"kind": "open_loop", "amplifiers": [[1], [2], [3], [4]]},
}


def with_(base, **changes):
    out = {**base}
    for dotted, value in changes.items():
        d = out
        *path, last = dotted.split("__")
        for k in path:
            d[k] = {**d.get(k, {})}
            d = d[k]
        d[last] = value
    return out


@pytest.mark.parametrize(
    ("changes", "key", "what"),
    [
        ({"controller__kind": "mpc", "controller__estimator": {"kind": "ukf", "ukf": {"update_rate": "encoder"}}},
         "controller.estimator.ukf.update_rate", "controller"),
        ({"controller__kind": "mpc", "controller__estimator": {"kind": "ukf", "ukf": {"estimate_friction": True}}},
         "controller.estimator.ukf.estimate_friction", "false"),
        ({"controller__kind": "lti", "controller__lti": {"kp": [1.0, 1.0]}}, "controller.lti.kp", "2 gains for 4"),
        ({"controller__kind": "lti", "controller__lti": {"notch_hz": [40.0] * 3}}, "controller.lti.notch_hz",
         "3 values for 4 motors"),
        ({"sensors__encoder_bits": [12, 12, 16]}, "sensors.encoder_bits", "3 values for 4 motors"),
        ({"controller__amplifiers": [[1, 2]]}, "controller.amplifiers", "motor 3 is on no amplifier"),
        ({"controller__open_loop": {"u": {"u5": 1.0}}}, "u5", "u1 .. u4"),
        ({"controller__model": {"identify": True}}, "controller.model.identify", "two-axis"),
        ({"plant__parameters": {"k9": 1.0}}, "plant.parameters", "k9"),
        ({"plant__parameters": {"eta_s": 1.5}}, "plant.parameters", "eta_s"),
    ],
)
def test_bad_four_axis_scenarios_are_one_line_errors(changes, key, what):
    msg = err(with_(OPEN4, **changes), key.replace(".", r"\."))
    assert what in msg


def test_lift_and_hand_specs_need_the_four_axis_plant():
    two = {"name": "t", "duration": 0.1, "trajectory": {"kind": "extend_retract"},
           "controller": {"kind": "lti", "amplifiers": [[1, 2]]},
           "specs": [{"name": "z", "signal": "e_z", "abs_max": 1e-5}]}  # fmt: skip
    err(two, "e_z")
    ok = parse_scenario({**OPEN4, "specs": [{"name": "z", "signal": "e_z", "abs_max": 1e-5}]})
    assert ok.plant.model == "scara4" and ok.topology.K == 4


def test_the_ukf_wants_one_encoder_resolution():
    mpc = {"name": "t", "duration": 0.1, "trajectory": {"kind": "extend_retract"},
           "sensors": {"encoder_bits": [12, 16]},
           "controller": {"kind": "mpc", "amplifiers": [[1, 2]], "estimator": {"kind": "ukf"}}}  # fmt: skip
    err(mpc, "sensors")
    full = {**mpc, "controller": {"kind": "mpc", "amplifiers": [[1, 2]]}}  # full state reads no encoder
    assert parse_scenario(full).controller.estimator.kind == "full_state"
    lti = {**mpc, "controller": {"kind": "lti", "amplifiers": [[1, 2]]}}
    assert parse_scenario(lti).sensors.resolutions(2) == pytest.approx([2 * math.pi / 2**12, 2 * math.pi / 2**16])


@pytest.fixture(scope="module")
def open_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("open4")
    scn = cosim.load_scenario(SCENARIOS / "scara4_open_loop.yaml")
    return cosim.run(scn, out=out / "r", figures=True), out / "r"


def test_the_bundled_open_loop_scenario_passes(open_run):
    run, _ = open_run
    assert run.status == "completed" and run.passed
    specs = {s["name"]: s for s in run.summary["specs"]}
    assert specs["lift_held"]["value"] == 0.0  # stiction and the holding voltage: not a nanometre
    assert 5e-4 < specs["lift_sag"]["value"] < 1e-3  # the brake test did drop it
    assert specs["wrist_nudge"]["unit"] == "rad" and specs["wrist_nudge"]["value"] > 1e-3


def test_open_loop_commands_are_the_script_plus_the_feedforward(open_run):
    run, _ = open_run
    ts = run.timeseries
    p = Scara4Params()
    hold = p.screw * lifted_mass(p) * p.g / p.n3 / p.K3
    t = ts["t"].to_numpy()
    # motor 3: the holding voltage, off for 10 ms from 0.3 s (the steps act from their sample on)
    off = (t >= 0.3 - 1e-9) & (t < 0.31 - 1e-9)
    np.testing.assert_allclose(ts["u3"].to_numpy()[~off], hold, rtol=1e-12)
    np.testing.assert_allclose(ts["u3"].to_numpy()[off], hold - 0.5313, atol=1e-12)
    # motor 4: the ramp, linear between its points (no feedforward: the hand holds still in the reference)
    np.testing.assert_allclose(ts["u4"].to_numpy(), np.interp(t, [0.0, 0.35, 0.6], [0.0, 0.05, 0.0]), atol=1e-12)
    assert np.abs(ts["u1"]).max() > 0.01  # the arm's feedforward of the move


def test_each_encoder_reads_with_its_own_resolution(open_run):
    run, _ = open_run
    ts = run.timeseries
    for m, bits in zip((1, 2, 3, 4), (12, 12, 16, 16), strict=True):
        q = 2 * math.pi / 2**bits
        y, truth = ts[f"y{m}"].to_numpy(), ts[f"theta_m{m}"].to_numpy()
        codes = y / q
        np.testing.assert_allclose(codes, np.round(codes), atol=1e-6)
        assert np.max(np.abs(y - truth)) <= q * (1 + 1e-9)
        assert np.max(np.abs(y - truth)) > 0.25 * q  # and it does quantise (a 12-bit code is not a 16-bit one)


def test_the_report_shows_the_lift_and_the_hand(open_run):
    run, path = open_run
    assert (path / "figures" / "lift_hand.png").is_file()
    md = (path / "report.md").read_text()
    assert "| plant model | scara4 |" in md and "12 / 12 / 16 / 16 bit" in md and "open loop" in md
    assert "rad / 0.05 rad" in md


def test_same_scenario_same_numbers(open_run, tmp_path):
    run, _ = open_run
    again = cosim.run(cosim.load_scenario(SCENARIOS / "scara4_open_loop.yaml"), out=tmp_path / "r")
    pd.testing.assert_frame_equal(run.timeseries, again.timeseries)


def test_open_loop_drives_the_two_axis_plant_too(tmp_path):
    scn = {"name": "ol2", "duration": 0.02, "trajectory": {"kind": "extend_retract"},
           "controller": {"kind": "open_loop", "amplifiers": [[1], [2]], "open_loop": {"u": {"u1": 0.5}}}}  # fmt: skip
    run = cosim.run(cosim.load_scenario(scn), out=tmp_path / "r")
    assert run.status == "completed"
    assert np.all(run.timeseries["u1"] == 0.5) and np.all(run.timeseries["u2"] == 0.0)
    assert run.timeseries["theta_m1"].iloc[-1] > run.timeseries["theta_m1"].iloc[0]


def test_an_open_loop_table_is_read_and_a_bad_one_refused(tmp_path):
    (tmp_path / "u.csv").write_text("t,u4\n0.0,0.0\n0.01,0.02\n")
    scn = with_(OPEN4, controller__open_loop={"table": "u.csv", "interpolation": "linear"})
    (tmp_path / "s.yaml").write_text(__import__("yaml").safe_dump(scn))
    run = cosim.run(cosim.load_scenario(tmp_path / "s.yaml"), out=tmp_path / "r")
    t = run.timeseries["t"].to_numpy()
    np.testing.assert_allclose(run.timeseries["u4"], np.interp(t, [0.0, 0.01], [0.0, 0.02]), atol=1e-12)
    (tmp_path / "u.csv").write_text("time,v\n0,1\n")
    with pytest.raises(InputError, match=r"controller\.open_loop\.table.*column t"):
        cosim.run(cosim.load_scenario(tmp_path / "s.yaml"), out=tmp_path / "r2")
    assert not (tmp_path / "r2").exists()


@pytest.mark.parametrize("fmi", [2, 3])
def test_check_fmu_passes_both_four_axis_builds(fmi):
    checks = cosim.check_fmu(builtin_fmu(fmi=fmi, model="scara4"))
    assert all(c.status != "FAIL" for c in checks), [(c.name, c.detail) for c in checks if c.status == "FAIL"]
    model = next(c for c in checks if c.name == "plant model")
    assert "scara4" in model.detail


def test_build_fmu_command_builds_the_four_axis_plant(tmp_path, capsys):
    from cosim.cli import main

    out = tmp_path / "S4.fmu"
    assert main(["build-fmu", "--model", "scara4", "--fmi", "3", "--out", str(out)]) == 0
    md = __import__("fmpy").read_model_description(str(out))
    assert md.fmiVersion == "3.0" and {v.name for v in md.modelVariables} >= {"u4", "z", "psi", "hand_angle"}
    assert main(["build-fmu", "--model", "scara4", "--variant", "vendor-demo", "--out", str(tmp_path / "v.fmu")]) == 0
    names = {v.name for v in __import__("fmpy").read_model_description(str(tmp_path / "v.fmu")).modelVariables}
    assert {"Amp.cmd4", "Lift.z", "Wrist.q"} <= names and "u4" not in names
    assert main(["build-fmu", "--model", "scara4", "--variant", "nope", "--out", str(tmp_path / "n.fmu")]) == 2
    assert "nope" in capsys.readouterr().err


def test_a_vendor_four_axis_fmu_runs_through_its_mapping(open_run, tmp_path):
    """The vendor-demo build (other names, angles in degrees) under a mapping runs the bundled scenario to the
    built-in plant's numbers (to the round-off of the degree scaling)."""
    from fmu_plant.variables import _VENDOR_NAMES4

    run, _ = open_run
    scn = cosim.load_scenario(SCENARIOS / "scara4_open_loop.yaml",
                              set=["plant.fmu=builtin:vendor-demo", f"plant.variables={_VENDOR_NAMES4}"])  # fmt: skip
    checks = cosim.check_fmu(_vendor_fmu(), scenario=scn)
    assert all(c.status != "FAIL" for c in checks), [(c.name, c.detail) for c in checks if c.status == "FAIL"]
    vendor = cosim.run(scn, out=tmp_path / "v")
    assert vendor.passed
    cols = [c for c in run.timeseries.columns if c.startswith(("theta", "z", "psi", "u"))]
    np.testing.assert_allclose(vendor.timeseries[cols], run.timeseries[cols], rtol=1e-9, atol=1e-12)


def _vendor_fmu():
    from fmu_plant.build import build_fmu

    return build_fmu(variant="vendor-demo", model="scara4")


def test_libcosim_runs_the_four_axis_fmu_as_cosim_runs_it(tmp_path):
    """libcosim steps the FMI 2.0 build with the commands ``cosim run`` recorded: the same trajectory, bit for bit
    (through the brake test and the wrist's nudge)."""
    pytest.importorskip("libcosimpy")
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    from cosim.runner import prepare
    from fmu_plant.model.scara4 import STATE_NAMES

    scn = cosim.load_scenario(SCENARIOS / "scara4_open_loop.yaml", set={"duration": 0.36})
    ctx = prepare(scn, SCENARIOS, "scara4_open_loop")
    start, fmu = dict(ctx.start), ctx.fmu_path
    ctx.plant.terminate()
    ts = cosim.run(scn, out=tmp_path / "r").timeseries
    vr = {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
    ex = CosimExecution.from_step_size(step_size=int(round(scn.plant.step * 1e9)))
    plant = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="plant"))
    for name, value in start.items():
        ex.real_initial_value(plant, vr[name], value)
    override = CosimManipulator.create_override()
    ex.add_manipulator(override)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    inputs, outs = [vr[f"u{m}"] for m in (1, 2, 3, 4)], [vr[n] for n in STATE_NAMES]
    u = ts[["u1", "u2", "u3", "u4"]].to_numpy()
    rows = []
    for i in range(len(ts) - 1):
        override.slave_real_values(plant, inputs, list(map(float, u[i])))
        assert ex.step(1)
        rows.append(obs.last_real_values(plant, outs))
    assert np.array_equal(np.array(rows), ts[list(STATE_NAMES)].to_numpy()[1:])
    assert ts["z"].min() < -1e-4  # the brake test is in it
