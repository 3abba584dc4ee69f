"""The scenario's ``identify:`` section: the commissioning experiments and what they fit (``cosim identify``).

Every key has a default that works on the built-in plant, so a scenario needs no ``identify:`` section to
be identified. Angles of the experiments' waypoints are offsets from the scenario's start pose, so the
same experiments suit any start pose inside the workspace.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from .validation import KeyedError, Strict

__all__ = ["IdentifyCfg", "ExperimentCfg", "ExcitationCfg", "BreakawayCfg", "OffsetPoint", "FITTABLE",
           "DEFAULT_PARAMETERS", "BREAKAWAY"]  # fmt: skip

PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]

# what the process model has that motor encoders and commands can tell apart (docs/commissioning.md)
FITTABLE = ("F_c1", "F_c2", "M_L", "k1", "k2", "d1", "d2", "bm1", "bm2", "stiction_ratio")
DEFAULT_PARAMETERS = ["F_c1", "F_c2", "M_L", "k1", "k2"]
BREAKAWAY = "breakaway"  # the breakaway experiment's name in the saved data


class OffsetPoint(Strict):
    """A waypoint of an experiment: joint angles as offsets from the scenario's start pose."""

    t: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(description="time of the waypoint [s]")
    dtheta1_deg: Finite = Field(0.0, description="upper arm angle minus the start pose's")
    dtheta2_deg: Finite = Field(0.0, description="forearm angle minus the start pose's")


class ExcitationCfg(Strict):
    """A random binary voltage added to the served motor's command (after the controller, before the clip)."""

    amplitude_V: PosFloat = Field(1.0, description="level of the excitation [V] (+ or - this)")
    hold_s: PosFloat = Field(1.0e-3, description="how long each level is held [s]: its band reaches about 1/(2 hold)")
    window: tuple[Annotated[float, Field(ge=0, allow_inf_nan=False)], PosFloat] = Field(
        description="[start, stop] of the excitation [s]"
    )
    seed: Annotated[int, Field(ge=0)] = Field(0, description="seed of the random levels (same seed, same signal)")

    @model_validator(mode="after")
    def _window(self):
        if not self.window[1] > self.window[0]:
            raise KeyedError("window", f"stop {self.window[1]:g} s must be after start {self.window[0]:g} s")
        return self


class ExperimentCfg(Strict):
    """One experiment: the switched LTI tracks slow and fast moves from the start pose, an excitation on top."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_\-]+$", max_length=40)] = Field(description="its name")
    duration: PosFloat = Field(description="simulated time [s], a whole number of plant steps")
    points: Annotated[list[OffsetPoint], Field(min_length=1)] = Field(description="the moves, as waypoints")
    excitation: ExcitationCfg | None = Field(None, description="a voltage riding on the command")

    @model_validator(mode="after")
    def _points(self):
        for i, (a, b) in enumerate(zip(self.points, self.points[1:], strict=False)):
            if not b.t > a.t:
                raise KeyedError(f"points[{i + 1}].t", f"{b.t:g} must be greater than the previous time {a.t:g}")
        if self.points[-1].t > self.duration:
            raise KeyedError(f"points[{len(self.points) - 1}].t", f"lies after duration = {self.duration:g} s")
        if self.excitation is not None and self.excitation.window[1] > self.duration:
            raise KeyedError("excitation.window", f"ends after duration = {self.duration:g} s")
        return self


def _p(t, d1, d2):
    return OffsetPoint(t=t, dtheta1_deg=d1, dtheta2_deg=d2)


# Slow turns in both directions (friction against speed), fast reach moves (the inertia, so the payload),
# and a slow move with the excitation on top (the transmission's modes, with both motors sliding so that
# Coulomb friction is a known sign rather than stiction).
DEFAULT_EXPERIMENTS = [
    ExperimentCfg(
        name="turns",
        duration=3.0,
        points=[_p(0.1, 0, 0), _p(1.0, 20, 20), _p(1.1, 20, 20), _p(2.0, 0, 0), _p(2.3, 6, 6), _p(2.6, 0, 0)],
    ),
    ExperimentCfg(
        name="reach",
        duration=2.6,
        points=[
            _p(0.1, 0, 0),
            _p(0.55, -30, 30),
            _p(0.65, -30, 30),
            _p(1.1, 0, 0),
            _p(1.4, -10, 10),
            _p(1.5, -10, 10),
            _p(1.8, -15, -5),
            _p(2.2, 0, 0),
        ],  # fmt: skip
    ),
    ExperimentCfg(
        name="modes",
        duration=2.5,
        points=[_p(0.1, 0, 0), _p(2.4, -24, 16)],
        excitation=ExcitationCfg(amplitude_V=1.0, hold_s=1.0e-3, window=(0.4, 2.1), seed=0),
    ),
]


class BreakawayCfg(Strict):
    """The breakaway experiment: a slow torque ramp per motor at standstill gives its stiction ``F_s``."""

    u_max_V: Annotated[float, Field(gt=0.002, le=10, allow_inf_nan=False)] = Field(
        1.0, description="the coarse ramp's ceiling [V]: a motor still held there is reported as such"
    )
    fine_s: PosFloat = Field(
        1.0, description="the fine ramps rise by the coarse ramp's breakaway level in this time [s]: slower is "
        "tighter (the interval is the rise during the time the motor takes to move one code)"
    )
    settle_s: PosFloat = Field(0.4, description="at rest after each ramp [s]: the transmission relaxes")


class IdentifyCfg(Strict):
    """Identification of the plant (``cosim identify``; ``controller.model.identify``)."""

    experiments: Annotated[list[ExperimentCfg], Field(min_length=1)] = Field(
        DEFAULT_EXPERIMENTS, description="the commissioning experiments, run in turn on the plant"
    )
    parameters: Annotated[list[str], Field(min_length=1)] = Field(
        DEFAULT_PARAMETERS, description=f"the model parameters fitted, of {', '.join(FITTABLE)}"
    )
    bounds: dict[str, tuple[Finite, Finite]] = Field(
        {}, description="parameter: [low, high] the fit stays within (defaults: 0.1x to 10x nominal, M_L 0-2 kg)"
    )
    breakaway: BreakawayCfg | None = Field(
        BreakawayCfg(), description="the stiction experiment (run after the others; null: none, stiction_ratio "
        "stays the model's)"
    )
    sub_steps: Annotated[int, Field(ge=1, le=200)] = Field(
        20, description="RK4 sub-steps of the model per plant step in the fit (20: the built-in plant's 10 us)"
    )
    tolerance: Annotated[float, Field(gt=0, le=1)] = Field(
        0.2, description="a 95 % interval wider than this fraction of its estimate is poorly identified (exit 1)"
    )

    @model_validator(mode="after")
    def _names(self):
        for i, name in enumerate(self.parameters):
            if name not in FITTABLE:
                raise KeyedError(f"parameters[{i}]", f"{name!r}: expected one of {', '.join(FITTABLE)}")
        if len(set(self.parameters)) != len(self.parameters):
            raise KeyedError("parameters", "a parameter is listed twice")
        for name, (lo, hi) in self.bounds.items():
            if name not in self.parameters:
                fitted = f"expected one of {', '.join(self.parameters)}" if self.parameters else "nothing is fitted"
                raise KeyedError(f"bounds.{name}", f"not fitted: {fitted}")
            if not hi > lo or lo < 0:
                raise KeyedError(f"bounds.{name}", f"[{lo:g}, {hi:g}]: expected 0 <= low < high")
        names = [e.name for e in self.experiments]
        if len(set(names)) != len(names):
            raise KeyedError("experiments", "two experiments have the same name")
        if BREAKAWAY in names:
            raise KeyedError(f"experiments[{names.index(BREAKAWAY)}].name",
                             f"{BREAKAWAY!r} is the breakaway experiment's (identify.breakaway): choose another")
        if self.breakaway is not None and "stiction_ratio" in self.parameters:
            raise KeyedError("parameters", "stiction_ratio comes from the breakaway experiment "
                             "(identify.breakaway): fit it from the moves only with breakaway: null")
        return self
