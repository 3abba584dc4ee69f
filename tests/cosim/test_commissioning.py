"""Commissioning: identification of the plant from what a drive sees (cosim identify) and its use in runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
BASE = SCENARIOS / "mpc_ukf_switched_12bit.yaml"

# two plants the project does not ship, off nominal in every fitted parameter (12-bit encoders, an encoder
# zero offset inside the code); the targets: friction within 10 %, payload within 0.02 kg, stiffness 5 %
DRAWS = [
    {"F_c1": 0.0231, "F_c2": 0.0062, "M_L": 0.27, "k1": 18600.0, "k2": 12900.0, "zero": 7.1e-4},
    {"F_c1": 0.0048, "F_c2": 0.0285, "M_L": 0.02, "k1": 21500.0, "k2": 11100.0, "zero": 1.3e-4},
]


def _set(d: dict) -> dict:
    out = {f"plant.parameters.{k}": v for k, v in d.items() if k != "zero"}
    out["sensors.zero_offset_rad"] = d["zero"]
    return out


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    out = tmp_path_factory.mktemp("ident") / "draw0"
    ident = cosim.identify(BASE, set=_set(DRAWS[0]), out=out, figures=False)
    return ident, out


def _within_targets(est: dict, true: dict) -> None:
    for k in ("F_c1", "F_c2"):
        assert abs(est[k] / true[k] - 1) <= 0.10, (k, est[k], true[k])
    for k in ("k1", "k2"):
        assert abs(est[k] / true[k] - 1) <= 0.05, (k, est[k], true[k])
    assert abs(est["M_L"] - true["M_L"]) <= 0.02, (est["M_L"], true["M_L"])


def test_identifies_a_plant_it_was_not_told(first):
    ident, out = first
    assert ident.status == "identified" and ident.exit_code == 0
    _within_targets(ident.parameters, DRAWS[0])
    # the stiction from the breakaway ramps, on the identified model: the plant's 1.2 inside the bracket
    lo, hi = ident.breakaway.ratio_interval
    assert lo <= 1.2 <= hi and ident.parameters["stiction_ratio"] == pytest.approx(1.2, rel=0.02)
    for m, F_c in enumerate((DRAWS[0]["F_c1"], DRAWS[0]["F_c2"])):
        assert ident.breakaway.F_s[m] == pytest.approx(1.2 * F_c, rel=0.03)
    # the nominal model misses the loop by far more than the identified one
    for r in ident.result.residual_rms.values():
        assert r["estimate"]["u_V"] < 0.2 * r["nominal"]["u_V"]


def test_identifies_a_second_plant():
    ident = cosim.identify(BASE, set=_set(DRAWS[1]))
    _within_targets(ident.parameters, DRAWS[1])
    assert ident.exit_code == 0


def test_outputs_and_the_overlay(first, tmp_path):
    ident, out = first
    for f in ("experiments.npz", "identified.yaml", "summary.json", "report.md", "report.html"):
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "identified" and s["exit_code"] == 0
    for name, p in s["parameters"].items():
        lo, hi = p["interval95"]
        assert lo < p["estimate"] < hi and p["nominal"] == pytest.approx(getattr(cosim_params(), name))
    assert np.allclose(np.diag(s["correlation"]["matrix"]), 1.0)
    md = (out / "report.md").read_text()
    assert "95 % interval" in md and "| k1 |" in md and "| stiction_ratio |" in md and "breakaway ramps" in md
    assert s["parameters"]["stiction_ratio"]["bracket"] and len(s["breakaway"]["ramps"]) == 6
    # the overlay is what cosim run --overlay takes: the controller's model, the plant untouched
    scn = cosim.load_scenario(BASE, overlay=out / "identified.yaml")
    for k, v in ident.parameters.items():
        assert scn.controller.model.parameters[k] == pytest.approx(v, rel=1e-5)
    assert scn.plant.parameters == cosim.load_scenario(BASE).plant.parameters


def cosim_params():
    from controller.model import ScaraParams

    return ScaraParams()


def test_refit_from_the_saved_data_is_the_same_fit(first, tmp_path):
    """The raw data alone redo the fit, without the plant, to the last bit (the fit is deterministic)."""
    ident, out = first
    again = cosim.identify(
        BASE, set=_set(DRAWS[0]), data=out / "experiments.npz", out=tmp_path / "refit", figures=False
    )
    assert again.parameters == ident.parameters
    assert again.experiments_s == 0.0


def test_data_of_other_experiments_is_refused(first, tmp_path, capsys):
    ident, out = first
    other = "identify.experiments=[{name: a, duration: 1.0, points: [{t: 0.5}]}]"
    args = ["identify", str(BASE), "--data", str(out / "experiments.npz"), "--out", str(tmp_path / "o"), "--quiet"]
    assert main([*args, "--set", other]) == 2
    assert "holds the experiments ['turns', 'reach', 'modes', 'breakaway']" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_fit_sees_only_what_a_drive_sees(first):
    """The saved data hold the encoder readings and the commands only: multiples of the code, never the state."""
    ident, out = first
    z = np.load(out / "experiments.npz")
    assert sorted(k.split(".")[-1] for k in z.files if k != "meta") == ["u"] * 4 + ["y"] * 4
    q = 2 * np.pi / 4096
    for d in ident.data:
        counts = (d.y - DRAWS[0]["zero"]) / q
        assert np.allclose(counts, np.round(counts), atol=1e-6)


def test_vendor_fmu_through_its_mapping_records_the_same_experiments(tmp_path):
    """The vendor-style FMU (other names, degrees) gives the built-in plant's data, so the same estimates."""
    from cosim.commissioning.experiments import run_experiment

    plant = {"F_c1": 0.011, "F_c2": 0.019, "M_L": 0.2, "k1": 19000.0, "k2": 12500.0}
    sets = {f"plant.parameters.{k}": v for k, v in plant.items()}
    vendor = cosim.load_scenario(SCENARIOS / "vendor_demo_fmi3.yaml", set=sets)
    builtin = cosim.load_scenario(SCENARIOS / "lti_switched_12bit.yaml", set=sets)
    exp = vendor.identify.experiments[1]
    a, _ = run_experiment(vendor, exp, SCENARIOS, "vendor")
    b, _ = run_experiment(builtin, exp, SCENARIOS, "builtin")
    assert np.array_equal(a.y, b.y)
    assert np.max(np.abs(a.u - b.u)) < 1e-9


@pytest.mark.slow
def test_vendor_fmu_identifies_the_same(tmp_path):
    plant = {"F_c1": 0.011, "F_c2": 0.019, "M_L": 0.2, "k1": 19000.0, "k2": 12500.0}
    sets = {f"plant.parameters.{k}": v for k, v in plant.items()}
    a = cosim.identify(SCENARIOS / "vendor_demo_fmi3.yaml", set=sets)
    b = cosim.identify(SCENARIOS / "lti_switched_12bit.yaml", set=sets)
    assert a.parameters == b.parameters  # measured: to the last bit


def test_the_model_loop_is_the_experiments_loop():
    """The C loop the fit simulates commands what the experiment's controller (the Python LTI with the
    excitation) commands on the same readings, bit for bit."""
    from controller.base import Measurement
    from controller.closed_loop import Excited, simulate_loop
    from controller.model import ScaraParams
    from controller.ukf_model import process_model
    from cosim.commissioning.experiments import excitation, experiment_scenario
    from cosim.runner import controller_for

    scn = cosim.load_scenario(BASE)
    exp = scn.identify.experiments[2]  # the one with the excitation
    escn = experiment_scenario(scn, exp)
    lti = controller_for(escn)
    n = 4000
    exc = excitation(exp, n, escn.plant.step)
    p = process_model(ScaraParams().replace(F_c1=0.02), friction="karnopp")
    y, u, done = simulate_loop(p, lti, lti.reference.x_star[0], n, escn.plant.step, 20, 2 * np.pi / 4096, 0.0, exc,
                               quantise=True)  # fmt: skip
    assert done == n and np.abs(exc[2000:]).max() == 1.0
    ref = controller_for(escn)
    ref.impl = "python"  # the reference implementation of the LTI
    drive = Excited(ref, exc)
    for j in range(n):
        cmd = drive.step(j, Measurement(j * escn.plant.step, y[j], None, None, None))
        assert np.array_equal(cmd.u, u[j]), j


def test_poorly_identified_is_named_and_exits_1():
    from cosim.commissioning.fit import FitResult
    from cosim.commissioning.run import poorly_identified

    r = FitResult(
        names=["F_c1", "M_L"], estimate={"F_c1": 0.01, "M_L": 0.01}, sigma={}, correlation=np.eye(2), nominal={},
        interval={"F_c1": (0.007, 0.013), "M_L": (0.0, 0.02)}, residual_rms={}, evaluations=1, seconds=0.0,
        status="", autocorrelation_time=1.0,
    )  # fmt: skip
    # F_c1: +-30 % of its estimate; M_L: +-0.01 kg, within 20 % of the 0.05 kg floor
    assert poorly_identified(r, 0.2) == ["F_c1"]
    assert poorly_identified(r, 0.35) == []


@pytest.mark.parametrize(
    "sets, key",
    [
        (["identify.parameters=[F_c1, J1]"], "identify.parameters[1]"),
        (["identify.bounds={k1: [3.0e4, 1.0e4]}"], "identify.bounds.k1"),
        (["identify.bounds={k2: [1.0e4, 3.0e4]}", "identify.parameters=[k1]"], "identify.bounds.k2"),
        (["identify.experiments=[{name: a, duration: 1.0, points: [{t: 2.0}]}]"], "identify.experiments[0].points"),
        (["identify.experiments=[{name: breakaway, duration: 1.0, points: [{t: 0.5}]}]"],
         "identify.experiments[0].name"),
        (["identify.parameters=[F_c1, stiction_ratio]"], "identify.parameters"),
        (["identify.breakaway.u_max_V=0.001"], "identify.breakaway.u_max_V"),
    ],
)
def test_bad_identify_sections_exit_2_before_any_work(tmp_path, capsys, sets, key):
    args = ["identify", str(BASE), "--out", str(tmp_path / "o"), "--quiet"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_bad_data_and_out_exit_2(tmp_path, capsys):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    assert main(["identify", str(BASE), "--data", str(junk), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "experiment data" in capsys.readouterr().err
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["identify", str(BASE), "--out", str(f), "--quiet"]) == 2
    assert "is a file" in capsys.readouterr().err


def test_identify_refuses_a_runs_results(tmp_path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    (out / "summary.json").write_text(json.dumps({"name": "mpc_ukf_switched_12bit"}))
    assert main(["identify", str(BASE), "--out", str(out), "--quiet"]) == 2
    assert "another run" in capsys.readouterr().err


def test_a_plant_failing_midway_exits_3_and_keeps_the_data(tmp_path, capsys):
    from fmu_plant.build import build_fmu

    fault = build_fmu(out=tmp_path / "fault.fmu", variant="fault-demo")
    out = tmp_path / "o"
    assert main(["identify", str(BASE), "--out", str(out), "--quiet", "--set", f"plant.fmu={fault}"]) == 3
    assert "aborted" in capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "aborted" and "injected fault" in s["error"] + json.dumps(s)
    z = np.load(out / "experiments.npz")
    assert len(z["turns.y"]) > 2000  # what it recorded up to the fault, at 0.5 s


def test_studies_identify_once_per_plant(monkeypatch):
    """controller.model.identify: the run's own plant is identified, once (cached), and the controller uses it;
    from_plant tells it the truth instead."""
    import cosim.commissioning as comm

    calls = []
    real = comm.identify_scenario

    def counting(scn, *a, **k):
        calls.append(1)
        return real(scn, *a, **k)

    monkeypatch.setattr(comm, "identify_scenario", counting)
    monkeypatch.setenv("SCARA_COSIM_PRECOMPUTE_CACHE", "1")
    sets = {**_set(DRAWS[1]), "controller.model.identify": True, "identify.experiments": _short(),
            "identify.breakaway": None}  # fmt: skip
    scn = cosim.load_scenario(BASE, set=sets)
    a = comm.commissioned(scn)
    b = comm.commissioned(cosim.load_scenario(BASE, set=sets))
    assert a.controller.model.parameters == b.controller.model.parameters
    assert len(calls) <= 1  # 0 when a previous test session left the entry in the cache
    assert a.controller.model.parameters["F_c2"] == pytest.approx(DRAWS[1]["F_c2"], rel=0.1)
    assert "stiction_ratio" not in a.controller.model.parameters  # no breakaway experiment: the model's own
    told = comm.commissioned(cosim.load_scenario(BASE, set={**_set(DRAWS[1]), "controller.model.from_plant": True}))
    assert told.controller.model.parameters["k1"] == DRAWS[1]["k1"]
    # the commissioned scenario is told what was found: run again from its resolved form, it identifies nothing
    calls.clear()
    again = comm.commissioned(cosim.load_scenario(a.resolved()))
    assert not calls and again.controller.model.parameters == a.controller.model.parameters
    assert not (a.controller.model.identify or told.controller.model.from_plant)


def test_a_commissioned_runs_resolved_scenario_reruns_it(tmp_path):
    """cosim run of an identified run's scenario.resolved.yaml is that run again, number for number (it
    re-identified from the identified values before, and a 12-bit loop made another run of the nearby model)."""
    sets = {**_set(DRAWS[1]), "duration": 0.4, "controller.model.identify": True, "identify.experiments": _short(),
            "identify.breakaway": None}  # fmt: skip
    first = cosim.run(BASE, set=sets, out=tmp_path / "a")
    assert "identified" in first.summary["source"]
    again = cosim.run(tmp_path / "a" / "scenario.resolved.yaml", out=tmp_path / "b")
    assert [s["value"] for s in again.summary["specs"]] == [s["value"] for s in first.summary["specs"]]
    assert again.timeseries["e_abs"].equals(first.timeseries["e_abs"])


def _short() -> list[dict]:
    return [
        {"name": "turns", "duration": 1.2, "points": [{"t": 0.1}, {"t": 1.0, "dtheta1_deg": 12, "dtheta2_deg": 12}]}
    ]


def test_from_plant_needs_the_builtin_plant():
    sets = {"plant.fmu": "vendor/Robot.fmu", "plant.parameters": {}, "controller.model.from_plant": True}
    with pytest.raises(cosim.InputError, match="from_plant"):
        cosim.load_scenario(BASE, set=sets)
    with pytest.raises(cosim.InputError, match="identify or from_plant"):
        cosim.load_scenario(BASE, set={"controller.model.from_plant": True, "controller.model.identify": True})


def test_the_identified_model_holds_the_window_the_nominal_one_misses(first):
    """The chain a commissioning engineer runs: the MPC + UKF on the mismatched plant, not told and then with
    identified.yaml as overlay (the extended window: the first 1.5 s)."""
    ident, out = first
    sets = {**_set(DRAWS[0]), "duration": 1.5}
    told = cosim.run(BASE, set=sets, overlay=out / "identified.yaml")
    blind = cosim.run(BASE, set=sets)
    e_told = next(s["value"] for s in told.summary["specs"] if s["name"] == "abs_error_extended")
    e_blind = next(s["value"] for s in blind.summary["specs"] if s["name"] == "abs_error_extended")
    assert e_blind > 1e-5 and e_told < 1e-5, (e_blind, e_told)


def test_the_identification_cache_key_covers_the_master_and_the_runner(tmp_path):
    """An identification runs through the whole package (runner, master, scenario defaults): a change to any
    module of it is a new cache key, not an identification made by older code."""
    from cosim.commissioning import _tree_hash

    (tmp_path / "commissioning").mkdir()
    (tmp_path / "commissioning" / "fit.py").write_text("x = 1\n")
    (tmp_path / "master.py").write_text("STEP = 1\n")
    before = _tree_hash(tmp_path)
    (tmp_path / "master.py").write_text("STEP = 2\n")
    assert _tree_hash(tmp_path) != before
    (tmp_path / "master.py").write_text("STEP = 1\n")
    assert _tree_hash(tmp_path) == before
