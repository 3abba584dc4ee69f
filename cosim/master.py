"""The co-simulation master (docs/model.md, Encoders and rates).

Integer tick counter, ``t = i dt``. At each tick ``i``: read the plant
outputs at ``t_i``; on a controller tick quantise, call the controller and
set the command, held until the next controller tick; record the row for
``t_i`` (state at ``t_i``, command applied over ``[t_i, t_i+1)``); step.
The last row is at ``t = duration``: ``n_ticks + 1`` rows.
"""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass, field

import numpy as np

from controller.base import Controller, Measurement
from controller.topology import Topology

from .errors import CosimError, RunAborted, interrupted_message, signal_of
from .fmu.plant import CALL_CONTROLLER, FmuPlant
from .progress import progress_bar
from .sensors import Encoder

__all__ = ["Recording", "simulate", "new_recording"]


@dataclass
class Recording:
    """Everything a run recorded, up to where it stopped."""

    t: np.ndarray
    x: np.ndarray  # (rows, n_states) true state, contract order
    y: np.ndarray  # (rows, K) quantised motor angles seen at the last controller tick
    u: np.ndarray  # (rows, K) applied command
    pattern: np.ndarray  # (rows,) the service pattern applied (NaN before any command)
    rows: int  # rows actually recorded
    ctrl_t: list = field(default_factory=list)
    ctrl_info: list = field(default_factory=list)
    step_time_s: np.ndarray | None = None
    sharing_violations: int = 0
    overrun_holds: int = 0
    error: str | None = None
    loop_s: float = 0.0
    interrupted: int = 0  # the signal that stopped the run (0: none)

    def trimmed(self) -> Recording:
        import dataclasses

        n = self.rows
        steps = self.step_time_s[: len(self.ctrl_t)] if self.step_time_s is not None else None
        return dataclasses.replace(
            self, t=self.t[:n], x=self.x[:n], y=self.y[:n], u=self.u[:n], pattern=self.pattern[:n], step_time_s=steps
        )


def recording_shapes(n_ticks: int, ratio: int, n_states: int, K: int) -> dict[str, tuple[int, ...]]:
    """The shape of every array of a recording (what shared memory for one is allocated with)."""
    rows = n_ticks + 1
    return {"x": (rows, n_states), "y": (rows, K), "u": (rows, K), "pattern": (rows,),
            "step_time_s": (n_ticks // ratio + 1,)}  # fmt: skip


def new_recording(
    n_ticks: int, ratio: int, n_states: int, K: int, buffers: dict[str, np.ndarray] | None = None
) -> Recording:
    """An empty recording for ``n_ticks`` plant steps of a plant with ``n_states`` states and ``K`` motors, in
    ``buffers`` (e.g. shared memory) if given."""
    b = buffers or {name: np.empty(shape) for name, shape in recording_shapes(n_ticks, ratio, n_states, K).items()}
    for name in ("x", "y", "u", "pattern"):
        b[name][...] = np.nan
    b["step_time_s"][...] = 0.0
    return Recording(
        t=np.empty(0),  # set by simulate, which knows dt
        x=b["x"],
        y=b["y"],
        u=b["u"],
        pattern=b["pattern"],
        rows=0,
        step_time_s=b["step_time_s"],
    )


def simulate(
    plant: FmuPlant,
    controller: Controller,
    encoder: Encoder,
    n_ticks: int,
    dt: float,
    ratio: int,
    full_state: bool = False,
    topology: Topology | None = None,
    fatal_sharing_violation: bool = False,
    command_delay: bool | str = False,
    hold_on_overrun: bool = False,
    progress: bool = False,
    label: str = "",
    rec: Recording | None = None,
    counters: np.ndarray | None = None,
) -> Recording:
    """Run the closed loop for ``n_ticks`` plant steps of ``dt``.

    Never raises for a failure inside the loop: the error is stored in the
    returned recording, together with everything recorded up to it.

    ``hold_on_overrun`` emulates a real target that keeps the previous command
    when a controller step takes longer than its period. It reacts to
    wall-clock time, so a run with it is not reproducible bit for bit.

    ``command_delay``: ``True`` or ``"sample"`` applies each command one controller sample late; ``"step"``
    one plant step late, as a master does that exchanges values once per communication step with every
    FMU stepping from the values of the step before (libcosim's fixed-step algorithm).

    ``topology`` (default: one amplifier per motor) is checked at every command applied: each motor the
    command's pattern leaves unserved at exactly 0 V, or with no pattern declared, no amplifier driving two
    motors. A sample that breaks it is counted in ``sharing_violations``, or with ``fatal_sharing_violation``
    ends the run.

    ``rec`` and ``counters`` (rows recorded, controller steps done) may live in
    memory shared with a supervising process, which then sees every row up to
    a crash; ``rec.ctrl_info`` may be any object with ``append``.
    """
    period = ratio * dt
    rows = n_ticks + 1
    measured = plant.measured_index  # the motor angles' columns of the state
    K = plant.K
    topology = topology or Topology.from_sharing(False, K)
    rec = rec if rec is not None else new_recording(n_ticks, ratio, len(plant.outputs), K)
    rec.t = np.arange(rows) * dt
    C = counters if counters is not None else np.zeros(2, dtype=np.int64)
    trace = plant.trace
    bar = progress_bar(progress, rows, label or "cosim", "tick", unit_scale=True, leave=False)
    pending = None  # command waiting one sample (command_delay)
    sample_delay = command_delay is True or command_delay == "sample"
    step_delay = command_delay == "step"
    u = held = before = np.zeros(K)  # applied over the coming step; as it stands; as it stood at the previous tick
    k_pat = p_pat = None
    pattern = None
    y = np.full(K, np.nan)
    X, Y, U, S = rec.x, rec.y, rec.u, rec.pattern
    perf = time.perf_counter
    tick_t = np.arange(rows) * dt  # the latched samples' times, sliced per controller tick
    tick_t.flags.writeable = False  # handed out as views: a controller cannot change them
    # no cyclic garbage collection inside the loop: a collection of the objects a run holds (pandas,
    # matplotlib, the recorded info dicts) costs up to milliseconds and lands in a random step. The
    # loop makes no reference cycles, so reference counting frees everything it drops meanwhile.
    gc_was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    t_loop = perf()
    i = 0
    try:
        for i in range(rows):
            t = i * dt
            x = plant.outputs  # read after the previous step (or at initialisation)
            X[i] = x
            if i % ratio == 0:
                j = i // ratio
                first = max(i - ratio + 1, 0)
                samples_y = encoder(X[first : i + 1, measured])  # latched since the previous call
                y = samples_y[-1]
                samples_t = tick_t[first : i + 1]
                meas = Measurement(t, y, x.copy() if full_state else None, samples_t, samples_y)
                trace[0] = CALL_CONTROLLER
                t0 = perf()
                cmd = controller.step(j, meas)
                elapsed = perf() - t0
                rec.step_time_s[j] = elapsed
                rec.ctrl_t.append(t)
                rec.ctrl_info.append(cmd.info)
                C[1] = j + 1
                if hold_on_overrun and elapsed > period:
                    rec.overrun_holds += 1
                    cmd = None  # the target would still be computing: the previous command stays
                if sample_delay:
                    cmd, pending = pending, cmd  # apply the previous sample's command now
                if cmd is not None:
                    held = np.array(cmd.u, dtype=float).reshape(K)  # a copy: the controller may reuse its array
                    k_pat = cmd.pattern
            if step_delay:  # over this step, the command as it stood at the previous tick
                u, pattern = before, p_pat
                before, p_pat = held, k_pat
            else:
                u, pattern = held, k_pat
            if i % ratio == 0 or step_delay:
                why = topology.violation(u, pattern)
                if why is not None:
                    rec.sharing_violations += 1
                    if fatal_sharing_violation:
                        raise RunAborted(f"sharing violation at t = {t:.6g} s: {why}")
                plant.set_inputs(u)
            Y[i] = y
            U[i] = u
            S[i] = np.nan if pattern is None else pattern
            C[0] = i + 1
            if i < n_ticks:
                plant.do_step(t, dt)
                plant.read()
            if bar is not None and i % 500 == 0:
                bar.update(500 if i else 1)
    except CosimError as exc:
        rec.error = str(exc)
    except KeyboardInterrupt as exc:  # SIGINT or SIGTERM: stop here, keep what was recorded
        rec.interrupted = signal_of(exc)
        rec.error = interrupted_message(rec.interrupted, i * dt)
    except Exception as exc:  # a controller bug must not lose the run's data
        rec.error = f"{type(exc).__name__} at t = {i * dt:.6g} s: {exc}"
    finally:
        rec.loop_s = perf() - t_loop
        if gc_was_enabled:
            gc.enable()
        rec.rows = int(C[0])
        if bar is not None:
            bar.close()
    return rec.trimmed()
