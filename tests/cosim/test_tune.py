"""cosim tune: a detuned controller tuned back to passing; resume; parallel; bad input; failed points."""

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml

import cosim
from cosim.cli import main
from cosim.studies.tune import load_tune

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def tune_file(tmp_path, body: str, name: str = "tune.yaml") -> Path:
    f = tmp_path / name
    f.write_text(body.replace("LTI", str(SCENARIOS / "lti_switched_12bit.yaml")))
    return f


def run_tune(f, trials: int, workers=None, out=None, progress=False, scheduler=None) -> tuple[int, Path]:
    """``cosim.tune`` with the exit code ``cosim tune`` gives for its result."""
    r = cosim.tune(f, trials=trials, workers=workers, out=out, scheduler=scheduler, progress=progress)
    return (3 if not r.complete else 0 if r.passed else 1), r.path


def study(out: Path):
    import optuna

    return optuna.load_study(study_name="tune", storage=f"sqlite:///{out / 'study.db'}")


DETUNED = """
base: LTI
set: {duration: 1.5, controller.lti.integrator_hz: 20.0}
space:
  controller.lti.integrator_hz: {log_uniform: [0.5, 30.0]}
seed: 0
"""


def run_lti(out: Path, *args: str) -> int:
    """``cosim run`` of the switched LTI for 1.5 s into ``out``, with extra arguments."""
    return main(["run", str(SCENARIOS / "lti_switched_12bit.yaml"), "--quiet", "--out", str(out), *args,
                 "--set", "duration=1.5"])  # fmt: skip


def test_tunes_a_detuned_lti_back_to_passing(tmp_path):
    f = tune_file(tmp_path, DETUNED)
    # the starting point is really broken: the integrator at 20 Hz fails the specs
    assert run_lti(tmp_path / "base", "--set", "controller.lti.integrator_hz=20") == 1
    code, out = run_tune(f, trials=8, workers=2, out=tmp_path / "out", progress=False)
    assert code == 0
    table = pd.read_parquet(out / "trials.parquet")
    assert len(table) == 8 and set(table["state"]) == {"COMPLETE"}
    best = yaml.safe_load((out / "best.yaml").read_text())
    hz = best["controller.lti.integrator_hz"]
    assert 0.5 <= hz <= 30.0
    assert table["objective"].min() < 1.0 and table.loc[table["objective"].idxmin(), "passed"]
    # the best point, applied with --overlay, passes the same scenario
    run_dir = tmp_path / "check"
    assert run_lti(run_dir, "--overlay", str(out / "best.yaml")) == 0
    resolved = yaml.safe_load((run_dir / "scenario.resolved.yaml").read_text())
    assert resolved["controller"]["lti"]["integrator_hz"] == pytest.approx(hz)
    for name in ("report.md", "report.html", "trials.csv", "figures/history.png", "figures/importances.png"):
        assert (out / name).is_file(), name


CHEAP = """
base: LTI
set: {duration: 0.1}
space:
  controller.lti.gain_scale: {uniform: [0.8, 1.2]}
sampler: random
"""


def test_resume_runs_only_the_missing_trials_and_recovers_running_ones(tmp_path):
    f = tune_file(tmp_path, CHEAP)
    out = tmp_path / "out"
    assert run_tune(f, trials=6, workers=1, out=out, progress=False)[0] == 0
    first = {t.number: t.datetime_start for t in study(out).trials}
    # a trial left RUNNING, as by a killed command
    s = study(out)
    s.ask()
    assert run_tune(f, trials=8, workers=1, out=out, progress=False)[0] == 0
    trials = study(out).trials
    assert len(trials) == 8  # 6 + the interrupted one (now FAIL) + 1 new: the FAIL counts towards 8
    assert {t.number: t.datetime_start for t in trials if t.number in first} == first  # the 6 not rerun
    assert trials[6].state.name == "FAIL" and "interrupted" in trials[6].user_attrs["error"]
    assert trials[7].state.name == "COMPLETE"
    # without interruption: 8 -> 10 runs exactly 2 new trials
    assert run_tune(f, trials=10, workers=1, out=out, progress=False)[0] == 0
    assert len(study(out).trials) == 10
    assert len(pd.read_csv(out / "trials.csv")) == 10


def test_resume_adds_two_trials_to_six(tmp_path):
    f = tune_file(tmp_path, CHEAP)
    out = tmp_path / "out"
    run_tune(f, trials=6, workers=2, out=out, progress=False)
    before = {t.number for t in study(out).trials}
    run_tune(f, trials=8, workers=2, out=out, progress=False)
    after = study(out).trials
    assert len(after) == 8 and {t.number for t in after} - before == {6, 7}
    assert len({t.params["controller.lti.gain_scale"] for t in after}) == 8  # a resume draws new points


def test_dask_local_cluster(tmp_path):
    pytest.importorskip("dask.distributed")
    f = tune_file(tmp_path, CHEAP)
    code, out = run_tune(f, trials=3, scheduler="local:2", out=tmp_path / "out", progress=False)
    assert code == 0
    assert list(pd.read_parquet(out / "trials.parquet")["state"]) == ["COMPLETE"] * 3


def test_invalid_points_fail_their_trials_and_the_study_goes_on(tmp_path):
    f = tune_file(
        tmp_path,
        f"""
base: {SCENARIOS / "mpc_fullstate_switched.yaml"}
set: {{duration: 0.05}}
space:
  controller.mpc.N: {{int: [1, 2]}}
sampler: random
""",
    )
    code, out = run_tune(f, trials=3, workers=1, out=tmp_path / "out", progress=False)
    assert code == 3  # every trial failed: Ns = 3 > N
    table = pd.read_csv(out / "trials.csv")
    assert set(table["state"]) == {"FAIL"} and table["error"].str.contains("Ns = 3 must be <= N").all()
    assert "No trial completed" in (out / "report.md").read_text() and (out / "report.html").is_file()


@pytest.mark.parametrize(
    "body, match",
    [
        (
            "base: LTI\nspace: {controller.lti.integrator_hzz: {uniform: [1, 2]}}\n",
            "space.controller.lti.integrator_hzz: unknown key",
        ),
        ("base: LTI\nspace: {controller.ltii.kp.0: {uniform: [1, 2]}}\n", "space.controller.ltii.kp.0"),
        ("base: LTI\nspace: {controller.lti.integrator_hz: {uniform: [2, 2]}}\n", "empty range"),
        ("base: LTI\nspace: {controller.lti.integrator_hz: {uniform: [3, 1]}}\n", "empty range"),
        ("base: LTI\nspace: {controller.lti.integrator_hz: {log_uniform: [0, 1]}}\n", "low > 0"),
        ("base: LTI\nspace: {controller.lti.kp.5: {uniform: [1, 2]}}\n", "list index"),
        ("base: LTI\nspace: {controller.lti.integrator_hz: {normal: [1, 2]}}\n", "normal: unknown key"),
        ("base: LTI\nspace: {controller.lti.integrator_hz: {uniform: [1, 2]}}\nsampler: grid\n", "sampler"),
        ("base: LTI\nspaces: {}\n", "spaces: unknown key"),
        ("base: LTI\nspace: {controller.lti.integrator_hz: {uniform: [-1, 2]}}\n", "integrator_hz"),
        (
            "base: LTI\nspace: {sensors.zero_offset_rad: {uniform: [0, 1]}}\n"
            "evaluate: {grid: {sensors.zero_offset_rad: [0.0]}}\n",
            "both searched",
        ),
    ],
)
def test_bad_tune_files_are_one_line_exit_2(tmp_path, capsys, body, match):
    f = tune_file(tmp_path, body)
    assert main(["tune", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err and str(f) in err


def test_storage_that_cannot_be_opened(tmp_path, capsys):
    f = tune_file(tmp_path, CHEAP)
    url = f"sqlite:///{tmp_path}/no/such/dir/study.db"
    assert main(["tune", str(f), "--storage", url, "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--storage" in err and url in err and "\n" not in err


def test_metric_objective_and_evaluation_set(tmp_path):
    f = tune_file(
        tmp_path,
        """
base: LTI
set: {duration: 0.1}
evaluate: {grid: {sensors.zero_offset_rad: [0.0, 3.8e-4]}}
space: {controller.lti.gain_scale: {uniform: [0.8, 1.2]}}
objective: {metric: abs_error_mean_m, reduce: max}
sampler: random
""",
    )
    spec = load_tune(f)
    assert spec.n_runs == 2
    code, out = run_tune(f, trials=2, workers=1, out=tmp_path / "out", progress=False)
    assert code == 0
    table = pd.read_csv(out / "trials.csv")
    for _, row in table.iterrows():  # the objective is the max over the two runs of the metric
        runs = [
            json.loads((out / "runs" / h / "summary.json").read_text())
            for h in study(out).trials[int(row["number"])].user_attrs["runs"]
        ]
        assert row["objective"] == pytest.approx(max(r["metrics"]["abs_error_mean_m"] for r in runs))


SHARED = """
base: LTI
set: {duration: 0.3, controller.sharing: false, specs.1.window: [0.1, 0.3]}
evaluate:
  grid: {sensors.zero_offset_rad: [0.0, 2.0e-4]}
space:
  controller.lti.gain_scale: {uniform: [0.8, 1.2]}
sampler: random
seed: 3
"""


def test_best_yaml_is_the_scored_configuration_and_a_sweep_with_it_reproduces_the_objective(tmp_path, capsys):
    f = tune_file(tmp_path, SHARED)
    code, out = run_tune(f, trials=3, workers=1, out=tmp_path / "out")
    best = yaml.safe_load((out / "best.yaml").read_text())
    # the study's own set: is in it (the bundled LTI shares the amplifier; the study ran it unshared)
    assert best["controller.sharing"] is False and best["duration"] == 0.3
    assert set(best) == {"duration", "controller.sharing", "specs.1.window", "controller.lti.gain_scale"}
    run_dir = tmp_path / "check"
    assert run_lti(run_dir, "--overlay", str(out / "best.yaml")) in (0, 1)
    assert json.loads((run_dir / "summary.json").read_text())["metrics"]["switches"] == 0  # unshared, as scored
    sweep = tmp_path / "eval.yaml"
    grid = "grid: {sensors.zero_offset_rad: [0.0, 2.0e-4]}"
    sweep.write_text(f"base: {SCENARIOS / 'lti_switched_12bit.yaml'}\n{grid}\n")
    result = cosim.sweep(sweep, out=tmp_path / "sweep", workers=1, overlay=out / "best.yaml")
    margins = [
        row[f"spec.{name}"] / limit
        for _, row in result.table.iterrows()
        for name, limit in (("line_error", 1e-3), ("abs_error_extended", 1e-5))
        if row[f"spec.{name}"] == row[f"spec.{name}"]
    ]
    trials = pd.read_csv(out / "trials.csv")
    assert max(margins) == pytest.approx(trials["objective"].min(), rel=1e-12)


def test_overlay_is_scored_kept_in_best_yaml_and_a_resume_with_another_is_refused(tmp_path, capsys):
    """``cosim tune --overlay identified.yaml``: the study scores the base with the overlay (before its own
    set:), best.yaml carries it, and the study resumes only with the same overlay."""
    f = tune_file(tmp_path, DETUNED)
    model = tmp_path / "identified.yaml"
    model.write_text("controller:\n  model:\n    parameters: {F_c1: 0.004}\n")
    out = tmp_path / "out"
    r = cosim.tune(f, trials=1, workers=1, out=out, overlay=model)
    assert r.complete == 1
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert best["controller.model.parameters.F_c1"] == 0.004 and best["duration"] == 1.5
    run = next((out / "runs").iterdir())
    scored = yaml.safe_load((run / "scenario.resolved.yaml").read_text())
    assert scored["controller"]["model"]["parameters"] == {"F_c1": 0.004}
    other = tmp_path / "other.yaml"
    other.write_text("controller.model.parameters.F_c1: 0.005\n")
    assert main(["tune", str(f), "--trials", "2", "--workers", "1", "--out", str(out), "--overlay", str(other)]) == 2
    assert "was run with --overlay" in capsys.readouterr().err
    assert main(["tune", str(f), "--trials", "1", "--workers", "1", "--out", str(out), "--quiet"]) == 2


def test_the_wiring_as_a_searched_choice(tmp_path):
    """space: {controller.amplifiers: {choice: partitions}}: the plant's wirings, each trial run on the one it
    drew, best.yaml holding it as the scenario writes it."""
    f = tune_file(tmp_path, """
base: LTI
set: {duration: 0.3, specs: [{name: line_error, signal: e_line, abs_max: 1.0e-3}]}
space:
  controller.amplifiers: {choice: partitions}
seed: 0
""")  # fmt: skip
    spec = load_tune(f)
    (d,) = spec.space
    assert d.probe_values() == [[[1, 2]], [[1], [2]]]
    code, out = run_tune(f, trials=3, out=tmp_path / "t")
    assert code == 0
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert best["controller.amplifiers"] in ([[1, 2]], [[1], [2]])
    runs = [p for p in (out / "runs").iterdir() if (p / "scenario.resolved.yaml").is_file()]
    assert 1 <= len(runs) <= 2  # three trials over the two wirings of the arm (a wiring drawn again is reused)
    for run in runs:
        s = yaml.safe_load((run / "scenario.resolved.yaml").read_text())
        assert s["controller"]["amplifiers"] in ([[1, 2]], [[1], [2]])


def test_mean_of_each_runs_worst_margin_as_the_objective():
    from types import SimpleNamespace

    from cosim.studies.tune import trial_objective

    def summary(values, passed):
        specs = [{"name": f"s{i}", "value": v, "limit": 2.0, "skipped": False} for i, v in enumerate(values)]
        return {"passed": passed, "specs": specs + [{"name": "off", "value": 99.0, "limit": 1.0, "skipped": True}]}

    runs = [summary([1.0, 3.0], False), summary([0.5, 1.0], True)]  # worst margins 1.5 and 0.5
    mean = SimpleNamespace(objective={"kind": "metric", "metric": "worst_margin", "reduce": "mean"})
    worst = SimpleNamespace(objective={"kind": "worst_margin"})
    assert trial_objective(mean, runs)[:2] == (pytest.approx(1.0), False)
    assert trial_objective(worst, runs)[0] == pytest.approx(1.5)
    most = SimpleNamespace(objective={"kind": "metric", "metric": "worst_margin", "reduce": "max"})
    assert trial_objective(most, runs)[0] == trial_objective(worst, runs)[0]
