"""The Python API: the same runs as the command line, nothing written unless asked, a controller to step."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import cosim
from cosim.cli import main
from cosim.results.metrics import flat_metrics

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.mark.parametrize("name", ["lti_switched_12bit", "mpc_ukf_switched_12bit"])
def test_api_run_equals_the_command_lines_files(tmp_path, name):
    f = SCENARIOS / f"{name}.yaml"
    out = tmp_path / "cli"
    assert main(["run", str(f), "--quiet", "--out", str(out), "--set", "duration=0.4"]) in (0, 1)
    run = cosim.run(f, set={"duration": 0.4})
    assert run.path is None
    pd.testing.assert_frame_equal(run.timeseries, pd.read_parquet(out / "timeseries.parquet"), check_exact=True)
    cli = json.loads((out / "summary.json").read_text())
    assert run.summary["specs"] == cli["specs"]
    assert run.summary["metrics"] == cli["metrics"]
    assert run.metrics == flat_metrics(cli["metrics"])  # one level of names, as the sweep table's columns
    assert run.passed == cli["passed"] and run.status == cli["status"] == "completed"
    assert run.overrides == cli["source"]["overrides"] == {"duration": 0.4}
    ctrl = pd.read_parquet(out / "controller.parquet")
    pd.testing.assert_frame_equal(
        run.controller.drop(columns="step_time_s"), ctrl.drop(columns="step_time_s"), check_exact=True
    )
    assert list(run.specs["name"]) == [s["name"] for s in cli["specs"]]


def test_nothing_is_written_without_out_and_save_and_load_round_trip(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = cosim.run(SCENARIOS / "lti_switched_12bit.yaml", set=["duration=0.2"])
    assert list(tmp_path.iterdir()) == []
    saved = run.save(tmp_path / "r")
    back = cosim.load_run(saved)
    pd.testing.assert_frame_equal(back.timeseries, run.timeseries, check_exact=True)
    assert back.summary == json.loads((saved / "summary.json").read_text())
    assert back.scenario["duration"] == 0.2 and back.passed == run.passed
    html = run._repr_html_()
    assert "lti_switched_12bit" in html and ("PASSED" in html or "FAILED" in html) and "line_error" in html
    assert "| spec | value / limit | verdict |" in run.report("md")
    assert run.report("html").startswith("<!doctype html>")
    with pytest.raises(cosim.InputError, match="expected md or html"):
        run.report("pdf")


def test_bad_input_raises_one_exception_carrying_file_and_key(tmp_path):
    with pytest.raises(cosim.InputError) as exc:
        cosim.run(SCENARIOS / "lti_switched_12bit.yaml", set={"controller.lti.kp.0": -1})
    assert exc.value.file.endswith("lti_switched_12bit.yaml") and exc.value.key == "controller.lti.kp[0]"
    assert exc.value.value == -1
    assert isinstance(exc.value, cosim.CosimError)


def test_scenarios_from_dicts_and_scenarios(tmp_path):
    import yaml

    data = yaml.safe_load((SCENARIOS / "lti_switched_12bit.yaml").read_text())
    scn = cosim.load_scenario(data, set={"duration": 0.1})
    assert scn.duration == 0.1 and scn.source()["overrides"] == {"duration": 0.1}
    derived = cosim.load_scenario(scn, set=["sensors.encoder_bits=16"])
    assert derived.sensors.encoder_bits == 16 and derived.duration == 0.1
    assert derived.source()["overrides"] == {"duration": 0.1, "sensors.encoder_bits": 16}
    assert cosim.default_out(derived).name.startswith("lti_switched_12bit+")
    assert cosim.default_out(cosim.load_scenario(SCENARIOS / "lti_switched_12bit.yaml")).name == "lti_switched_12bit"


def test_a_controller_stepped_by_hand_follows_its_reference():
    from controller.base import Measurement

    ctrl = cosim.controller_from_scenario(SCENARIOS / "mpc_ukf_switched_12bit.yaml")
    ref = ctrl.reference
    sigmas = []
    for j in range(20):
        cmd = ctrl.step(j, Measurement(t=j * ref.dt, y=ref.theta_m[j]))
        assert cmd.u.shape == (2,) and np.all(np.abs(cmd.u) <= 10.0)
        assert cmd.u[0] == 0.0 or cmd.u[1] == 0.0  # one amplifier: the unserved motor gets exactly 0 V
        sigmas.append(cmd.sigma)
    assert set(sigmas) <= {0, 1}
    ctrl.reset()
    again = ctrl.step(0, Measurement(t=0.0, y=ref.theta_m[0]))
    ctrl.reset()
    assert np.array_equal(again.u, ctrl.step(0, Measurement(t=0.0, y=ref.theta_m[0])).u)


def test_import_cosim_stays_light():
    code = (
        "import sys, cosim, cosim.scenario; "
        "print(any(m in sys.modules for m in ('pandas', 'fmpy', 'cosim.api', 'matplotlib')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
    assert "run" in dir(cosim) and callable(cosim.run)
    with pytest.raises(AttributeError):
        cosim.no_such_thing  # noqa: B018


def test_the_example_script_runs_end_to_end(tmp_path):
    script = ROOT / "docs" / "examples" / "api_tour.py"
    r = subprocess.run(
        [sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert r.returncode == 0, r.stderr
    assert "passed" in r.stdout and (tmp_path / "baseline" / "summary.json").is_file()
