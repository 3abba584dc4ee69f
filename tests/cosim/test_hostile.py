"""Hostile input and interrupted runs: each family of defect, the command or call, the exit code, the one line,
and the state of --out afterwards."""

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import yaml

import cosim
from cosim.cli import main
from cosim.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
LTI = yaml.safe_load((SCENARIOS / "lti_switched_12bit.yaml").read_text())
LTI["duration"] = 0.02


def one_line(capsys, code, want_code=2, match=None):
    err = capsys.readouterr().err.strip()
    assert code == want_code, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    if match:
        assert match in err, err
    return err


@pytest.fixture
def scn(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(LTI))
    return f


@pytest.fixture(scope="module")
def done_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("done") / "r"
    f = out.parent / "s.yaml"
    f.write_text(yaml.safe_dump(LTI))
    assert main(["run", str(f), "--quiet", "--out", str(out)]) == 0
    return out


# -- the regression gate ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("args", [["--rtol", "nan"], ["--atol", "nan"], ["--rtol", "-1"], ["--atol", "inf"]])
def test_compare_tolerances_must_be_finite_and_non_negative(done_run, capsys, args):
    code = main(["compare", str(done_run), str(done_run), *args])
    one_line(capsys, code, match=args[0])


# -- files ---------------------------------------------------------------------------------------------------------
BOMB = "\n".join(
    ["a: &a [x, x, x, x, x, x, x, x, x]"]
    + [f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]" for p, c in zip("abcdefg", "bcdefgh", strict=True)]
    + ["name: [*h, *h]"]
)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (BOMB.encode(), "alias"),
        (b"name: t\ncontroller: &c [*c]\n", "recursive"),
        (b"name: t\n\xff\xfe duration: 1\n", "not UTF-8"),
        (b"name: t\nname: u\nduration: 1\n", "given twice (lines 1 and 2)"),
        (b"{name: t, name: u}\n", "given twice"),
        (b"name: t\nduration: " + b"1" * 5000 + b"\n", "digits"),
        (b"name: t\ndescription: '" + b"x" * 1_100_000 + b"'\n", "at most 1000000"),
    ],
    ids=["alias-bomb", "recursive-alias", "not-utf8", "duplicate-key", "duplicate-flow-key", "huge-integer",
         "huge-file"],  # fmt: skip
)
def test_hostile_files_are_one_line_before_any_work(tmp_path, capsys, content, match):
    f = tmp_path / "x.yaml"
    f.write_bytes(content)
    for command in (["validate", str(f)], ["run", str(f), "--out", str(tmp_path / "out")]):
        one_line(capsys, main(command), match=match)
    assert not (tmp_path / "out").exists()


def test_a_directory_given_as_a_file_is_said_to_be_one(tmp_path, capsys):
    one_line(capsys, main(["validate", str(tmp_path)]), match="a directory, not a file")


@pytest.mark.parametrize(
    ("set_", "key"),
    [
        ("duration=" + "1" * 5000, "duration"),
        ("description=" + "x" * 20000, "characters"),
        ("controller.lti.lowpass_hz=1e300", "Nyquist"),
        ("controller.lti.notch_hz=2600", "Nyquist"),
        ("controller.lti.lowpass_zeta=0", "lowpass_zeta"),
        ("name=..", "not starting with '.'"),
        ("name=../escape", "name"),
        ("specs=[{name: a, signal: e_abs, max: 1}, {name: a, signal: e_line, abs_max: 1}]", "each spec needs"),
    ],
)
def test_values_out_of_range_are_one_line(scn, tmp_path, capsys, set_, key):
    code = main(["run", str(scn), "--set", set_, "--out", str(tmp_path / "out")])
    one_line(capsys, code, match=key)
    assert not (tmp_path / "out").exists()


def test_kappa_must_leave_the_sigma_points_real(tmp_path, capsys):
    code = main(["run", str(SCENARIOS / "mpc_ukf_switched_12bit.yaml"), "--set", "controller.estimator.ukf.kappa=-100",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    one_line(capsys, code, match="expected kappa > -10")


def test_a_name_never_writes_outside_the_results_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({**LTI, "name": ".."}))
    one_line(capsys, main(["run", str(f)]), match="name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_rate_that_divides_nothing_says_what_it_wants(scn):
    with pytest.raises(InputError, match="plant rate divided by a whole number"):
        cosim.load_scenario(scn, set={"plant.step": 3e-4, "controller.rate_hz": 1000, "duration": 0.003})


# -- the resource budget ----------------------------------------------------------------------------------------
def test_a_run_beyond_the_memory_budget_is_refused_with_its_estimate(scn, tmp_path, capsys):
    code = main(["run", str(scn), "--set", "duration=2000", "--out", str(tmp_path / "out")])
    err = one_line(capsys, code, match="this run needs about 36,150 MB (10,000,000 plant steps")
    assert "above the budget of 4,000 MB" in err and "--budget memory_mb" in err
    assert not (tmp_path / "out").exists()
    one_line(capsys, main(["validate", str(scn), "--budget", "memory_mb=100"]), match="above the budget of 100 MB")
    assert main(["validate", str(scn), "--budget", "memory_mb=200"]) == 0  # 150 MB and a few for 100 steps


def test_a_raised_budget_does_not_make_memory(scn, tmp_path, capsys):
    code = main(["run", str(scn), "--set", "duration=1e7", "--budget", "memory_mb=1e12", "--out", str(tmp_path / "o")])
    one_line(capsys, code, match="more than half of the")
    assert not (tmp_path / "o").exists()


def test_the_switching_set_is_budgeted(tmp_path, capsys):
    code = main(["run", str(SCENARIOS / "mpc_ukf_switched_12bit.yaml"), "--set", "controller.mpc.N=30", "--set",
                 "controller.mpc.Ns=30", "--out", str(tmp_path / "o")])  # fmt: skip
    one_line(capsys, code, match="|S| = 1,073,741,824 sequences")


def test_a_billion_point_grid_is_refused_before_it_is_expanded(scn, tmp_path, capsys):
    values = list(range(1000))
    sweep = {"base": str(scn), "grid": {"sensors.zero_offset_rad": values, "plant.parameters.M_L": values,
                                          "controller.lti.gain_scale": values}}  # fmt: skip
    f = tmp_path / "sw.yaml"
    f.write_text(yaml.safe_dump(sweep))
    code = main(["sweep", str(f), "--out", str(tmp_path / "o")])  # expanded first, this would never return
    one_line(capsys, code, match="1,000,000,000 runs")
    assert not (tmp_path / "o").exists()


def test_workers_are_budgeted_and_checked(tmp_path, capsys):
    f = SCENARIOS / "payload_sweep.yaml"
    one_line(capsys, main(["sweep", str(f), "--workers", "10000", "--out", str(tmp_path / "o")]), match="10000 workers")
    with pytest.raises(InputError, match="whole number of workers"):
        cosim.sweep(f, workers="2", out=tmp_path / "o")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("budget", ["foo=1", "memory_mb=abc", "runs=-1", "memory_mb"])
def test_a_bad_budget_is_one_line(scn, capsys, budget):
    one_line(capsys, main(["validate", str(scn), "--budget", budget]), match="--budget")


# -- damaged results and writes -------------------------------------------------------------------------------------
@pytest.mark.parametrize("damage", ["truncate-summary", "truncate-parquet", "summary-is-a-list", "no-summary"])
def test_damaged_results_folders_are_one_line(done_run, tmp_path, capsys, damage):
    d = tmp_path / "d"
    shutil.copytree(done_run, d)
    name = "timeseries.parquet" if "parquet" in damage else "summary.json"
    f = d / name
    if damage.startswith("truncate"):
        f.write_bytes(f.read_bytes()[:100])
    elif damage == "summary-is-a-list":
        f.write_text("[1, 2]")
    else:
        f.unlink()
    one_line(capsys, main(["report", str(d)]), match=str(d))
    if "parquet" not in damage:
        one_line(capsys, main(["compare", str(d), str(done_run)]), match=str(d))
    with pytest.raises(InputError, match=str(d)):
        cosim.load_run(d)


def test_report_figures_onto_a_file_is_one_line(done_run, tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    one_line(capsys, main(["report", str(done_run), "--figures", str(tmp_path / "f")]), match="a file")


def test_a_full_disk_leaves_the_previous_results_and_names_the_path(done_run, tmp_path, monkeypatch):
    from cosim.results import atomic
    from cosim.results.atomic import WriteFailed

    d = tmp_path / "d"
    shutil.copytree(done_run, d)
    before = (d / "timeseries.parquet").read_bytes()
    run = cosim.load_run(d)
    real = atomic.os.replace

    def full(src, dst):
        if str(dst).endswith("timeseries.parquet"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", full)
    with pytest.raises(WriteFailed, match=r"timeseries\.parquet: cannot write it \(No space left on device\)"):
        run.save(d, overwrite=True)
    assert (d / "timeseries.parquet").read_bytes() == before
    assert not list(d.glob(".*.tmp"))  # no half-written file left beside it
    assert not (d / "summary.json").exists()  # the folder no longer claims a finished run


# -- the API ------------------------------------------------------------------------------------------------------
def test_the_api_names_what_it_was_given(scn, tmp_path):
    run = cosim.run(scn, set="duration=0.004")  # one KEY=VALUE string is one override
    assert run.summary["timing"]["sim_s"] == pytest.approx(0.004)
    for kwargs, match in (({"set": {1: 2}}, "dotted keys"), ({"out": 123}, "expected a path"),
                          ({"set": [1]}, "KEY=VALUE strings")):  # fmt: skip
        with pytest.raises(InputError, match=match):
            cosim.run(scn, **kwargs)


# -- verdicts ---------------------------------------------------------------------------------------------------
def test_a_run_with_no_spec_judged_does_not_pass(scn, tmp_path, capsys):
    specs = "specs=[{name: late, signal: e_abs, window: [5, 6], max: 1}]"
    code = main(["run", str(scn), "--set", specs, "--out", str(tmp_path / "o")])
    out = capsys.readouterr().out
    assert code == 1 and "no spec was judged" in out
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["passed"] is False and s["specs_judged"] == 0


# -- FMU archives ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("entry", ["/etc/evil", "../../evil.txt", "resources/../../evil"])
def test_an_fmu_that_would_unpack_outside_is_refused(tmp_path, capsys, scn, entry):
    from fmu_plant.build import builtin_fmu

    fmu = tmp_path / "x.fmu"
    shutil.copy(builtin_fmu(), fmu)
    with zipfile.ZipFile(fmu, "a") as z:
        z.writestr(entry, "x")
    one_line(capsys, main(["check-fmu", str(fmu)]), match="unsafe entry")
    code = main(["run", str(scn), "--set", f"plant.fmu={fmu}", "--out", str(tmp_path / "o")])
    one_line(capsys, code, match="unsafe entry")
    assert not (tmp_path / "evil.txt").exists() and not Path("/etc/evil").exists()


def test_export_of_garbage_is_refused_before_any_building(tmp_path, capsys):
    g = tmp_path / "g.yaml"
    g.write_text("garbage")
    one_line(capsys, main(["export-controller", str(g), "--out", str(tmp_path / "c.fmu")]), match="mapping")
    code = main(["export-controller", str(SCENARIOS / "mpc_fullstate_switched.yaml"), "--out", str(tmp_path / "c.fmu")])
    err = one_line(capsys, code, match="full state")
    assert "precomputing" not in err and not (tmp_path / "c.fmu").exists()


# -- interruptions ----------------------------------------------------------------------------------------------
def _cosim(*args, **kw):
    # Ctrl-C as in a terminal even when the tests run in the background (a shell's background job inherits
    # SIGINT ignored, and Python then keeps it ignored)
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from cosim.cli import entry; sys.argv = ['cosim', *sys.argv[1:]]; entry()")
    return subprocess.Popen([sys.executable, "-c", code, *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True, **kw)  # fmt: skip


def _wait_for_child(pid: int, timeout: float = 60.0) -> list[int]:
    """The pids of ``pid``'s children once it has one (the isolated plant process)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        found = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
        kids = [int(k) for k in found]
        if kids:
            return kids
        time.sleep(0.05)
    raise AssertionError("the run never started its plant process")


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(sys.platform != "linux", reason="process tree via /proc")
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_keeps_what_it_recorded(tmp_path, scn, sig, code):
    out = tmp_path / "o"
    p = _cosim("run", str(scn), "--set", "duration=60", "--out", str(out), "--quiet")
    kids = _wait_for_child(p.pid)
    time.sleep(1.0)  # into the loop
    os.kill(p.pid, sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == code, err.decode()[-2000:]
    assert "Traceback" not in err.decode()
    time.sleep(0.2)
    assert not any(_alive(k) for k in kids)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["interrupted_by"] == sig and not s["passed"]
    assert 0 < s["timing"]["sim_s"] < 60 and f"interrupted by {signal.Signals(sig).name}" in s["error"]
    ts = cosim.load_run(out).timeseries
    assert len(ts) > 1 and ts["t"].iloc[-1] == pytest.approx(s["timing"]["sim_s"])
    # the same scenario again into the interrupted folder replaces it whole (here: a shorter, finished run)
    assert main(["run", str(scn), "--set", "duration=60", "--set", "duration=0.02", "--out", str(out), "--quiet",
                 "--overwrite"]) == 0  # fmt: skip
    again = cosim.load_run(out)
    assert again.status == "completed" and len(again.timeseries) == 101


@pytest.mark.skipif(sys.platform != "linux", reason="process tree via /proc")
def test_sigkill_of_a_run_leaves_no_process(tmp_path, scn):
    p = _cosim("run", str(scn), "--set", "duration=60", "--out", str(tmp_path / "o"), "--quiet")
    kids = _wait_for_child(p.pid)
    os.kill(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    t0 = time.monotonic()
    while any(_alive(k) for k in kids) and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    assert not any(_alive(k) for k in kids)


@pytest.mark.skipif(sys.platform != "linux", reason="signals")
def test_an_interrupted_sweep_resumes_to_the_uninterrupted_table(tmp_path, scn):
    # ten runs of 1 s: the signal must find work left however fast the runs are (with six of 0.6 s the sweep
    # sometimes finished between the second summary and the signal, and rightly exited 0)
    sweep = {"base": str(scn), "set": {"duration": 1.0},
             "grid": {"sensors.zero_offset_rad": [k * 1e-4 for k in range(10)]}}  # fmt: skip
    f = tmp_path / "sw.yaml"
    f.write_text(yaml.safe_dump(sweep))
    whole = tmp_path / "whole"
    assert main(["sweep", str(f), "--workers", "1", "--quiet", "--out", str(whole)]) == 0
    cut = tmp_path / "cut"
    p = _cosim("sweep", str(f), "--workers", "1", "--quiet", "--out", str(cut))
    t0 = time.monotonic()
    while len(list(cut.glob("*/summary.json"))) < 2 and time.monotonic() - t0 < 120:
        time.sleep(0.05)
    assert p.poll() is None, "the sweep finished before it could be interrupted"
    os.kill(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err.decode()[-2000:]
    assert "Interrupted" in (cut / "sweep.md").read_text()
    finished = len(list(cut.glob("*/summary.json")))
    assert 2 <= finished < 10
    assert main(["sweep", str(f), "--workers", "1", "--quiet", "--out", str(cut)]) == 0
    import pandas as pd

    timing = ["wall_s", "controller_p99_us", "reused"]
    a = pd.read_parquet(whole / "sweep.parquet").drop(columns=timing, errors="ignore")
    b = pd.read_parquet(cut / "sweep.parquet").drop(columns=timing, errors="ignore")
    pd.testing.assert_frame_equal(a, b)
