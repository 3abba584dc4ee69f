"""Benchmarks (``cosim bench``, ``benchmarks/``): medians and p99 against a baseline in the same process.

Per-step figures are block means: the time of a block of steps divided by
its length, repeated; the median and p99 are over blocks. Timing every
single 8 us step would measure the timer as much as the step.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from .solvers import bench_daqp, bench_miqp, tail_breakdown
from .timing import stats, time_calls

__all__ = ["stats", "bench_plant_step", "run_bench", "format_bench"]


class _NullController:
    rate_hz = 1000.0

    def __init__(self):
        from controller.base import Command

        self.cmd = Command(u=np.zeros(2), pattern=0)

    def reset(self):
        pass

    def step(self, j, meas):
        return self.cmd


def bench_plant_step(fmu_path=None, blocks: int = 40, block: int = 500) -> dict:
    """Per 0.2 ms plant step: fmpy's convenience calls, raw C calls, and the master (null controller at 1 kHz)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from fmu_plant.build import builtin_fmu

    from ..fmu.plant import FmuPlant
    from ..master import simulate
    from ..sensors import Encoder

    fmu_path = fmu_path or builtin_fmu()
    dt = 2e-4
    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu_path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vin = [vr["u1"], vr["u2"]]
    vout = [vr[n] for n in ("theta1", "theta2", "theta_m1", "theta_m2", "dtheta1", "dtheta2", "dtheta_m1", "dtheta_m2")]
    conv = []
    t = 0.0
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(block):
            fmu.setReal(vin, [0.0, 0.0])
            fmu.doStep(t, dt)
            fmu.getReal(vout)
            t += dt
        conv.append((time.perf_counter() - t0) / block)
    fmu.terminate()
    fmu.freeInstance()

    p = FmuPlant(fmu_path, full_state=True)
    p.instantiate()
    raw = []
    t = 0.0
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(block):
            p.set_inputs((0.0, 0.0))
            p.do_step(t, dt)
            p.read()
            t += dt
        raw.append((time.perf_counter() - t0) / block)
    p.terminate()

    master = []
    enc = Encoder(2 * np.pi / 4096)
    for _ in range(blocks):
        p = FmuPlant(fmu_path)
        p.instantiate()
        rec = simulate(p, _NullController(), enc, block, dt, 5)
        p.terminate()
        master.append(rec.loop_s / (block + 1))
    out = {
        "fmpy_convenience": stats(np.array(conv)),
        "raw_ctypes": stats(np.array(raw)),
        "master": stats(np.array(master)),
    }
    out["ratio_master_over_raw"] = out["master"]["p50_us"] / out["raw_ctypes"]["p50_us"]
    return out


def bench_isolation(scen: Path, repeat: int = 3) -> dict:
    """Cost of running the plant loop in a supervised child (``options.isolate``) against in process.

    The same scenarios alternately with and without isolation, medians over ``repeat`` pairs: per
    plant step (loop time / rows of a 1 s LTI run at 5 kHz, the controller at every plant step) and
    per run (the whole ``run_file`` of a 1 s MPC + UKF run, figures included).
    """
    import tempfile

    from ..results.run import Run
    from ..runner import run_scenario
    from ..scenario_files import load_scenario

    def run_file(scenario, overrides, out):
        """One run written to ``out``, timed as ``cosim run`` times it (figures included)."""
        wall = time.perf_counter()
        scn, _ = load_scenario(scenario, overrides)
        run: Run = run_scenario(scn, wall_start=wall)
        run.save(out)
        return None, run.summary, out

    cases = {
        "per_step": (scen / "lti_switched_12bit.yaml", "loop_s"),
        "per_run": (scen / "mpc_ukf_switched_12bit.yaml", "wall_s"),
    }
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (scenario, field) in cases.items():
            figures = {True: [], False: []}
            for r in range(repeat + 1):  # the first pair warms the caches and is dropped
                for isolate in (False, True):
                    _, summary, _ = run_file(
                        scenario, ["duration=1.0", f"options.isolate={isolate}"], out=Path(tmp) / f"{name}{r}{isolate}"
                    )
                    v = summary["timing"][field]
                    if name == "per_step":
                        v = v / (summary["timing"]["sim_s"] / 2e-4 + 1) * 1e6  # us per plant step
                    if r:
                        figures[isolate].append(v)
            a, b = float(np.median(figures[False])), float(np.median(figures[True]))
            unit = "us" if name == "per_step" else "s"
            out[name] = {f"in_process_{unit}": a, f"isolated_{unit}": b, "ratio": b / a, "added": b - a}
    return out


def _record_instances(scenario, seconds: float, overrides=()):
    """Run a scenario in-process and record every MPC backend call and the run's time series."""
    from ..runner import execute, prepare
    from ..scenario_files import load_scenario

    # in-process: the recorder patched in below must see the calls (an isolated loop runs in a child)
    scn, base = load_scenario(scenario, [f"duration={seconds}", "options.isolate=false", *overrides])
    ctx = prepare(scn, base, str(scenario))
    calls = []
    ctrl = ctx.controller
    if getattr(ctrl, "compiled", None) is not None:  # the sample runs in C: read back each QP it solved
        orig_step = ctrl.step

        def step(j, meas):
            cmd = orig_step(j, meas)
            if cmd.info["seq"] >= 0 or cmd.info["solver_status"] != 0:
                k, f, const, last = ctrl.compiled.last_instance()
                calls.append((k, f, const, None, None, ctrl.sets[last], last))
            return cmd

        ctrl.step = step
    else:
        orig = ctrl.backend.solve

        def record(*args):
            calls.append(tuple(a.copy() if hasattr(a, "copy") else a for a in args))
            return orig(*args)

        ctrl.backend.solve = record
    rec = execute(ctx)
    return ctx, calls, rec


def _estimator_pass(est):
    """One estimator update per call, from its reset at the first sample (each timed pass starts afresh)."""

    def update(j, meas, u):
        if j == 0:
            est.reset()
        return est.update(j, meas, u)

    return update


def run_bench(
    repeat: int = 3, seconds: float = 1.5, reference_every: int = 15, miqp_instances: int = 30, progress=print
) -> dict:
    """Every figure of ``cosim bench`` (see the Real time section of docs/results.md)."""
    import platform
    from pathlib import Path

    from controller.backends import CvxpyEnumBackend, FastBackend
    from controller.base import Measurement
    from controller.mpc_data import MpcData, MpcOptions
    from controller.ukf import UkfEstimator, UkfOptions

    from ..versions import versions
    from .daqp import daqp_installed

    scen = Path(__file__).resolve().parents[2] / "scenarios"
    out: dict = {
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor(),
            "cores": os.cpu_count(),
            "python": platform.python_version(),
        },
        "versions": versions(),
    }
    progress("recording closed-loop instances (mpc_fullstate_switched) ...")
    t0 = time.perf_counter()
    ctx, calls, _ = _record_instances(scen / "mpc_fullstate_switched.yaml", seconds)
    data3 = ctx.controller.data
    fast3 = FastBackend(data3)
    out["compile_s"] = {"mpc_setup_and_warm_up": ctx.controller.precompute_s}
    t_ns3: list = []
    out["mpc_ns3"], res3 = time_calls(fast3.solve, calls, repeat, t_ns3)

    progress("full 2^10 set by branch and bound ...")
    t1 = time.perf_counter()
    opts_full = MpcOptions(N=10, Ns=10)
    data_full = MpcData(ctx.ref_ctrl, ctx.params, opts_full, data3.H.shape[0])
    calls_full = [(k, f, c0, c, up, None, last) for (k, f, c0, c, up, _s, last) in calls]  # B&B: no set built
    fast_full = FastBackend(data_full)
    fast_full.solve(*calls_full[0])
    out["compile_s"]["mpc_full_setup"] = time.perf_counter() - t1

    def full_in_order(*args):
        return fast_full.solve(*args), fast_full.n_nodes

    t_full: list = []
    out["mpc_full"], res_full = time_calls(full_in_order, calls_full, repeat, t_full)

    progress("bound-active instances: mpc_fullstate_switched_tight, Ns = 10 (B&B) ...")
    ctx_t, calls_t, _ = _record_instances(scen / "mpc_fullstate_switched_tight.yaml", seconds, ["controller.mpc.Ns=10"])
    fast_t = FastBackend(ctx_t.controller.data)
    fast_t.solve(*calls_t[0])

    def tight_in_order(*args):
        return fast_t.solve(*args), fast_t.n_nodes

    t_tight: list = []
    out["mpc_full_tight"], res_tight = time_calls(tight_in_order, calls_t, repeat, t_tight)
    out["tails"] = {
        "mpc_ns3": tail_breakdown(t_ns3, [(r, 0) for r in res3]),
        "mpc_full": tail_breakdown(t_full, res_full),
        "mpc_full_tight": tail_breakdown(t_tight, res_tight),
    }
    progress("four-axis machine: scara4_pick_place, two amplifiers of two motors ...")
    ctx4, calls4, rec4 = _record_instances(scen / "scara4_pick_place.yaml", min(seconds * 2, 3.2))
    fast4 = FastBackend(ctx4.controller.data)
    t4: list = []
    out["mpc4"], res4 = time_calls(fast4.solve, calls4, repeat, t4)
    out["mpc4"]["Ns"] = ctx4.controller.opts.Ns
    out["tails"]["mpc4"] = tail_breakdown(t4, [(r, 0) for r in res4])
    est4, r4 = ctx4.controller.estimator, ctx4.scn.ratio
    ys4, us4 = rec4.y[::r4], rec4.u[::r4]
    calls_e4 = [(j, Measurement(j * 1e-3, ys4[j]), us4[j - 1] if j else np.zeros(4)) for j in range(len(ys4))]
    out["ukf4"], _ = time_calls(_estimator_pass(est4), calls_e4, repeat)
    if daqp_installed():
        progress("DAQP's mixed-integer branch and bound on the same instances ...")
        out["daqp_ns3"], out["daqp_ns3_agrees"] = bench_daqp(data3, calls, res3, 3, repeat)
        sub_full = calls_full[:: max(len(calls_full) // 300, 1)]
        sub_res = [r for r, _ in res_full[:: max(len(calls_full) // 300, 1)]]
        out["daqp_full"], out["daqp_full_agrees"] = bench_daqp(data_full, sub_full, sub_res, 10, 1)
        out["ratio_fast_over_daqp"] = {
            "ns3_p50": out["mpc_ns3"]["p50_us"] / out["daqp_ns3"]["p50_us"],
            "ns3_p99": out["mpc_ns3"]["p99_us"] / out["daqp_ns3"]["p99_us"],
            "full_p50": out["mpc_full"]["p50_us"] / out["daqp_full"]["p50_us"],
            "full_p99": out["mpc_full"]["p99_us"] / out["daqp_full"]["p99_us"],
        }
    else:
        out["daqp_ns3"] = out["daqp_full"] = {"installed": False, "note": "pip install daqp for the DAQP peer"}

    progress(f"CVXPY reference (cvxpy_enum, CLARABEL) on every {reference_every}th instance ...")
    ref_calls = calls[::reference_every]
    cv = CvxpyEnumBackend(data3, "CLARABEL")
    out["cvxpy_reference"], ref_res = time_calls(cv.solve, ref_calls, 1)
    fast_res = res3[::reference_every]
    agree = all(
        a.seq_index == b.seq_index and abs(a.cost - b.cost) <= max(1e-9 * abs(b.cost), 1e-12)
        for a, b in zip(fast_res, ref_res, strict=True)
    )
    out["cvxpy_reference"]["agrees_with_fast"] = bool(agree)
    out["ratio_fast_over_reference"] = out["mpc_ns3"]["p50_us"] / out["cvxpy_reference"]["p50_us"]

    if miqp_instances > 0:  # 0: skip the MIQP (tens of seconds per solver)
        every = max(len(calls) // miqp_instances, 1)
        miqp_calls, miqp_expected = calls[::every][:miqp_instances], res3[::every][:miqp_instances]
        progress(f"CVXPY MIQP (backend: cvxpy) per installed solver on {len(miqp_calls)} instances ...")
        out["miqp"] = bench_miqp(data3, miqp_calls, miqp_expected)

    progress("UKF step (compiled) on recorded measurements ...")
    ctx_u, _, rec_u = _record_instances(scen / "mpc_ukf_switched_12bit.yaml", seconds)
    ratio = ctx_u.scn.ratio
    ys, us = rec_u.y[::ratio], rec_u.u[::ratio]
    est = UkfEstimator(ctx_u.ref_ctrl, ctx_u.params, UkfOptions(resolution_rad=ctx_u.scn.sensors.resolution))
    u_prev = [np.zeros(2)] + [us[j - 1] for j in range(1, len(ys))]
    ukf_calls = [(j, Measurement(j * 1e-3, ys[j]), u_prev[j]) for j in range(len(ys))]
    out["ukf"], _ = time_calls(_estimator_pass(est), ukf_calls, repeat)

    # the estimator as the bundled scenario configures it: everything it does in one 1 ms sample
    from ..controllers import _ukf

    est = _ukf(ctx_u.scn, ctx_u.ref_ctrl, ctx_u.params, "mpc_ukf_switched_12bit.yaml", ctx_u.ref_plant)
    enc, dt = ctx_u.encoder, ctx_u.scn.plant.step
    est_calls = []
    for j, (_, meas, u) in enumerate(ukf_calls):  # with every latched encoder sample, as the master hands them
        ticks = np.arange(max((j - 1) * ratio + 1, 0), j * ratio + 1)
        est_calls.append((j, Measurement(meas.t, meas.y, None, ticks * dt, enc(rec_u.x[ticks, 2:4])), u))
    out["estimator"], _ = time_calls(_estimator_pass(est), est_calls, repeat)
    out["estimator"]["update_rate"] = est.opts.update_rate
    # the same as the IMM over each motor's held and free modes (friction: karnopp_imm): four filters
    import dataclasses

    est_imm = UkfEstimator(ctx_u.ref_ctrl, ctx_u.params, dataclasses.replace(est.opts, friction="karnopp_imm"),
                           ref_fine=ctx_u.ref_plant)  # fmt: skip
    out["estimator_imm"], _ = time_calls(_estimator_pass(est_imm), est_calls, repeat)

    progress("plant step through the master ...")
    out["plant_step"] = bench_plant_step()["master"]

    progress("isolation: the same runs in process and in a supervised child ...")
    out["isolation"] = bench_isolation(scen, repeat=repeat)

    progress("closed loop: mpc_ukf_switched_12bit, 3 s ...")
    import tempfile

    from ..runner import run_scenario
    from ..scenario_files import load_scenario

    def closed_loop(name: str) -> dict:
        with tempfile.TemporaryDirectory() as tmp:
            wall = time.perf_counter()
            run = run_scenario(load_scenario(scen / f"{name}.yaml")[0], wall_start=wall)
            run.save(Path(tmp) / "run")
            summary = run.summary
        return {
            "scenario": name,
            "wall_s": summary["timing"]["wall_s"],
            "loop_s": summary["timing"]["loop_s"],
            "sim_s": summary["timing"]["sim_s"],
            "deadline_misses": summary["timing"]["deadline_misses"],
            "controller_steps": summary["timing"]["sim_s"] * 1000 + 1,
            "controller_step": summary["timing"]["controller_step"],
        }

    out["closed_loop"] = closed_loop("mpc_ukf_switched_12bit")
    progress("closed loop: scara4_pick_place, 3.2 s ...")
    out["closed_loop4"] = closed_loop("scara4_pick_place")  # the whole sample: estimator, assembly, MPC
    progress("the whole cosim run of the main job, in fresh processes ...")
    from .whole_run import bench_whole_run

    out["whole_run"] = bench_whole_run(scen / "mpc_ukf_switched_12bit.yaml", repeat=repeat + 2)  # 5 by default
    out["whole_run_figures"] = bench_whole_run(scen / "mpc_ukf_switched_12bit.yaml", repeat=repeat, figures=True)
    out["whole_run_s"] = out["whole_run"]["process_s"]
    out["bench_wall_s"] = time.perf_counter() - t0
    return out


def format_whole_run(w: dict, label: str) -> str:
    """One line: the whole process's median and spread, and each part's median."""
    parts = ("startup_imports_s", "precompute_s", "loop_s", "metrics_s", "files_s", "figures_s", "other_s")
    line = (f"{label}: {w['process_s']:.2f} s median of {w['repeat']} (min {w['process_min_s']:.2f}, max "
            f"{w['process_max_s']:.2f}); {w['outside_loop_s']:.2f} s outside the loop; "
            + ", ".join(f"{k.removesuffix('_s')} {w[k]:.2f}" for k in parts))  # fmt: skip
    if "first_report_html_s" in w:
        line += (f"; its first cosim report (figures drawn): HTML {w['first_report_html_s']:.2f} s, "
                 f"Markdown {w['first_report_md_s']:.2f} s")  # fmt: skip
    return line


def format_bench(b: dict) -> str:
    rows = [
        ("MPC N=10, Ns=3 (fast)", b["mpc_ns3"]),
        ("MPC full 2^10 (fast, B&B)", b["mpc_full"]),
        ("MPC full 2^10, bounds active (tight)", b["mpc_full_tight"]),
        ("MPC four-axis, 2 amplifiers", b["mpc4"]),
        ("UKF four-axis (compiled)", b["ukf4"]),
        ("CVXPY reference (enum, CLARABEL)", b["cvxpy_reference"]),
        ("UKF step (compiled)", b["ukf"]),
        ("estimator per 1 ms sample (bundled)", b["estimator"]),
        ("the same, friction: karnopp_imm", b["estimator_imm"]),
        ("plant step via master", b["plant_step"]),
    ]
    lines = [
        f"machine: {b['machine']['platform']}, {b['machine']['cores']} cores; "
        + ", ".join(f"{k} {v}" for k, v in b["versions"].items()),
        f"{'':36} {'p50 [us]':>10} {'p99 [us]':>10} {'max [us]':>10} {'n':>6}",
    ]
    for name, s in rows:
        lines.append(f"{name:36} {s['p50_us']:10.1f} {s['p99_us']:10.1f} {s['max_us']:10.1f} {s['n']:6d}")
    for key in ("daqp_ns3", "daqp_full"):
        d = b.get(key, {})
        if d.get("installed") is False:
            lines.append(f"{key}: {d['note']}")
        elif d:
            lines.append(
                f"{'DAQP B&B ' + key[5:]:36} {d['p50_us']:10.1f} {d['p99_us']:10.1f} {d['max_us']:10.1f} {d['n']:6d}"
                f"  (agrees with fast on {100 * b[key + '_agrees']:.0f} %)"
            )
    if "ratio_fast_over_daqp" in b:
        r = b["ratio_fast_over_daqp"]
        lines.append(
            f"fast / DAQP: Ns=3 p50 {r['ns3_p50']:.2f}, p99 {r['ns3_p99']:.2f}; full p50 {r['full_p50']:.2f}, "
            f"p99 {r['full_p99']:.2f}"
        )
    for key, t in b.get("tails", {}).items():
        lines.append(
            f"tail {key}: slowest 1 % ({t['slowest_1pct_n']}) {t['time_us_slowest']:.0f} us vs {t['time_us_rest']:.0f};"
            f" QPs {t['n_qp_slowest']:.1f} vs {t['n_qp_rest']:.1f}; nodes {t['nodes_slowest']:.0f} vs "
            f"{t['nodes_rest']:.0f}; us/QP {t['us_per_qp_slowest']:.1f} vs {t['us_per_qp_rest']:.1f}"
        )
    lines.append(
        f"fast / CVXPY reference (p50): {b['ratio_fast_over_reference']:.2e}; reference agrees: "
        f"{b['cvxpy_reference']['agrees_with_fast']}"
    )
    for cl in (b["closed_loop"], b.get("closed_loop4")):
        if cl is None:
            continue
        st = cl["controller_step"]
        lines.append(
            f"closed loop {cl['scenario']}: {cl['wall_s']:.2f} s wall (loop alone {cl['loop_s']:.2f} s) for "
            f"{cl['sim_s']:.2f} s simulated ({cl['wall_s'] / cl['sim_s']:.2f}x), deadline misses "
            f"{cl['deadline_misses']} of {int(cl['controller_steps'])}; controller sample p50 {st['p50_us']:.0f}, "
            f"p99 {st['p99_us']:.0f}, max {st['max_us']:.0f} us"
        )
    for solver, m in b.get("miqp", {}).items():
        if not m.get("installed"):
            lines.append(f"MIQP (cvxpy, {solver}): not installed (pip install 'scara-cosim[miqp]')")
            continue
        lines.append(
            f"MIQP (cvxpy, {solver}) per solve: p50 {m['p50_us'] / 1e3:.1f} ms, p99 {m['p99_us'] / 1e3:.1f} ms, "
            f"max {m['max_us'] / 1e3:.1f} ms over {m['n']} instances; agrees with fast: {m['agrees_with_fast']}"
        )
    iso = b.get("isolation")
    if iso:
        st, rn = iso["per_step"], iso["per_run"]
        lines.append(
            f"isolation: per plant step {st['in_process_us']:.2f} -> {st['isolated_us']:.2f} us "
            f"({(st['ratio'] - 1) * 100:+.1f} %); per 1 s run {rn['in_process_s']:.2f} -> {rn['isolated_s']:.2f} s "
            f"({rn['added']:+.3f} s)"
        )
    for key, label in (("whole_run", "whole cosim run"), ("whole_run_figures", "whole cosim run --figures")):
        if key in b:
            lines.append(format_whole_run(b[key], label))
    lines.append("compile/set-up (excluded above): " + ", ".join(f"{k} {v:.2f} s" for k, v in b["compile_s"].items()))
    return "\n".join(lines)
