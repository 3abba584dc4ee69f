"""The traps a new user fell into: each is now a one-line refusal (exit 2) before any work, or no trap at all."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
import yaml

from cosim.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
LTI = SCENARIOS / "lti_switched_12bit.yaml"


def refused(capsys, args: list[str], match: str, nothing_in: Path | None = None) -> str:
    """``cosim ARGS`` is exit 2 with one line matching ``match``; no run directory appeared in ``nothing_in``."""
    code = main(args)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert match in err, err
    if nothing_in is not None:
        assert not list(nothing_in.rglob("summary.json")) and not list(nothing_in.rglob("timeseries.parquet"))
    return err


def scenario(tmp_path: Path, file: str = "s.yaml", **changes) -> Path:
    data = yaml.safe_load(LTI.read_text())
    data["duration"] = 0.2
    for k, v in changes.items():
        data[k] = v
    f = tmp_path / file
    f.write_text(yaml.safe_dump(data))
    return f


def snapshot(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


# -- results are never lost or mixed --------------------------------------------------------------------------
def test_out_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    f = tmp_path / "existing.txt"
    f.write_text("keep me")
    refused(capsys, ["run", str(scenario(tmp_path)), "--out", str(f)], "expected a directory", tmp_path)
    assert f.read_text() == "keep me"


def test_overrides_without_out_never_land_on_the_files_own_results(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    f = scenario(tmp_path)
    assert main(["run", str(f), "--quiet"]) == 0
    base = tmp_path / "results" / "lti_switched_12bit"
    before = snapshot(base)
    assert main(["run", str(f), "--quiet", "--set", "sensors.encoder_bits=16"]) == 0
    assert snapshot(base) == before  # byte for byte
    (other,) = [p for p in (tmp_path / "results").iterdir() if p != base]
    assert other.name.startswith("lti_switched_12bit+") and len(other.name) == len("lti_switched_12bit+") + 8
    s = json.loads((other / "summary.json").read_text())
    assert s["source"]["overrides"] == {"sensors.encoder_bits": 16}
    assert "encoder_bits: 16" in (other / "scenario.resolved.yaml").read_text()


def test_another_scenarios_results_are_not_overwritten(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(scenario(tmp_path)), "--quiet", "--out", str(out)]) == 0
    before = snapshot(out)
    other = scenario(tmp_path, "other.yaml", name="another_scenario")
    refused(capsys, ["run", str(other), "--quiet", "--out", str(out)], "holds the results of another run")
    assert snapshot(out) == before
    assert main(["run", str(other), "--quiet", "--out", str(out), "--overwrite"]) == 0
    assert json.loads((out / "summary.json").read_text())["name"] == "another_scenario"


HOLD = textwrap.dedent(
    """
    import sys, time
    from cosim.results.lock import ResultsLock
    lock = ResultsLock(sys.argv[1], "cosim run holder.yaml").__enter__()
    print("held", flush=True)
    time.sleep(120)
    """
)


def _holder(out: Path) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    return p


def test_a_second_writer_is_refused_at_once_naming_the_holder(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(scenario(tmp_path)), "--quiet", "--out", str(out)]) == 0
    before = snapshot(out)
    holder = _holder(out)
    try:
        err = refused(capsys, ["run", str(scenario(tmp_path)), "--quiet", "--out", str(out)], "being written by")
        assert f"pid {holder.pid}" in err and "holder.yaml" in err
        assert {k: v for k, v in snapshot(out).items() if k != ".cosim.lock"} == {
            k: v for k, v in before.items() if k != ".cosim.lock"
        }
    finally:
        holder.kill()
        holder.wait()


def test_a_lock_left_by_a_killed_process_does_not_block(tmp_path):
    out = tmp_path / "out"
    holder = _holder(out)
    os.kill(holder.pid, signal.SIGKILL)
    holder.wait()
    assert (out / ".cosim.lock").is_file()  # left behind, with the dead holder in it
    assert main(["run", str(scenario(tmp_path)), "--quiet", "--out", str(out)]) == 0


def test_a_sweep_into_a_locked_folder_is_refused(tmp_path, capsys):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"base: {scenario(tmp_path)}\ngrid: {{controller.lti.gain_scale: [1.0]}}\n")
    out = tmp_path / "out"
    holder = _holder(out)
    try:
        refused(capsys, ["sweep", str(sweep), "--quiet", "--out", str(out)], "being written by", out)
    finally:
        holder.kill()
        holder.wait()


# -- files are validated whole, before any work ----------------------------------------------------------------
def test_a_pivot_without_columns_is_refused_before_any_run(tmp_path, capsys):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        f"base: {scenario(tmp_path)}\ngrid: {{controller.lti.gain_scale: [0.9, 1.0]}}\n"
        "pivot: {index: controller.lti.gain_scale, value: abs_error_mean_m}\n"
    )
    out = tmp_path / "out"
    refused(capsys, ["sweep", str(sweep), "--quiet", "--out", str(out)], "pivot.columns: required key is missing", out)
    assert not out.exists()


def test_a_pivot_of_a_key_not_swept_is_refused(tmp_path, capsys):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        f"base: {scenario(tmp_path)}\ngrid: {{controller.lti.gain_scale: [0.9, 1.0]}}\n"
        "pivot: {index: controller.lti.gain_scale, columns: sensors.encoder_bits, value: abs_error_mean_m}\n"
    )
    refused(capsys, ["sweep", str(sweep), "--quiet", "--out", str(tmp_path / "o")], "pivot.columns", tmp_path)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"duraton": 3}, "duraton: unknown key; did you mean 'duration'?"),
        (
            {"trajectory": {"kind": "waypoints", "points": [{"t": 0, "x": 0.3, "y": 0.2}]}},
            "a waypoint is {t, theta1_deg, theta2_deg} (joint angles) or {t, R, phi_deg} (polar), got {t, x, y}",
        ),
        ({"plant": {"parameters": {"M_L": -1}}}, "plant.parameters.M_L: expected >= 0.0, got -1.0 [kg]"),
        ({"plant": {"parameters": {"k1": 0}}}, "plant.parameters.k1: expected > 0.0, got 0.0 [N.m/rad]"),
        ({"plant": {"parameters": {"ML": 0.1}}}, "plant.parameters.ML: unknown parameter; did you mean 'M_L'"),
        (
            {
                "trajectory": {
                    "kind": "waypoints",
                    "points": [{"t": 0, "theta1_deg": 200, "theta2_deg": 150}, {"t": 0.5, "R": 0.4, "phi_deg": 180}],
                }
            },
            "trajectory.points[1].t: t = 0.5 s lies after duration = 0.2 s",
        ),
    ],
)
def test_scenario_mistakes_name_the_key(tmp_path, capsys, changes, match):
    refused(capsys, ["run", str(scenario(tmp_path, **changes)), "--out", str(tmp_path / "o")], match, tmp_path)


@pytest.mark.parametrize(
    "command, file, match",
    [
        ("run", "table2_sweep.yaml", "this is a sweep file, not a scenario file: use cosim sweep"),
        ("run", "tune_ukf_12bit.yaml", "this is a tune file, not a scenario file: use cosim tune"),
        ("sweep", "lti_switched_12bit.yaml", "this is a scenario file, not a sweep file: use cosim run"),
        ("tune", "table2_sweep.yaml", "this is a sweep file, not a tune file: use cosim sweep"),
    ],
)
def test_a_file_of_another_kind_names_its_command(tmp_path, capsys, command, file, match):
    refused(capsys, [command, str(SCENARIOS / file), "--out", str(tmp_path / "o")], match, tmp_path)


def test_sweep_and_tune_keys_are_checked_with_suggestions(tmp_path, capsys):
    s = scenario(tmp_path)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"base: {s}\ngird: {{controller.lti.gain_scale: [1.0]}}\n")
    refused(capsys, ["sweep", str(sweep), "--out", str(tmp_path / "o")], "gird: unknown key; did you mean 'grid'?")
    tune = tmp_path / "tune.yaml"
    tune.write_text(f"base: {s}\nevaluate: {{grid: -1}}\nspace: {{controller.lti.gain_scale: {{uniform: [1, 2]}}}}\n")
    refused(capsys, ["tune", str(tune), "--out", str(tmp_path / "o")], "evaluate.grid: Input should be a valid dict")
    tune.write_text(f"base: {s}\nspace: {{controller.lti.gain_scale: {{unifrm: [1, 2]}}}}\n")
    refused(capsys, ["tune", str(tune), "--out", str(tmp_path / "o")], "did you mean 'uniform'")


def test_validate_prints_the_resolved_file_and_schema_the_json_schema(tmp_path, capsys):
    assert main(["validate", str(LTI)]) == 0
    out = capsys.readouterr().out
    resolved = yaml.safe_load(out)
    assert resolved["controller"]["lti"]["kp"] == [1.26, 0.81] and resolved["plant"]["step"] == 2e-4
    assert main(["validate", str(SCENARIOS / "table2_sweep.yaml")]) == 0
    assert "a valid sweep of 26 runs" in capsys.readouterr().out
    assert main(["validate", str(SCENARIOS / "tune_ukf_12bit.yaml")]) == 0
    assert "a valid tune file" in capsys.readouterr().out
    refused(capsys, ["validate", str(scenario(tmp_path, duraton=1))], "did you mean 'duration'")
    for kind, key in (("scenario", "controller"), ("sweep", "grid"), ("tune", "space")):
        assert main(["schema", kind]) == 0
        assert key in json.loads(capsys.readouterr().out)["properties"]


# -- help, report, compare -------------------------------------------------------------------------------------
COMMANDS = ["run", "sweep", "tune", "report", "compare", "check-fmu", "build-fmu", "bench", "validate", "schema"]


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_a_description_an_example_and_exit_codes(capsys, command):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    usage, _, rest = text.partition("\n\n")
    assert rest.strip() and not rest.startswith("positional") and not rest.startswith("options")  # a description
    assert f"examples:\n  cosim {command}" in text and "exit codes:\n  0 " in text and "\n  2 " in text


def test_report_renders_a_sweep_directory(tmp_path, capsys):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"base: {scenario(tmp_path)}\ngrid: {{controller.lti.gain_scale: [0.9, 1.0]}}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--quiet", "--out", str(out), "--workers", "1"]) == 0
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "pass_rate" in text and "controller.lti.gain_scale" in text
    assert main(["report", str(out), "--out", str(tmp_path / "sweep.html")]) == 0
    assert (tmp_path / "sweep.html").read_text().startswith("<!doctype html>")


def test_compare_prints_units_and_the_keys_in_which_runs_differ(tmp_path, capsys):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    assert main(["run", str(scenario(tmp_path)), "--quiet", "--out", str(a)]) == 0
    args = ["run", str(scenario(tmp_path)), "--quiet", "--out", str(b), "--set", "controller.lti.gain_scale=1.1"]
    assert main(args) in (0, 1)
    other = scenario(tmp_path, "o.yaml", name="unrelated", duration=0.3)
    assert main(["run", str(other), "--quiet", "--out", str(c)]) == 0
    capsys.readouterr()
    main(["compare", str(b), str(a)])
    out = capsys.readouterr().out
    assert "| figure | unit |" in out and "| abs_error_mean_m | m |" in out
    assert "controller.lti.gain_scale (1.0 -> 1.1)" in out and "warning" not in out
    main(["compare", str(c), str(a)])
    out = capsys.readouterr().out
    assert "warning: the runs differ beyond their overrides (duration" in out


# -- check-fmu ---------------------------------------------------------------------------------------------------
def test_check_fmu_on_a_directory_says_so(tmp_path, capsys):
    (tmp_path / "modelDescription.xml").write_text("<x/>")
    refused(capsys, ["check-fmu", str(tmp_path)], "a directory (it holds an extracted FMU): pass the .fmu archive")


def _float32_copy(tmp_path: Path) -> Path:
    """The built-in FMI 3 plant with its output theta_m1 declared Float32 (nothing else changed)."""
    from fmu_plant.build import build_fmu

    src = Path(build_fmu(fmi=3))
    dst = tmp_path / "float32.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                i = text.index('name="theta_m1"')
                start = text.rindex("<Float64", 0, i)
                text = text[:start] + "<Float32" + text[start + len("<Float64") :]
                data = text.encode()
            zout.writestr(item, data)
    return dst


def test_check_fmu_refuses_float32_in_the_variable_check_and_says_the_smoke_run_was_skipped(tmp_path, capsys):
    assert main(["check-fmu", str(_float32_copy(tmp_path))]) == 2
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("variable theta_m1"))
    assert "FAIL" in line and "Float32" in line
    assert any(x.startswith("smoke run") and "SKIP" in x and "not run" in x for x in out.splitlines())


def test_check_fmu_checks_the_scenarios_parameters_without_stepping(tmp_path, capsys):
    from fmu_plant.build import build_fmu

    s = scenario(tmp_path, plant={"fmu": str(build_fmu(variant="vendor-demo")), "parameters": {"M_Load": 0.2}})
    assert main(["check-fmu", str(build_fmu(variant="vendor-demo")), "--scenario", str(s), "--no-smoke"]) == 2
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("plant.parameters"))
    assert "FAIL" in line and "no variable 'M_Load'" in line


def test_a_sweep_never_mixes_into_another_sweeps_or_a_runs_folder(tmp_path, capsys):
    s = scenario(tmp_path)
    one, two = tmp_path / "one.yaml", tmp_path / "two.yaml"
    one.write_text(f"base: {s}\ngrid: {{controller.lti.gain_scale: [1.0]}}\n")
    two.write_text(f"base: {s}\ngrid: {{controller.lti.gain_scale: [0.9]}}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(one), "--quiet", "--out", str(out), "--workers", "1"]) == 0
    before = snapshot(out)
    refused(capsys, ["sweep", str(two), "--quiet", "--out", str(out)], "holds the runs of another sweep")
    assert snapshot(out) == before
    assert main(["sweep", str(one), "--quiet", "--out", str(out), "--workers", "1"]) == 0  # the same file resumes
    run_dir = tmp_path / "run"
    assert main(["run", str(s), "--quiet", "--out", str(run_dir)]) == 0
    refused(capsys, ["sweep", str(one), "--quiet", "--out", str(run_dir)], "holds the results of a run")
