"""The commissioning experiments: run on the scenario's plant FMU through the same master, encoders and
amplifier as a run, recording only what a drive sees (the quantised motor angles and its own commands)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..runner import execute, make_trajectory, nominal_params, prepare
from ..scenario import Scenario, parse_scenario
from ..scenario_identify import ExperimentCfg

__all__ = ["ExperimentData", "experiment_scenario", "excitation", "run_experiment", "save_data", "load_data"]


@dataclass
class ExperimentData:
    """What one experiment recorded, at the plant rate: enough to redo a fit without the FMU."""

    name: str
    dt: float
    y: np.ndarray  # (n, 2) quantised motor angles the drive read at each plant step [rad]
    u: np.ndarray  # (n, 2) the commands it applied [V]
    error: str | None = None  # why the experiment stopped early, if it did

    @property
    def n(self) -> int:
        return len(self.y)


def experiment_scenario(scn: Scenario, exp: ExperimentCfg, file: str = "<scenario>") -> Scenario:
    """The run an experiment is: the scenario's plant, encoders and amplifier, the switched LTI at the
    plant rate on the experiment's moves from the scenario's start pose, no specs."""
    start = make_trajectory(scn, nominal_params(scn, file), file).poses[0]
    data = scn.model_dump(mode="json", exclude={"identify", "specs"})
    data["name"] = f"{scn.name}.identify.{exp.name}"
    data["duration"] = exp.duration
    data["trajectory"] = {
        "kind": "waypoints",
        "points": [
            {
                "t": p.t,
                "theta1_deg": math.degrees(start.theta1) + p.dtheta1_deg,
                "theta2_deg": math.degrees(start.theta2) + p.dtheta2_deg,
            }
            for p in exp.points
        ],
    }
    model = {"parameters": scn.controller.model.parameters}
    data["controller"] = {
        "kind": "lti",
        "rate_hz": 1.0 / scn.plant.step,
        "amplifiers": scn.controller.amplifiers,
        "model": model,
    }
    out = parse_scenario(data, file=file)
    out._source = dict(scn.source())
    return out


def excitation(exp: ExperimentCfg, n: int, dt: float) -> np.ndarray:
    """The experiment's excitation per plant step (n x 2): random levels +-A held ``hold_s``, one sequence per
    motor, zero outside the window. A fixed generator and seed: the same signal on every machine."""
    out = np.zeros((n, 2))
    e = exp.excitation
    if e is None:
        return out
    hold = max(1, round(e.hold_s / dt))
    i0, i1 = round(e.window[0] / dt), min(round(e.window[1] / dt), n)
    levels = np.random.Generator(np.random.PCG64(e.seed)).choice([-1.0, 1.0], size=(-(-(i1 - i0) // hold), 2))
    out[i0:i1] = e.amplitude_V * np.repeat(levels, hold, axis=0)[: i1 - i0]
    return out


def run_experiment(scn: Scenario, exp: ExperimentCfg, base_dir: Path, file: str, progress: bool = False):
    """Run one experiment on the plant. Returns its data and the experiment's scenario."""
    from controller.closed_loop import Excited

    escn = experiment_scenario(scn, exp, file)
    ctx = prepare(escn, base_dir, file)
    exc = excitation(exp, escn.n_ticks + 1, escn.plant.step)
    ctx.controller = Excited(ctx.controller, exc)
    rec = execute(ctx, progress=progress)
    # what the drive read at each step: the encoder's reading of the motor angles, as the controller got it
    # (the LTI runs at the plant rate, so it reads every step); the true state is not kept
    y = np.asarray(rec.y, dtype=float).copy()
    u = np.asarray(rec.u, dtype=float).copy()
    return ExperimentData(exp.name, escn.plant.step, y, u, rec.error), escn


def save_data(path: Path, data: list[ExperimentData], meta: dict) -> None:
    """The raw experiment data, one file (``experiments.npz``), so that a fit can be redone without the FMU."""
    import json

    arrays = {}
    for d in data:
        arrays[f"{d.name}.y"] = d.y
        arrays[f"{d.name}.u"] = d.u
    meta = {**meta, "experiments": [{"name": d.name, "dt": d.dt, "error": d.error} for d in data]}
    arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(path)


def load_data(path: Path) -> tuple[list[ExperimentData], dict]:
    import json

    try:
        z = np.load(path)
        meta = json.loads(bytes(z["meta"]).decode())
        data = [ExperimentData(e["name"], e["dt"], z[f"{e['name']}.y"], z[f"{e['name']}.u"], e.get("error"))
                for e in meta["experiments"]]  # fmt: skip
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"not an identification's experiment data ({exc})", file=str(path)) from None
    return data, meta
