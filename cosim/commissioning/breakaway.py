"""The breakaway experiment (``identify.breakaway``): each motor's stiction ``F_s`` from slow torque ramps.

The drive (:class:`controller.breakaway.BreakawayRamp`) ramps one motor at a time from standstill and stops
at the first sample whose encoder code moved. Why a bracket, not a fit: the breakaway is a jump in the
encoder at one command, a piecewise-constant function of ``F_s`` that a least-squares fit cannot climb; but
it bounds ``F_s`` on both sides:

- from above: at rest the transmission is relaxed, so the motor stuck while ``K |u| <= F_s``, and the
  command applied just before the code moved is at least the one it broke away at: ``F_s <= K |u_{d-1}|``;
- from below: after breaking away the motor moves at most one code before the encoder shows it, so the
  breakaway came at most ``Delta`` before the detection, where ``Delta`` is how long the process model (the
  identified parameters, stiction at the upper bound) takes to move one whole code from rest on this ramp:
  ``F_s >= K (|u_{d-1}| - r (Delta + dt))``, ``r`` the fine ramp's rate.

Each fine ramp (one per direction) gives a bracket; the motor's is their hull. Not their intersection:
what the settling leaves of the transmission's torque (and what the other motor's ramps wound into it)
adds to the command in one direction and takes from it in the other, so the two brackets sit a little
apart around ``F_s`` (measured: by up to 0.5 % of it), and the hull is what covers it. The model's one
``stiction_ratio`` is the middle of the hull of the motors' ``F_s / F_c`` brackets.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controller.breakaway import BreakawayRamp, plan

from ..scenario import Scenario
from ..scenario_identify import BREAKAWAY, ExperimentCfg, OffsetPoint
from .experiments import ExperimentData, experiment_scenario

__all__ = ["BreakawayResult", "run_breakaway", "analyse", "phases_for"]


@dataclass
class BreakawayResult:
    """Per motor (``F_s``, index 0 = motor 1): the estimate and the bracket [N m]; ``stiction_ratio`` the same
    for ``F_s / F_c``; per ramp (``ramps``) what it saw; ``notes`` on anything a reader should know."""

    F_s: list[float]
    interval: list[tuple[float, float]]
    stiction_ratio: float
    ratio_interval: tuple[float, float]
    ratio_nominal: float  # the model's before
    ramps: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def phases_for(scn: Scenario):
    """The plan of the scenario's breakaway experiment: its ramps and its length in plant steps."""
    cfg = scn.identify.breakaway
    motors = list(range(scn.topology.K))
    return plan(motors, cfg.u_max_V, cfg.fine_s, cfg.settle_s, scn.plant.step)


def run_breakaway(scn: Scenario, base_dir: Path, file: str, progress: bool = False) -> ExperimentData:
    """Run the breakaway ramps on the plant: the scenario's plant, encoders and amplifiers, at the start pose."""
    from ..runner import execute, prepare

    cfg = scn.identify.breakaway
    phases, n = phases_for(scn)
    duration = n * scn.plant.step
    hold = ExperimentCfg(name=BREAKAWAY, duration=duration, points=[OffsetPoint(t=0.0)])
    escn = experiment_scenario(scn, hold, file)
    ctx = prepare(escn, base_dir, file)
    K = scn.topology.K
    ctx.controller = BreakawayRamp(phases, K, escn.sensors.resolutions(K), cfg.u_max_V, cfg.fine_s,
                                   1.0 / scn.plant.step)  # fmt: skip
    rec = execute(ctx, progress=progress)
    y = np.asarray(rec.y, dtype=float).copy()
    u = np.asarray(rec.u, dtype=float).copy()
    return ExperimentData(BREAKAWAY, scn.plant.step, y, u, rec.error)


def _detection(y: np.ndarray, q: float, i0: int, i1: int) -> int | None:
    """The first step in ``[i0, i1)`` whose reading moved by a code from the one at ``i0``."""
    moved = np.flatnonzero(np.abs(y[i0:i1] - y[i0]) >= 0.5 * q)
    return None if len(moved) == 0 else i0 + int(moved[0])


def one_code_time(params, x0: np.ndarray, motor: int, sign: int, u_b: float, rate: float, q: float, dt: float,
                  sub_steps: int, limit_s: float = 0.5) -> float:  # fmt: skip
    """How long the process model takes to move ``motor`` by one code ``q`` from rest, its stiction at ``K u_b``
    and the ramp ``sign (u_b + rate t)`` on it (the others at 0 V). ``inf`` if not within ``limit_s``."""
    from controller.ukf_model import process_model, propagate

    K = float(params.K[motor])
    Fc = (params.F_c1, params.F_c2)[motor]
    p = process_model(params.replace(stiction_ratio=max(1.0, K * u_b / Fc)), friction="karnopp")
    z = np.zeros(10)
    z[:8] = x0
    z[4:] = 0.0  # at rest
    zero = np.zeros(10)
    out = np.empty(10)
    start = z[2 + motor]
    u = np.zeros(2)
    for k in range(int(limit_s / dt)):
        u[motor] = sign * (u_b + rate * k * dt)
        propagate(p, z, zero, zero, u, dt / sub_steps, sub_steps, out)
        z[:] = out
        if abs(z[2 + motor] - start) >= q:
            return (k + 1) * dt
    return float("inf")


def analyse(scn: Scenario, data: ExperimentData, params, x0: np.ndarray, sub_steps: int,
            F_c_intervals: list[tuple[float, float]] | None = None) -> BreakawayResult:  # fmt: skip
    """Each motor's ``F_s`` bracket from the recorded ramps, on the identified model ``params`` (a
    :class:`ScaraParams`: its ``K``, ``F_c`` and the rest of the delay's dynamics).

    ``F_c_intervals``: per motor the Coulomb level's interval where it was fitted; the ratio's bracket then
    spans it too (``F_s`` low over ``F_c`` high to ``F_s`` high over ``F_c`` low)."""
    cfg = scn.identify.breakaway
    phases, _ = phases_for(scn)
    K_motors = scn.topology.K
    qs = scn.sensors.resolutions(K_motors)
    dt = data.dt
    y, u = data.y, data.u
    ramps, notes = [], []
    per_motor: dict[int, list[tuple[float, float]]] = {}
    level: dict[int, float] = {}
    for ph in phases:
        m, q = ph.motor, qs[ph.motor]
        if ph.i1 > len(y):
            break
        d = _detection(y[:, m], q, ph.i0, ph.i1)
        Km = float(params.K[m])
        row = {"motor": m + 1, "kind": ph.kind, "sign": ph.sign, "t_start_s": ph.i0 * dt}
        if d is None:
            row["detected"] = None
            ramps.append(row)
            if ph.kind == "coarse":
                notes.append(f"motor {m + 1} did not break away below {cfg.u_max_V:g} V "
                             f"(F_s > {Km * cfg.u_max_V:.4g} N m): raise identify.breakaway.u_max_V")  # fmt: skip
            continue
        u_d = abs(float(u[d - 1, m]))
        row.update({"detected_s": d * dt, "u_V": u_d, "upper_N_m": Km * u_d})
        if ph.kind == "coarse":
            level[m] = u_d
            ramps.append(row)
            continue
        rate = level[m] / cfg.fine_s
        if d - ph.i0 <= 1:
            notes.append(f"motor {m + 1}: the fine ramp ({'+' if ph.sign > 0 else '-'}) broke it loose at its "
                         "first step: the coarse level is more than 1/0.6 of the stiction")  # fmt: skip
            lo = 0.0
            delay = float("nan")
        else:
            delay = one_code_time(params, x0, m, ph.sign, u_d, rate, q, dt, sub_steps)
            lo = Km * max(0.0, u_d - rate * (delay + dt))
        row.update({"one_code_s": delay, "lower_N_m": lo})
        ramps.append(row)
        per_motor.setdefault(m, []).append((lo, Km * u_d))
    F_s, intervals = [], []
    for m in range(K_motors):
        b = per_motor.get(m)
        if not b:
            F_s.append(float("nan"))
            intervals.append((float("nan"), float("nan")))
            continue
        iv = _hull(b)
        intervals.append(iv)
        F_s.append(0.5 * (iv[0] + iv[1]))
    Fc = F_c_intervals or [(f, f) for f in (params.F_c1, params.F_c2)]
    ratios = [(lo / Fc[m][1], hi / Fc[m][0]) for m, (lo, hi) in enumerate(intervals) if np.isfinite(hi)]
    r_iv = _hull(ratios) if ratios else (float("nan"), float("nan"))
    return BreakawayResult(F_s, intervals, 0.5 * (r_iv[0] + r_iv[1]), r_iv, float(params.stiction_ratio), ramps, notes)


def _hull(brackets: list[tuple[float, float]]) -> tuple[float, float]:
    return float(min(b[0] for b in brackets)), float(max(b[1] for b in brackets))
