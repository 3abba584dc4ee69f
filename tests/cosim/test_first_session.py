"""What a new user meets: each mistake tried as one would make it, answered in one line naming the real mistake
(exit 2, nothing run); the API the docs describe (``cosim.compare``, ``dir(cosim)``, ``python -m cosim``)."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import cosim
from cosim.cli import main
from tests.cosim.test_hostile import LTI, SCENARIOS, one_line


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """A finished short run (its folder and its scenario file)."""
    tmp = tmp_path_factory.mktemp("first")
    f = tmp / "s.yaml"
    f.write_text(yaml.safe_dump(LTI))
    assert main(["run", str(f), "--quiet", "--out", str(tmp / "run")]) == 0
    return f, tmp / "run"


def test_a_summary_given_to_run_is_named_as_one(done, capsys, tmp_path):
    _, run = done
    code = main(["run", str(run / "summary.json"), "--out", str(tmp_path / "o")])
    one_line(capsys, code, match="this is a run's summary (a results file), not a scenario file")
    assert not (tmp_path / "o").exists()


def test_compare_on_a_sweeps_folder_says_so(done, capsys, tmp_path):
    sweep = tmp_path / "sw"
    sweep.mkdir()
    (sweep / "sweep.csv").write_text("run,status\n")
    one_line(capsys, main(["compare", str(sweep), str(done[1])]), match="a sweep's folder, not a run's")


def test_a_whole_scenario_as_overlay_names_the_overlay(done, capsys, tmp_path):
    other = SCENARIOS / "mpc_ukf_switched_12bit.yaml"
    code = main(["run", str(done[0]), "--overlay", str(other), "--out", str(tmp_path / "o")])
    err = one_line(capsys, code, match="a whole scenario, not an overlay")
    assert str(other) in err and str(done[0]) not in err


def test_set_with_a_space_hints_key_equals_value(done, capsys):
    with pytest.raises(SystemExit) as exc:  # argparse's own error, in one line
        main(["run", str(done[0]), "--set", "duration", "1.5"])
    one_line(capsys, exc.value.code, match="--set takes one KEY=VALUE: write --set duration=1.5")


def test_other_overrides_into_an_existing_out_name_what_differs(done, capsys):
    f, run = done
    code = main(["run", str(f), "--set", "duration=0.01", "--out", str(run)])
    one_line(capsys, code, match="holds a run of this scenario ('lti_switched_12bit') with other overrides "
                                 "(duration: (not set) -> 0.01)")  # fmt: skip
    assert cosim.load_run(run).summary["timing"]["sim_s"] == pytest.approx(LTI["duration"])  # untouched


def test_switching_the_controller_kind_by_set_drops_the_base_blocks(tmp_path, capsys):
    mpc = SCENARIOS / "mpc_ukf_switched_12bit.yaml"
    scn = cosim.load_scenario(mpc, set=["controller.kind=lti"])
    assert scn.controller.kind == "lti" and scn.controller.mpc is None and scn.controller.estimator is None
    # a block the same overrides give is judged, not dropped
    with pytest.raises(cosim.InputError, match="controller.mpc: this block does not apply to kind: lti"):
        cosim.load_scenario(mpc, set=["controller.kind=lti", "controller.mpc.N=3"])
    # kind: fmu then asks only for what it lacks, in one line
    code = main(["run", str(mpc), "--set", "controller.kind=fmu", "--out", str(tmp_path / "o")])
    one_line(capsys, code, match="controller.fmu: kind: fmu needs the path of the controller FMU")


def test_the_controller_fmu_path_says_what_was_tried_relative_to_what(tmp_path, capsys):
    mpc = SCENARIOS / "mpc_ukf_switched_12bit.yaml"
    code = main(["run", str(mpc), "--set", "controller.kind=fmu", "--set", "controller.fmu=ctrl.fmu",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    err = one_line(capsys, code, match=f"tried {SCENARIOS / 'ctrl.fmu'}")
    assert f"relative to the scenario file's folder {SCENARIOS}" in err and not (tmp_path / "o").exists()


def test_export_of_a_full_state_controller_is_refused_before_building(capsys, tmp_path):
    code = main(["export-controller", str(SCENARIOS / "mpc_fullstate_switched.yaml"), "--out", str(tmp_path / "c.fmu")])
    err = one_line(capsys, code, match="a drive has no full state")
    assert "precomputing" not in err and not (tmp_path / "c.fmu").exists()


# -- the API the docs describe -------------------------------------------------------------------------------------
def test_compare_in_the_api_is_the_command(done, tmp_path, capsys):
    f, run = done
    worse = tmp_path / "worse"
    assert main(["run", str(f), "--set", "sensors.encoder_bits=6", "--quiet", "--out", str(worse)]) in (0, 1)
    c = cosim.compare(worse, run, rtol=0.0, atol=0.0)
    capsys.readouterr()
    code = main(["compare", str(worse), str(run), "--rtol", "0", "--atol", "0"])
    assert str(c) == capsys.readouterr().out and code == (1 if c.regressed else 0)
    assert c.regressed and any(r["verdict"].startswith("REGRESSION") for r in c.rows)
    assert ("sensors.encoder_bits", 12, 6) in c.differences and not c.beyond_overrides
    same = cosim.compare(run, cosim.load_run(run), rtol=0.0, atol=0.0)
    assert not same.regressed and all(r["verdict"] == "ok" for r in same.rows)
    with pytest.raises(cosim.InputError, match="rtol"):
        cosim.compare(run, run, rtol="0.1")


def test_dir_of_the_package_is_its_api():
    names = dir(cosim)
    assert "compare" in names and "run" in names and "InputError" in names
    assert not [n for n in names if n.startswith("_") and n != "__version__"] and "annotations" not in names
    assert all(hasattr(cosim, n) for n in names)


def test_python_dash_m_cosim_is_the_command(done):
    r = subprocess.run([sys.executable, "-m", "cosim", "validate", str(done[0])], capture_output=True, text=True)
    assert r.returncode == 0 and "lti_switched_12bit" in r.stdout
    r = subprocess.run([sys.executable, "-m", "cosim", "run", "missing.yaml"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip() == "cosim run: missing.yaml: file not found"


def test_a_run_plots_its_report_figures_and_flattens_its_metrics(done):
    import matplotlib.figure

    run = cosim.load_run(done[1])
    figs = run.plot()
    assert {"path", "abs_error", "line_error", "commands"} <= set(figs)
    assert all(isinstance(f, matplotlib.figure.Figure) for f in figs.values())
    assert isinstance(run.plot("abs_error"), matplotlib.figure.Figure)
    with pytest.raises(cosim.InputError, match="expected one of path, joints"):
        run.plot("nope")
    m = run.metrics
    assert all(not isinstance(v, (dict, list)) for v in m.values())  # flat: one value per name
    from cosim.results.metrics import flat_metrics

    assert flat_metrics({"switches": 3, "motor_moving_fraction": {"w": [0.25, 0.5]}}) == {
        "switches": 3, "motor_moving_fraction.w.m1": 0.25, "motor_moving_fraction.w.m2": 0.5}
    for spec, per_motor in run.summary["metrics"]["motor_moving_fraction"].items():
        for i, x in enumerate(per_motor, 1):
            assert m[f"motor_moving_fraction.{spec}.m{i}"] == x
    assert m["abs_error_mean_m"] == run.summary["metrics"]["abs_error_mean_m"]


def test_progress_shows_in_a_notebook_and_not_in_a_pipe(monkeypatch, capsys):
    import types

    from cosim.progress import in_notebook, progress_bar

    assert not in_notebook() and progress_bar(True, 10, "sweep", "run") is None  # pytest's stderr: no terminal
    shell = type("ZMQInteractiveShell", (), {})()
    monkeypatch.setitem(sys.modules, "IPython", types.SimpleNamespace(get_ipython=lambda: shell))
    assert in_notebook()
    bar = progress_bar(True, 10, "sweep", "run")
    assert bar is not None and bar.total == 10
    bar.close()
    assert progress_bar(False, 10, "sweep", "run") is None


def test_the_first_run_announces_each_build_and_the_second_none(tmp_path):
    env = {**__import__("os").environ, "SCARA_COSIM_CACHE": str(tmp_path / "cache")}
    cmd = [sys.executable, "-m", "cosim", "run", str(SCENARIOS / "lti_switched_12bit.yaml"), "--set", "duration=0.02",
           "--quiet", "--overwrite", "--out", str(tmp_path / "o")]  # fmt: skip
    first = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert first.returncode in (0, 1), first.stderr
    assert "building the controller's C library" in first.stderr and "building the plant FMU (scara" in first.stderr
    again = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert again.returncode == first.returncode and "building" not in again.stderr


def test_a_sweep_plots_a_column_over_a_swept_key():
    import matplotlib.figure
    import pandas as pd

    table = pd.DataFrame({"run": list("abcd"), "variant": ["x", "x", "y", "y"], "plant.parameters.M_L": [0, 0.1] * 2,
                          "status": ["completed"] * 3 + ["aborted"], "passed": [True, True, False, False],
                          "abs_error_mean_m": [1e-6, 2e-6, 3e-6, None]})  # fmt: skip
    sweep = cosim.SweepResult(table, Path("."))
    fig = sweep.plot()
    assert isinstance(fig, matplotlib.figure.Figure)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "plant.parameters.M_L" and ax.get_ylabel() == "abs_error_mean_m"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["variant=x", "variant=y"]
    with pytest.raises(cosim.InputError, match="expected a column of the sweep table"):
        sweep.plot("nope")
    with pytest.raises(cosim.InputError, match="expected a swept key"):
        sweep.plot(x="passed")
