"""A recording as tables and a summary (the files of a results directory), and a directory read back."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fmu_plant.model.scara import STATE_NAMES

from ..master import Recording
from ..scenario import scenario_hash
from ..versions import versions
from .metrics import (
    amplifier_figures,
    at_bound_fraction,
    count_switches,
    evaluate_specs,
    input_columns,
    load_errors,
    motor_moving_fraction,
    pose_errors4,
)

if TYPE_CHECKING:  # loaded when a table is made (see cosim.api)
    import pandas as pd

__all__ = ["timeseries_frame", "controller_frame", "summarise", "load_run"]


def timeseries_frame(ctx, rec: Recording) -> pd.DataFrame:
    n = rec.rows
    ref = ctx.ref_plant
    cols: dict[str, np.ndarray] = {"t": rec.t}
    names = getattr(ctx.plant, "output_names", STATE_NAMES)
    for i, name in enumerate(names):
        cols[name] = rec.x[:, i]
    cols["theta1_ref"], cols["theta2_ref"] = ref.theta[:n, 0], ref.theta[:n, 1]
    four = ctx.scn.plant.model == "scara4"
    if four:
        cols["z_ref"], cols["psi_ref"] = ref.theta[:n, 2], ref.theta[:n, 3]
    K = rec.u.shape[1]
    for m in range(K):
        cols[f"theta_m{m + 1}_ref"] = ref.theta_m[:n, m]
    for m in range(K):
        cols[f"y{m + 1}"] = rec.y[:, m]
    for m in range(K):
        cols[f"u{m + 1}"] = rec.u[:, m]
    cols["pattern"] = rec.pattern
    if K == 2:  # deprecated: the paper's sigma (1 serves motor 1), for readers of the older column
        shared = ctx.scn.topology.shares
        cols["sigma"] = 1.0 - rec.pattern if shared else np.full(n, np.nan)
    if four:
        cols.update(pose_errors4(rec.x, ref.x_star[:n], ctx.params.L, ctx.params.E))
    else:
        cols.update(load_errors(rec.x[:, 0], rec.x[:, 1], ref.theta[:n, 0], ref.theta[:n, 1], ctx.params.L,
                                ctx.params.E))  # fmt: skip
    import pandas as pd

    return pd.DataFrame(cols)


def controller_frame(rec: Recording) -> pd.DataFrame:
    """Per controller step: time, compute time and the controller's own figures."""
    n = len(rec.ctrl_t)
    cols: dict[str, list] = {
        "t": list(rec.ctrl_t),
        "j": list(range(n)),
        "step_time_s": list(rec.step_time_s[:n]) if rec.step_time_s is not None else [],
    }
    keys: list[str] = []
    for info in rec.ctrl_info:
        for k in info:
            if k not in keys:
                keys.append(k)
    for k in keys:
        if k == "solve_time_s":
            continue
        vals = [info.get(k) for info in rec.ctrl_info]
        sample = next((v for v in vals if v is not None), None)
        if isinstance(sample, (np.ndarray, list, tuple)):
            width = len(sample)
            for c in range(width):
                cols[f"{k}_{c}"] = [float(v[c]) if v is not None else np.nan for v in vals]
        else:
            cols[k] = vals
    import pandas as pd

    return pd.DataFrame(cols)


def summarise(ctx, rec: Recording, ts: pd.DataFrame, wall_s: float) -> dict:
    """The run's ``summary.json``: verdict, specs, metrics, timing, provenance (``ctx``: a prepared run)."""
    scn = ctx.scn
    completed = rec.error is None and rec.rows == scn.n_ticks + 1
    t_end = float(ts["t"].iloc[-1]) if len(ts) else 0.0
    signals = {k: ts[k].to_numpy() for k in ("e_line", "e_abs", "e_z", "e_hand") if k in ts.columns}
    specs = evaluate_specs(scn.specs, ts["t"].to_numpy(), signals, t_end)
    step = rec.step_time_s[: len(rec.ctrl_t)] if rec.step_time_s is not None else np.zeros(0)
    period = 1.0 / scn.controller.rate_hz
    fallbacks = sum(1 for info in rec.ctrl_info if info.get("fallback"))
    judged = [s for s in specs if not s.skipped]
    passed = completed and bool(judged) and all(s.passed for s in judged)  # nothing judged is no pass
    resolved = scn.resolved()
    md_version = ctx.plant.md.fmiVersion if ctx.plant.md is not None else None

    def us(q):
        return float(np.percentile(step, q) * 1e6) if step.size else 0.0

    return {
        "name": scn.name,
        "status": "completed" if completed else ("interrupted" if rec.interrupted else "aborted"),
        "interrupted_by": int(rec.interrupted) or None,
        "passed": bool(passed),
        "error": rec.error,
        "specs": [s.as_dict() for s in specs],
        "specs_judged": len(judged),
        "metrics": {
            "abs_error_mean_m": float(ts["e_abs"].mean()) if len(ts) else None,
            "abs_error_max_m": float(ts["e_abs"].max()) if len(ts) else None,
            "line_error_max_m": float(ts["e_line"].abs().max()) if len(ts) else None,
            "sharing_violations": int(rec.sharing_violations),
            "switches": count_switches(ts["pattern"].to_numpy()[:: scn.ratio]),
            "solver_fallbacks": int(fallbacks),
            "u_abs_max_v": float(np.nanmax(np.abs(ts[input_columns(ts)].to_numpy()))) if len(ts) else None,
            "u_at_bound_fraction": at_bound_fraction(ts, scn.ratio, ctx.params),
            "motor_moving_fraction": motor_moving_fraction(ts, scn.specs, scn.sensors.resolution),
            "amplifiers": amplifier_figures(ts, scn.topology, scn.ratio, scn.controller.rate_hz),
        },
        "timing": {
            "wall_s": wall_s,
            "precompute_s": ctx.precompute_s,
            "loop_s": rec.loop_s,
            "sim_s": t_end,
            "controller_step": {
                "p50_us": us(50),
                "p99_us": us(99),
                "max_us": float(step.max() * 1e6) if step.size else 0.0,
            },
            "controller_steps": int(step.size),
            "deadline_misses": int(np.count_nonzero(step > period)),
            "overrun_holds": int(rec.overrun_holds),
        },
        "deterministic": not scn.options.hold_on_overrun,
        "provenance": {
            "fmu": str(ctx.fmu_path),
            "fmu_sha256": ctx.fmu_sha256,
            "fmi_version": md_version,
            "versions": versions(),
            "scenario_sha256": scenario_hash(resolved),
        },
        "source": scn.source(),
        "run": what_was_run(ctx),
        "plant_log": ctx.plant.log_lines[-50:],
    }


def what_was_run(ctx) -> dict:
    """What a report says was run: controller, estimator, encoders, payload, amplifiers, FMU, changed parameters."""
    from ..scenario import plant_model

    scn = ctx.scn
    c, sen = scn.controller, scn.sensors
    nominal = plant_model(scn).params()
    plant_params = dict(scn.plant.parameters)
    builtin = scn.plant.fmu == "builtin" or scn.plant.fmu.startswith("builtin:")
    changed = {k: v for k, v in plant_params.items() if not (builtin and getattr(nominal, k, None) == v)}
    out: dict = {
        "description": scn.description,
        "duration_s": scn.duration,
        "trajectory": scn.trajectory.kind,
        "plant_model": scn.plant.model,
        "controller": c.kind,
        "rate_hz": c.rate_hz,
        "amplifiers": c.amplifiers,
        "command_delay": c.command_delay,
        "encoder_bits": scn.sensors.encoder_bits,
        "encoder_resolution_rad": sen.resolution if sen.uniform else sen.resolutions(scn.topology.K),
        "encoder_zero_offset_rad": sen.zero_offset if sen.uniform else sen.zero_offsets(scn.topology.K),
        "payload_kg": float(plant_params.get("M_L", nominal.M_L)) if builtin else plant_params.get("M_L"),
        "plant_parameters_changed": changed,
        "model_parameters": dict(c.model.parameters),
        "u_limits_v": [ctx.params.u_m, ctx.params.u_M],
        "fmu": {
            "kind": "built-in" if builtin else "vendor",
            "name": scn.plant.fmu,
            "model": getattr(ctx.plant.md, "modelName", None),
            "guid": getattr(ctx.plant.md, "guid", None) or getattr(ctx.plant.md, "instantiationToken", None),
            "fmi_version": getattr(ctx.plant.md, "fmiVersion", None),
        },
    }
    if c.kind == "mpc":
        m = c.mpc
        out["mpc"] = {"N": m.N, "Ns": m.Ns, "form": m.form, "backend": m.backend, "Q_arm": list(m.Q_arm)}
        e = c.estimator
        out["estimator"] = {"kind": e.kind}
        if e.kind == "ukf":
            u = e.ukf
            out["estimator"].update(
                friction=u.friction,
                update_rate=u.update_rate,
                measurement=u.measurement,
                estimate_friction=u.estimate_friction,
                estimate_payload=u.estimate_payload,
                impl=u.impl,
            )
    elif c.kind == "fmu":
        out["controller_fmu"] = {"path": c.fmu, "guid": getattr(ctx.controller, "guid", None)}
    elif c.kind == "open_loop":
        ol = c.open_loop
        out["open_loop"] = {"inputs": sorted(ol.u), "table": ol.table, "interpolation": ol.interpolation}
    else:
        out["lti"] = {"kp": list(c.lti.kp), "gain_scale": c.lti.gain_scale, "integrator_hz": c.lti.integrator_hz}
    return out


def load_run(run_dir: str | Path) -> tuple[dict, pd.DataFrame]:
    """Read back a results directory: its summary and time series (a folder written before the service pattern
    was recorded is read as one: its ``sigma`` column becomes ``pattern``, its ``sharing`` the amplifiers)."""
    from .reading import read_frame, read_json, run_folder, upgrade

    run_dir = run_folder(run_dir)
    summary = read_json(run_dir / "summary.json")
    ts = read_frame(run_dir / "timeseries.parquet")
    return upgrade(summary, ts)
