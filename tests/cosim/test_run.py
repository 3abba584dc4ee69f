"""`cosim run` end to end: files, verdicts, exit codes, determinism, aborts."""

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cosim.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
FILES = (
    "timeseries.parquet",
    "controller.parquet",
    "summary.json",
    "scenario.resolved.yaml",
    "report.md",
    "report.html",
)
FIGURES = ("figures/abs_error.png", "figures/line_error.png", "figures/commands.png")


@pytest.fixture(scope="module")
def switched_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "lti_switched_12bit"
    junit = out.parent / "junit.xml"
    code = main(
        ["run", str(SCENARIOS / "lti_switched_12bit.yaml"), "--out", str(out), "--junit", str(junit), "--quiet"]
    )
    return code, out, junit


def test_switched_lti_writes_every_file(switched_run):
    code, out, _ = switched_run
    for f in FILES:
        assert (out / f).is_file(), f
    # the figures are drawn when first asked (cosim report), and the report says so meanwhile
    assert not any((out / f).exists() for f in FIGURES)
    assert f"The figures are not drawn yet: `cosim report {out}` draws them." in (out / "report.md").read_text()
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert len(ts) == 15001 and ts["t"].iloc[-1] == pytest.approx(3.0)
    assert np.allclose(np.diff(ts["t"]), 2e-4)
    assert (ts["u1"] * ts["u2"] == 0).all()
    for col in ("theta1", "dtheta_m2", "theta_m1_ref", "y1", "u2", "sigma", "x_load_ref", "e_line", "e_abs"):
        assert col in ts.columns
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["metrics"]["sharing_violations"] == 0
    assert s["metrics"]["switches"] == 15000  # alternates every sample at 5 kHz
    assert {"abs_error_mean_m", "line_error_max_m", "solver_fallbacks"} <= set(s["metrics"])
    moving = s["metrics"]["motor_moving_fraction"]  # per windowed spec, per motor; specs list unchanged
    assert set(moving) == {"abs_error_extended", "abs_error_retracted"} and all(len(v) == 2 for v in moving.values())
    assert all(0.0 <= f <= 1.0 for v in moving.values() for f in v)
    assert [x["name"] for x in s["specs"]] == ["line_error", "abs_error_extended", "abs_error_retracted"]
    assert {"p50_us", "p99_us", "max_us"} == set(s["timing"]["controller_step"])
    assert len(s["provenance"]["fmu_sha256"]) == 64 and s["provenance"]["fmi_version"] == "2.0"


def test_exit_code_is_the_verdict_and_junit_agrees(switched_run):
    code, out, junit = switched_run
    s = json.loads((out / "summary.json").read_text())
    assert code == (0 if s["passed"] else 1)
    suite = ET.parse(junit).getroot()
    assert int(suite.get("tests")) == 3 and int(suite.get("failures")) == sum(not x["passed"] for x in s["specs"])


def test_failing_spec_exits_1_with_junit_failure(tmp_path):
    junit = tmp_path / "j.xml"
    code = main(
        [
            "run",
            str(SCENARIOS / "lti_12bit.yaml"),
            "--out",
            str(tmp_path / "r"),
            "--quiet",
            "--junit",
            str(junit),
            "--set",
            "duration=1.0",
            "--set",
            "specs=[{name: tight, signal: e_abs, window: [0.9, 1.0], max: 1.0e-8},"
            " {name: later, signal: e_abs, window: [2.3, 2.8], max: 1.0e-5}]",
        ]
    )
    assert code == 1
    root = ET.parse(junit).getroot()
    assert root.find("testcase[@name='tight']/failure") is not None
    assert root.find("testcase[@name='later']/skipped") is not None  # window after the run's end
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["specs"][1]["skipped"] and s["specs"][1]["passed"] is None


@pytest.mark.parametrize(
    "override, key",
    [
        ("controller.sharring=true", "controller.sharring: unknown key"),
        ("controller.rate_hz=3000", "controller.rate_hz: 3000 does not divide"),
        ("plant.fmu=missing/plant.fmu", "plant.fmu: FMU file not found"),
    ],
)
def test_bad_scenarios_exit_2_with_one_line(tmp_path, capsys, override, key):
    code = main(["run", str(SCENARIOS / "lti_12bit.yaml"), "--out", str(tmp_path), "--set", override])
    err = capsys.readouterr().err
    assert code == 2
    assert key in err and len(err.strip().splitlines()) == 1 and "lti_12bit.yaml" in err
    assert not (tmp_path / "summary.json").exists()


@pytest.mark.parametrize("name", ["lti_switched_12bit", "mpc_ukf_switched_12bit"])
def test_same_scenario_same_numbers(tmp_path, name):
    dirs = []
    for k in range(2):
        d = tmp_path / f"r{k}"
        code = main(["run", str(SCENARIOS / f"{name}.yaml"), "--out", str(d), "--quiet", "--set", "duration=0.6"])
        assert code in (0, 1)
        dirs.append(d)
    a, b = (pd.read_parquet(d / "timeseries.parquet") for d in dirs)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    # estimates, costs and chosen sequences too, not only the plant (compute times excepted)
    ca, cb = (
        pd.read_parquet(d / "controller.parquet").drop(columns=["step_time_s", "solve_time_s"], errors="ignore")
        for d in dirs
    )
    pd.testing.assert_frame_equal(ca, cb, check_exact=True)


@pytest.mark.parametrize(
    "variant, status", [("fault-demo", "Error"), ("discard-demo", "Discard"), ("fatal-demo", "Fatal")]
)
def test_fmu_failing_mid_run_exits_3_and_keeps_the_data(tmp_path, capsys, variant, status):
    from fmu_plant.build import build_fmu

    fault_fmu = build_fmu(out=tmp_path / f"{variant}.fmu", variant=variant)
    out = tmp_path / "r"
    code = main(
        ["run", str(SCENARIOS / "lti_12bit.yaml"), "--out", str(out), "--quiet", "--set", f"plant.fmu={fault_fmu}"]
    )
    assert code == 3
    err = capsys.readouterr().err
    assert "injected fault" in err and f"returned {status}" in err
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert len(ts) == 2501 and ts["t"].iloc[-1] == pytest.approx(0.5)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "aborted" and not s["passed"] and f"fmi2DoStep at t = 0.5 s returned {status}" in s["error"]
    assert any("injected fault" in line for line in s["plant_log"])
    assert [x["skipped"] for x in s["specs"]] == [False, True, True]
    for f in FILES:
        assert (out / f).is_file(), f


def test_report_command_md_and_html(switched_run, tmp_path, capsys):
    _, out, _ = switched_run
    assert main(["report", str(out)]) == 0
    md = capsys.readouterr().out
    assert "| abs_error_retracted |" in md and "lti_switched_12bit" in md
    assert f"]({out}/figures/abs_error.png)" in md  # links to the figures, for a CI summary
    for f in FIGURES:  # drawn by the report, and the run's own reports now show them
        assert (out / f).is_file(), f
    assert "](figures/abs_error.png)" in (out / "report.md").read_text()
    assert "not drawn yet" not in (out / "report.md").read_text()
    other = tmp_path / "copy"
    shutil.copytree(out, other)
    page = tmp_path / "cmp.html"
    assert main(["report", str(out), str(other), "--out", str(page)]) == 0
    html = page.read_text()
    # every figure inline, each overlaying both runs: path, joints, errors, commands, step times (LTI: no estimator)
    assert html.count("data:image/png;base64,") == 6 and "Comparison" in html
    assert main(["report", str(tmp_path / "nope")]) == 2


@pytest.mark.parametrize("name", ["mpc_fullstate_switched", "mpc_fullstate_switched_tight"])
def test_mpc_scenarios_pass_the_papers_specs(tmp_path, name):
    out = tmp_path / name
    assert main(["run", str(SCENARIOS / f"{name}.yaml"), "--out", str(out), "--quiet"]) == 0
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert (ts["u1"] * ts["u2"] == 0).all()
    s = json.loads((out / "summary.json").read_text())
    assert s["metrics"]["solver_fallbacks"] == 0 and s["metrics"]["switches"] > 100
    limit = 1.5 if name.endswith("tight") else 10.0
    assert s["metrics"]["u_abs_max_v"] <= limit
    if name.endswith("tight"):
        assert s["metrics"]["u_abs_max_v"] == limit  # the bounds really were active


def test_options_reach_the_master(tmp_path):
    """Scenario options are wired through: a hold on overrun marks the run non-deterministic."""
    out = tmp_path / "r"
    assert main(
        [
            "run",
            str(SCENARIOS / "lti_12bit.yaml"),
            "--out",
            str(out),
            "--quiet",
            "--set",
            "duration=0.2",
            "--set",
            "options.hold_on_overrun=true",
            "--set",
            "controller.command_delay=true",
        ]
    ) in (0, 1)
    s = json.loads((out / "summary.json").read_text())
    assert s["deterministic"] is False and "overrun_holds" in s["timing"]


def test_figures_drawn_in_parallel_equal_the_serial_ones(tmp_path, monkeypatch):
    import json
    import os

    import pandas as pd

    import cosim
    from cosim.results import figures, report

    out = cosim.run(SCENARIOS / "lti_switched_12bit.yaml", set=["duration=0.3"], out=tmp_path / "r").path
    summary, ts = json.loads((out / "summary.json").read_text()), pd.read_parquet(out / "timeseries.parquet")
    runs = [(summary["name"], summary, ts)]
    serial = report.figures(runs, parallel=False)
    assert report.figures(runs, parallel=True) == serial
    # the report draws from columns read without pandas: the same PNGs, byte for byte
    from cosim.results.reading import read_columns

    assert report.figures([(summary["name"], summary, read_columns(out / "timeseries.parquet"))],
                          parallel=False) == serial  # fmt: skip
    parent = os.getpid()
    draw = figures.DRAW["abs_error"]

    def fails_in_the_child(r):
        if os.getpid() != parent:
            raise RuntimeError("child")
        return draw(r)

    monkeypatch.setitem(figures.DRAW, "abs_error", fails_in_the_child)
    assert report.figures(runs, parallel=True) == serial  # drawn in the parent instead


def test_figures_now_with_the_option(tmp_path):
    out = tmp_path / "o"
    assert main(["run", str(SCENARIOS / "lti_switched_12bit.yaml"), "--set", "duration=0.3", "--figures",
                 "--out", str(out), "--quiet"]) in (0, 1)  # fmt: skip
    for f in FIGURES:
        assert (out / f).is_file(), f
    assert "](figures/abs_error.png)" in (out / "report.md").read_text()
