"""Isolation: a crashing or hanging plant FMU costs only its run; results are those of the in-process loop."""

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd
import pytest

import cosim
from cosim.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
LTI = str(SCENARIOS / "lti_switched_12bit.yaml")


def run(tmp_path, *sets, scenario=LTI):
    out = tmp_path / "run"
    args = ["run", scenario, "--quiet", "--out", str(out), "--junit", str(tmp_path / "junit.xml")]
    for s in sets:
        args += ["--set", s]
    return main(args), out


@pytest.mark.parametrize(
    "variant, message",
    [
        ("segv-demo", "FMU crashed (SIGSEGV) at t = 0.5 s in fmi2DoStep"),
        ("abort-demo", "FMU crashed (SIGABRT) at t = 0.5 s in fmi2DoStep"),
        ("exit-demo", "the plant process exited (status 3) at t = 0.5 s in fmi2DoStep: the FMU called exit()"),
        ("hang-demo", "watchdog: no plant or controller step completed for 2 s; fmi2DoStep did not return (t = 0.5 s)"),
    ],
)
def test_a_crash_or_hang_mid_run_keeps_the_data(tmp_path, capsys, variant, message):
    code, out = run(tmp_path, "duration=1.0", f"plant.fmu=builtin:{variant}", "options.watchdog_s=2")
    assert code == 3
    assert message in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "aborted" and message in summary["error"]
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert ts["t"].iloc[-1] == pytest.approx(0.5) and len(ts) == 2501 and ts["theta1"].notna().all()
    ctrl = pd.read_parquet(out / "controller.parquet")
    assert len(ctrl) == 2501  # the LTI runs at 5 kHz: one controller row per plant row
    assert (out / "report.md").is_file() and not (out / "figures").exists()  # drawn when asked:
    assert main(["report", str(out)]) == 0 and (out / "figures" / "abs_error.png").is_file()
    cases = {c.get("name"): c for c in ET.parse(tmp_path / "junit.xml").getroot().iter("testcase")}
    assert message in cases["run"].find("error").get("message")  # the failing `run` case


def test_a_crash_in_instantiate(tmp_path, capsys):
    code, out = run(tmp_path, "duration=1.0", "plant.fmu=builtin:segv-instantiate-demo")
    assert code == 3
    assert "FMU crashed (SIGSEGV) at t = 0 s in fmi2Instantiate" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "aborted" and len(pd.read_parquet(out / "timeseries.parquet")) == 0


@pytest.mark.parametrize(
    "scenario, sets",
    [
        ("lti_switched_12bit.yaml", ["duration=0.3"]),
        ("mpc_ukf_switched_12bit.yaml", ["duration=0.3"]),
        ("mpc_fullstate_switched_tight.yaml", ["duration=0.3"]),
        ("vendor_demo_fmi3.yaml", ["duration=0.1"]),
    ],
)
def test_isolated_and_in_process_runs_are_bit_identical(tmp_path, scenario, sets):
    outs = {}
    for isolate in (True, False):
        out = tmp_path / str(isolate)
        args = ["run", str(SCENARIOS / scenario), "--quiet", "--out", str(out), "--set", f"options.isolate={isolate}"]
        for s in sets:
            args += ["--set", s]
        assert main(args) in (0, 1)
        outs[isolate] = out
    a, b = (pd.read_parquet(outs[k] / "timeseries.parquet") for k in (True, False))
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    ca, cb = (pd.read_parquet(outs[k] / "controller.parquet").drop(columns="step_time_s") for k in (True, False))
    pd.testing.assert_frame_equal(ca, cb, check_exact=True)
    sa, sb = (json.loads((outs[k] / "summary.json").read_text()) for k in (True, False))
    assert sa["specs"] == sb["specs"] and sa["metrics"] == sb["metrics"]


def sweep_file(tmp_path, scheduler_note=""):
    f = tmp_path / "sweep.yaml"
    f.write_text(
        f"""
base: {LTI}
set: {{duration: 0.6}}
variants:
  crash: {{plant: {{fmu: "builtin:segv-demo"}}}}
  good: {{}}
grid: {{sensors.zero_offset_rad: [0.0, 1.0e-4, 2.0e-4]}}
"""
    )
    return f


@pytest.mark.parametrize("scheduler", [None, "local:2"])
def test_a_crashing_variant_costs_only_its_own_runs(tmp_path, scheduler):
    if scheduler:
        pytest.importorskip("dask.distributed")
    result = cosim.sweep(sweep_file(tmp_path), out=tmp_path / "out", workers=2, scheduler=scheduler)
    table = result.table
    assert not result.completed
    crash = table[table["variant"] == "crash"]
    good = table[table["variant"] == "good"]
    assert len(crash) == 3 and len(good) == 3
    assert (good["status"] == "completed").all() and good["abs_error_mean_m"].notna().all()
    assert (crash["status"] == "aborted").all()
    assert crash["error"].str.contains(r"FMU crashed \(SIGSEGV\) at t = 0.5 s in fmi2DoStep").all()


def test_check_fmu_smoke_run_crash_is_a_fail_line(tmp_path, capsys):
    from fmu_plant.build import build_fmu

    fmu = build_fmu(variant="segv-first-step-demo")
    assert main(["check-fmu", str(fmu)]) == 2
    out = capsys.readouterr().out
    assert "smoke run" in out and "crashed (SIGSEGV) in fmi2DoStep" in out


@pytest.mark.parametrize(
    "sets, match",
    [
        (["options.watchdog_s=0"], "options.watchdog_s"),
        (["options.watchdog_s=-1"], "options.watchdog_s"),
        (["duration=1e7"], "duration: this run needs about 180,000,150 MB (50,000,000,000 plant steps"),
    ],
)
def test_bad_options_and_a_run_too_large_for_memory(tmp_path, capsys, sets, match):
    code, _ = run(tmp_path, *sets)
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err


def test_a_signal_during_the_fork_is_kept_not_lost(monkeypatch):
    """The fork runs the interpreter's at-fork hooks; a KeyboardInterrupt raised in one is printed and lost. The
    signal is held while the fork runs and returned, and the handler of before is back afterwards."""
    import os
    import signal

    from cosim.fmu import supervise

    real_fork = os.fork

    def fork_with_ctrl_c():
        os.kill(os.getpid(), signal.SIGINT)  # as if Ctrl-C came while forking
        return real_fork()

    monkeypatch.setattr(os, "fork", fork_with_ctrl_c)
    # Ctrl-C raising KeyboardInterrupt, as in a terminal (a background job inherits SIGINT ignored)
    outer = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        before = signal.getsignal(signal.SIGINT)
        pid, caught = supervise.fork()  # a plain os.fork would raise KeyboardInterrupt here, in both processes
        if pid == 0:
            os._exit(7 if signal.getsignal(signal.SIGINT) is signal.SIG_DFL else 8)
        after = signal.getsignal(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, outer)
    _, status = os.waitpid(pid, 0)
    assert caught == signal.SIGINT
    assert os.WEXITSTATUS(status) == 7  # the child: Ctrl-C ends it
    assert after is before


def test_a_run_interrupted_as_its_plant_process_starts_is_recorded_interrupted(tmp_path, monkeypatch, capsys):
    """SIGTERM while the run forks its plant process: the run stops there, recorded as interrupted (exit 143),
    not a run that goes on or a folder without its summary."""
    import signal

    from cosim.fmu import isolation

    real = isolation.fork

    def fork_with_sigterm():
        pid, _ = real()
        return pid, signal.SIGTERM

    monkeypatch.setattr(isolation, "fork", fork_with_sigterm)
    code, out = run(tmp_path, "duration=1.0")
    assert code == 143
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["interrupted_by"] == signal.SIGTERM
    assert "interrupted by SIGTERM at t = 0 s" in summary["error"]
