"""The exported controller FMU: in ``cosim run`` beside the plant FMU it gives the Python controller's run bit for
bit; libcosim runs the same two FMUs as ``cosim run`` does with a one-plant-step command delay; bad exports and
mismatched scenarios are refused before any work."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.api import export_controller, load_scenario, run
from cosim.cli import main
from cosim.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
NAMES = ("mpc_ukf_switched_12bit", "mpc_ukf_switched_16bit", "lti_switched_12bit")
DURATION = 0.3


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("ctrl_fmus")
    out = {}
    for name in NAMES:
        out[name] = export_controller(SCENARIOS / f"{name}.yaml", d / f"{name}.fmu", set={"duration": DURATION})
    out["fmi3"] = export_controller(SCENARIOS / "mpc_ukf_switched_12bit.yaml", d / "fmi3.fmu", fmi=3,
                                    set={"duration": DURATION})  # fmt: skip
    return out


def _fmu_scenario(name: str, fmu: Path, tmp: Path, **controller) -> Path:
    d = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    c = d["controller"]
    d["controller"] = {"kind": "fmu", "fmu": str(fmu), "amplifiers": c["amplifiers"], **controller}
    if c.get("rate_hz"):
        d["controller"]["rate_hz"] = c["rate_hz"]
    d["name"], d["duration"] = f"{name}_fmu", DURATION
    path = tmp / f"{name}_fmu.yaml"
    path.write_text(yaml.safe_dump(d))
    return path


@pytest.mark.parametrize("name", [*NAMES, "fmi3"])
def test_the_fmu_in_cosim_run_equals_the_python_controller_bit_for_bit(exported, tmp_path, name):
    """Both FMI versions: the FMI 3.0 FMU holds the same controller as the 12-bit FMI 2.0 one."""
    fmu = exported[name]
    name = "mpc_ukf_switched_12bit" if name == "fmi3" else name
    a = run(_fmu_scenario(name, fmu, tmp_path))
    b = run(SCENARIOS / f"{name}.yaml", set={"duration": DURATION})
    assert a.status == b.status == "completed"
    ta, tb = a.timeseries, b.timeseries
    for col in ("theta_m1", "theta_m2", "theta1", "theta2", "u1", "u2"):
        assert np.array_equal(ta[col].to_numpy(), tb[col].to_numpy()), col
    assert a.passed == b.passed


def test_the_fmu_with_the_standstill_dither_equals_the_python_controller_bit_for_bit(tmp_path):
    """The dither's amplitudes and samples travel in the data file: through the first move (no dither there:
    the same as without it) and into the dwell (where it acts)."""
    name, sets = "mpc_ukf_switched_12bit", {"duration": 1.0, "controller.mpc.dither_V": 0.25}
    fmu = export_controller(SCENARIOS / f"{name}.yaml", tmp_path / "d.fmu", set=sets)
    scn = _fmu_scenario(name, fmu, tmp_path)
    a = run(scn, set={"duration": 1.0})
    b = run(SCENARIOS / f"{name}.yaml", set=sets)
    c = run(SCENARIOS / f"{name}.yaml", set={"duration": 1.0})
    ta, tb, tc = a.timeseries, b.timeseries, c.timeseries
    for col in ("theta_m1", "theta_m2", "theta1", "theta2", "u1", "u2"):
        assert np.array_equal(ta[col].to_numpy(), tb[col].to_numpy()), col
    moving = tb["t"].to_numpy() < 0.85
    assert np.array_equal(tb["u1"].to_numpy()[moving], tc["u1"].to_numpy()[moving])
    assert not np.array_equal(tb["u1"].to_numpy(), tc["u1"].to_numpy())


def test_the_fmu_with_the_imm_estimator_equals_the_python_controller_bit_for_bit(tmp_path):
    """The IMM over held and free modes (``friction: karnopp_imm``) runs in the FMU's C as in Python's: through
    the first move, its stop and into the dwell; the mode probabilities moved (the IMM did act)."""
    name = "mpc_ukf_switched_12bit"
    sets = {"duration": 1.0, "controller.estimator.ukf.friction": "karnopp_imm"}
    fmu = export_controller(SCENARIOS / f"{name}.yaml", tmp_path / "imm.fmu", set=sets)
    a = run(_fmu_scenario(name, fmu, tmp_path), set={"duration": 1.0})
    b = run(SCENARIOS / f"{name}.yaml", set=sets)
    for col in ("theta_m1", "theta_m2", "theta1", "theta2", "u1", "u2"):
        assert np.array_equal(a.timeseries[col].to_numpy(), b.timeseries[col].to_numpy()), col
    held = b.controller["held_0"].to_numpy()
    assert held.min() < 1e-6 and held.max() > 0.4


@pytest.mark.parametrize(("fmi", "payload"), [(2, False), (3, False), (2, True)])
def test_the_four_axis_controller_fmu_equals_the_python_controller_bit_for_bit(tmp_path, fmi, payload):
    """The four-axis pick and place (the UKF on 12/12/16/16-bit encoders, two amplifiers) beside the four-axis
    plant FMU, through the lift's first stroke and into the extend; also with the payload as a filter state, on
    a plant whose payload is not the model's."""
    name = "scara4_pick_place"
    sets = {"duration": DURATION}
    plant = {}
    if payload:
        sets["controller.estimator.ukf.estimate_payload"] = True
        plant = {"plant.parameters.M_L": 0.0}
    fmu = export_controller(SCENARIOS / f"{name}.yaml", tmp_path / "c4.fmu", fmi=fmi, set=sets)
    a = run(_fmu_scenario(name, fmu, tmp_path), set=plant)
    b = run(SCENARIOS / f"{name}.yaml", set={**sets, **plant})
    assert a.status == b.status == "completed"
    ta, tb = a.timeseries, b.timeseries
    cols = [f"{s}{m}" for s in ("theta_m", "u", "y") for m in range(1, 5)] + ["theta1", "theta2", "z", "psi"]
    for col in cols:
        assert np.array_equal(ta[col].to_numpy(), tb[col].to_numpy()), col
    assert np.ptp(tb["u3"]) > 0.1 and np.ptp(tb["u4"]) > 0.01  # the lift and the wrist were driven
    if payload:  # the filter did move its payload from the model's 0.15 kg towards the plant's 0
        assert b.controller["payload"].to_numpy()[-1] < 0.1


def test_a_scenario_that_differs_from_the_embedded_one_is_refused(exported, tmp_path):
    path = _fmu_scenario("mpc_ukf_switched_12bit", exported["mpc_ukf_switched_12bit"], tmp_path)
    with pytest.raises(InputError, match="exported for duration = 0.3"):
        run(path, set={"duration": 0.4})
    with pytest.raises(InputError, match="encoder_resolution"):
        run(path, set={"sensors.encoder_bits": 16})
    assert main(["run", str(path), "--set", "duration=0.4", "--quiet"]) == 2


def test_export_refuses_what_cannot_run_in_c(tmp_path, capsys):
    with pytest.raises(InputError, match="full state"):
        export_controller(SCENARIOS / "mpc_fullstate_switched.yaml", tmp_path / "x.fmu")
    with pytest.raises(InputError, match="backend fast"):
        export_controller(SCENARIOS / "mpc_ukf_switched_12bit.yaml", tmp_path / "x.fmu",
                          set={"controller.mpc.backend": "cvxpy_enum"})  # fmt: skip
    full = str(SCENARIOS / "mpc_fullstate_switched.yaml")
    assert main(["export-controller", full, "--out", str(tmp_path / "y.fmu")]) == 2
    assert "estimator.kind" in capsys.readouterr().err
    assert not (tmp_path / "x.fmu").exists() and not (tmp_path / "y.fmu").exists()


def test_reset_and_the_model_description(exported):
    """fmi2Reset starts the controller over (the same commands again); the settings are read-only variables."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = exported["lti_switched_12bit"]
    md = read_model_description(str(path))
    names = {v.name: v for v in md.modelVariables}
    assert {"u1", "u2", "count1", "count2", "theta_m1", "theta_m2", "pattern", "status", "past_end"} <= set(names)
    assert names["kp1"].causality == "calculatedParameter" and "lti_switched_12bit" in md.description
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier="ScaraController")
    fmu.instantiate()
    runs = []
    for _ in range(2):
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        us = []
        for i in range(200):
            fmu.setInteger([names["count1"].valueReference, names["count2"].valueReference], [3 * i, -2 * i])
            fmu.doStep(currentCommunicationPoint=i * 2e-4, communicationStepSize=2e-4)
            u = fmu.getReal([names["u1"].valueReference, names["u2"].valueReference])
            us.append(u + [fmu.getInteger([names["pattern"].valueReference])[0]])
        runs.append(np.array(us))
        fmu.reset()
    assert np.array_equal(runs[0], runs[1]) and np.any(runs[0][:, :2] != 0.0)
    assert fmu.getReal([names["kp1"].valueReference])[0] == pytest.approx(1.26)
    fmu.freeInstance()


def _libcosim_run(plant_fmu: Path, ctrl_fmu: Path, start: dict, duration: float, dt: float) -> np.ndarray:
    """The plant and the controller FMU connected in libcosim (angles in, quantised inside the controller)."""
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    vr = {v.name: v.valueReference for v in read_model_description(str(plant_fmu)).modelVariables}
    ex = CosimExecution.from_step_size(step_size=int(round(dt * 1e9)))
    plant = ex.add_local_slave(CosimLocalSlave(fmu_path=str(plant_fmu), instance_name="plant"))
    ctrl = ex.add_local_slave(CosimLocalSlave(fmu_path=str(ctrl_fmu), instance_name="controller"))
    for name, value in start.items():
        ex.real_initial_value(plant, vr[name], value)
    cvr = {v.name: v.valueReference for v in read_model_description(str(ctrl_fmu)).modelVariables}
    ex.boolean_initial_value(ctrl, cvr["use_angles"], True)
    for m in (1, 2):
        ex.connect_real_variables(plant, vr[f"theta_m{m}"], ctrl, cvr[f"theta_m{m}"])
        ex.connect_real_variables(ctrl, cvr[f"u{m}"], plant, vr[f"u{m}"])
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    outs = [vr[n] for n in ("theta1", "theta2", "theta_m1", "theta_m2")]
    rows = [[np.nan] * 6]  # the observer has nothing before the first step
    for _ in range(int(round(duration / dt))):
        ex.step(1)
        rows.append(obs.last_real_values(plant, outs) + obs.last_real_values(plant, [vr["u1"], vr["u2"]]))
    return np.array(rows)


@pytest.mark.parametrize("name", ["mpc_ukf_switched_12bit", "lti_switched_12bit"])
def test_libcosim_runs_the_two_fmus_as_cosim_run_with_a_one_step_delay(exported, name):
    """libcosim (FMI 2, fixed step) steps every FMU from the values of the step before: the plant gets each
    command one plant step (0.2 ms) after the controller computed it. ``cosim run`` with ``command_delay:
    step`` gives the same run sample for sample; with no delay it does not."""
    pytest.importorskip("libcosimpy")
    from cosim.runner import prepare

    scn = load_scenario(SCENARIOS / f"{name}.yaml", set={"duration": DURATION})
    ctx = prepare(scn, SCENARIOS, name)
    start, fmu = dict(ctx.start), ctx.fmu_path
    ctx.plant.terminate()
    lc = _libcosim_run(fmu, exported[name], start, DURATION, scn.plant.step)
    cols = ["theta1", "theta2", "theta_m1", "theta_m2"]
    delayed = run(scn, set={"controller.command_delay": "step"}).timeseries
    at_once = run(scn).timeseries
    assert len(lc) == len(delayed)
    assert np.array_equal(lc[1:, :4], delayed[cols].to_numpy()[1:])
    # u as the plant saw it over the step that ended at each row: the recorded command one row earlier
    assert np.array_equal(lc[1:, 4:6], delayed[["u1", "u2"]].to_numpy()[:-1])
    assert np.max(np.abs(lc[1:, 2:4] - at_once[["theta_m1", "theta_m2"]].to_numpy()[1:])) > 0.0


def test_libcosim_at_the_controller_rate_is_refused_not_run_wrong(exported):
    """A libcosim master stepping the controller at 1 ms (its rate, not the exported plant step): the first step fails
    (the FMU answers Error), where it used to run one plant step per call, silently wrong."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave

    for step_ns, ok in ((1_000_000, False), (200_000, True)):
        ex = CosimExecution.from_step_size(step_size=step_ns)
        ex.add_local_slave(CosimLocalSlave(fmu_path=str(exported["lti_switched_12bit"]), instance_name="controller"))
        assert ex.step(1) is ok


def test_check_fmu_recognises_a_controller_fmu(exported, capsys):
    path = str(exported["lti_switched_12bit"])
    assert main(["check-fmu", path]) == 0
    out = capsys.readouterr().out
    assert "controller FMU" in out and "smoke run" in out and "FAIL" not in out
    scn = str(SCENARIOS / "lti_switched_12bit.yaml")
    assert main(["check-fmu", path, "--scenario", scn]) == 2  # exported for 0.3 s, the file says 3 s
    assert "scenario match" in capsys.readouterr().out
    with pytest.raises(InputError, match="a controller FMU, not a plant"):
        run(scn, set={"plant.fmu": path, "duration": DURATION})


def test_the_noise_levels_are_tunable(exported, tmp_path):
    """Set in the FMU, a noise level gives the run of the Python controller told the same value, bit for bit;
    an unknown parameter is exit 2."""
    name = "mpc_ukf_switched_12bit"
    path = _fmu_scenario(name, exported[name], tmp_path, parameters={"disturbance_std": 9e-4, "process_std": 0.5})
    a = run(path)
    b = run(SCENARIOS / f"{name}.yaml", set={"duration": DURATION, "controller.estimator.ukf.disturbance_std": 9e-4,
                                             "controller.estimator.ukf.process_std": 0.5})  # fmt: skip
    c = run(SCENARIOS / f"{name}.yaml", set={"duration": DURATION})
    assert np.array_equal(a.timeseries["u1"].to_numpy(), b.timeseries["u1"].to_numpy())
    assert not np.array_equal(a.timeseries["u1"].to_numpy(), c.timeseries["u1"].to_numpy())
    bad = _fmu_scenario(name, exported[name], tmp_path, parameters={"Q1": 5.0})
    with pytest.raises(InputError, match="not a tunable parameter"):
        run(bad)
