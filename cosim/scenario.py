"""The scenario file's model: every key, its type, default, bounds and meaning, and the checks across keys.

Validation happens before anything runs (:mod:`cosim.validation` words the errors); reading a file with
its overrides is :mod:`cosim.scenario_files`. Keys with a unit suffix (``_deg``, ``_hz``, ``_rad``,
``_s``) take that unit; everything else is SI (docs/reference/scenario.md).
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Annotated, Any, Literal

from pydantic import Field, PrivateAttr, model_validator

from .scenario_identify import IdentifyCfg
from .scenario_trajectory import ExtendRetractCfg, SegmentsCfg, WaypointsCfg
from .validation import (
    KeyedError,
    Strict,
    check_kind,
    check_unique_names,
    did_you_mean,
    file_kind,
    read_yaml,
    register_union_tags,
    validate_model,
)

__all__ = [
    "Scenario",
    "parse_scenario",
    "scenario_hash",
    "file_kind",
    "validate_model",
    "Strict",
    "KeyedError",
    "register_union_tags",
    "read_yaml",
    "check_kind",
    "did_you_mean",
]

PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class PlantCfg(Strict):
    """The plant FMU and how it is driven."""

    model: Literal["scara", "scara4"] = Field(
        "scara",
        description="the plant model: scara, the two-axis arm (2 motors); scara4, the arm on a lift with a wrist that "
        "turns the hand (4 motors). The built-in FMU of that model, or the contract a vendor FMU is mapped onto",
    )
    fmu: str = Field(
        "builtin",
        description=(
            "the plant FMU: builtin, builtin:VARIANT (vendor-demo, fault-demo, ...) or a "
            "path relative to the scenario file"
        ),
    )
    scale: dict[str, PosFloat] = Field(
        {}, description="contract name: SI units per FMU unit, for variables whose unit the FMU does not declare"
    )
    fmi: Literal[2, 3] = Field(2, description="FMI version of the built-in FMU")
    step: PosFloat = Field(2.0e-4, description="communication step of the plant [s] (5 kHz by default)")
    parameters: dict[str, float | int | str] = Field(
        {},
        description=(
            "FMU parameters to set, by the names of the FMU (the built-in FMU takes the "
            "model symbols, checked against its parameter table)"
        ),
    )
    variables: dict[str, str] = Field(
        {},
        description="contract name (u1, u2, theta1, theta_m1, ...): the FMU's variable name, for FMUs with other names",
    )
    initial: dict[str, str] = Field(
        {}, description="contract state name: an FMU parameter that sets it, for FMUs whose outputs take no start value"
    )


Bits = Annotated[int, Field(ge=1, le=32)]


class SensorsCfg(Strict):
    """The motor encoders: quantisation of the motor angles the controller sees. Each key takes one value for every
    encoder, or a list with one value per motor (so that the encoders of a machine may differ)."""

    encoder_bits: Bits | list[Bits] | None = Field(
        12, description="motor encoder resolution, counts per motor revolution = 2^bits (or a list, per motor)"
    )
    resolution_rad: PosFloat | list[PosFloat] | None = Field(
        None, description="the encoder quantum directly, instead of encoder_bits (or a list, per motor)"
    )
    zero_offset_rad: Finite | list[Finite] = Field(
        0.0, description="encoder zero offset z: the reading is q round((theta_m - z) / q) + z (or a list, per motor)"
    )

    @model_validator(mode="after")
    def _one_resolution(self):
        if self.resolution_rad is not None:
            if "encoder_bits" in self.model_fields_set and self.encoder_bits is not None:
                raise KeyedError("resolution_rad", "give encoder_bits or resolution_rad, not both")
            self.encoder_bits = None
        elif self.encoder_bits is None:
            raise ValueError("one of encoder_bits or resolution_rad is required")
        for key in ("encoder_bits", "resolution_rad", "zero_offset_rad"):
            v = getattr(self, key)
            if isinstance(v, list) and not v:
                raise KeyedError(key, "an empty list: give one value, or one per motor")
        return self

    def resolutions(self, K: int) -> list[float]:
        """The code width of each of ``K`` encoders [rad]."""
        if self.resolution_rad is not None:
            return _per_motor(self.resolution_rad, K)
        return [2 * math.pi / 2**b for b in _per_motor(self.encoder_bits, K)]

    def zero_offsets(self, K: int) -> list[float]:
        return _per_motor(self.zero_offset_rad, K)

    @property
    def uniform(self) -> bool:
        """Whether every encoder is the same (one resolution and one zero offset for all)."""
        return all(len(set(v)) <= 1 for v in (self._list("res"), self._list("z")))

    def _list(self, which: str) -> list:
        v = (self.resolution_rad if self.resolution_rad is not None else self.encoder_bits) if which == "res" else (
            self.zero_offset_rad)  # fmt: skip
        return v if isinstance(v, list) else [v]

    @property
    def resolution(self) -> float:
        """The code width of every encoder [rad] (encoders that differ have no single one: :meth:`resolutions`)."""
        v = self._list("res")[0]
        return v if self.resolution_rad is not None else 2 * math.pi / 2**v

    @property
    def zero_offset(self) -> float:
        """The zero offset of every encoder [rad] (see :attr:`resolution`)."""
        return float(self._list("z")[0])


def _per_motor(value, K: int) -> list:
    """One value for every motor, or a list with one per motor (checked against K where the scenario is read)."""
    return list(value) if isinstance(value, list) else [value] * K


class LtiCfg(Strict):
    """The industrial baseline per joint: PI, lead, notch and low-pass on the motor angle error, plus u*."""

    kp: list[PosFloat] | None = Field(
        None, description="proportional gain per motor [V per motor rad] (default: [1.26, 0.81] on the two-axis "
        "arm; the four-axis machine's by the same rule, docs/scara4.md)"
    )
    integrator_hz: PosFloat = Field(2.5, description="integrator corner frequency")
    lead_zero_hz: PosFloat = Field(3.0, description="lead zero")
    lead_pole_hz: PosFloat = Field(75.0, description="lead pole")
    notch_hz: PosFloat | list[PosFloat] | None = Field(
        None, description="notch centre (the transmission's mode): one for every motor or one per motor "
        "(default: 48.5 on the two-axis arm; each axis's own mode on the four-axis machine)"
    )
    notch_zeta_zero: Annotated[float, Field(ge=0, le=10)] = Field(0.05, description="notch depth: damping of its zeros")
    notch_zeta_pole: Annotated[float, Field(ge=1e-3, le=10)] = Field(0.3, description="notch width: damping of its "
                                                                      "poles (at least 0.001: the filter must decay)")
    lowpass_hz: PosFloat = Field(150.0, description="second-order low-pass corner")
    lowpass_zeta: Annotated[float, Field(ge=1e-3, le=10)] = Field(0.7, description="low-pass damping (at least 0.001)")
    gain_scale: PosFloat = Field(1.0, description="factor on both loops' gain (a detuning knob for studies)")


# The MPC's default weights per plant model (docs/controllers.md, docs/scara4.md): the two-axis arm's are the
# paper's Table 2 point
MPC_WEIGHTS = {
    "scara": {"Q": [100.0, 80.0], "R": [7.0e-5, 8.0e-5], "Q_arm": [0.0, 0.0]},
    "scara4": {"Q": [100.0, 80.0, 5.0, 100.0], "R": [7.0e-5, 8.0e-5, 1.0e-4, 1.0e-4], "Q_arm": [0.0] * 4},
}


# The switched LTI's per-motor defaults (docs/controllers.md; the four-axis machine's rule in docs/scara4.md)
LTI_TUNING = {
    "scara": {"kp": [1.26, 0.81], "notch_hz": 48.5},
    "scara4": {"kp": [1.26, 0.81, 0.283, 0.738], "notch_hz": [48.5, 48.5, 436.0, 63.7]},
}


class MpcCfg(Strict):
    """The offset-free LTV MPC and its single-amplifier MIQP."""

    N: Annotated[int, Field(ge=1, le=30)] = Field(10, description="prediction horizon [controller samples]")
    Ns: Annotated[int, Field(ge=0, le=30)] = Field(
        3,
        description=(
            "switch horizon: free choice of the served motor for the first Ns samples, then "
            "alternation (Ns = N: all 2^N sequences, the exact MIQP)"
        ),
    )
    form: Literal["velocity", "standard"] = Field(
        "velocity",
        description="velocity: the offset-free velocity form; standard: the plain LTV prediction (not offset-free)",
    )
    backend: Literal["fast", "cvxpy", "cvxpy_enum"] = Field(
        "fast",
        description=(
            "fast: the compiled exact solver (real time); cvxpy_enum: one CVXPY QP per "
            "sequence; cvxpy: one Boolean MIQP through CVXPY"
        ),
    )
    solver: str | None = Field(
        None, description="the solver of a cvxpy backend (cvxpy_enum: CLARABEL, DAQP, OSQP; cvxpy: SCIP, GUROBI, CPLEX)"
    )
    Q: list[PosFloat] | None = Field(
        None, description="stage weight on the motor angle errors, one per motor (default: [100, 80] on the "
        "two-axis arm, [100, 80, 5, 100] on the four-axis machine)"
    )
    P: list[PosFloat] | None = Field(None, description="terminal weight on the motor angle errors (default: Q)")
    R: list[PosFloat] | None = Field(
        None, description="weight on the input increments, one per motor (default: [7e-5, 8e-5] on the two-axis "
        "arm, [7e-5, 8e-5, 1e-4, 1e-4] on the four-axis machine)"
    )
    Q_arm: list[NonNegFloat] | None = Field(
        None, description="weight on the joint errors in motor units n_i (theta_i - theta_i*), one per motor: lets "
        "the MPC damp the arms (default: 0)"
    )
    quiet_after_s: PosFloat | None = Field(
        None, description="at standstill: apply u = u* once the reference has been still this long (none: never)"
    )
    dither_V: NonNegFloat | list[NonNegFloat] | None = Field(
        None, description="at standstill (the reference still over the horizon): a square wave of this amplitude "
        "[V] on each served motor's command, its sign turning each time the motor is served; one for all motors "
        "or one per motor (none: no dither). An experiment: the MPC builds it into a chatter on one motor"
    )

    @model_validator(mode="after")
    def _ns_le_n(self):
        if self.Ns > self.N:
            raise KeyedError("Ns", f"Ns = {self.Ns} must be <= N = {self.N}")
        return self


class UkfCfg(Strict):
    """The unscented Kalman filter: 8 plant states and 2 disturbance torques, optionally friction levels and payload."""

    alpha: PosFloat = Field(0.5, description="sigma-point spread")
    beta: Finite = Field(2.0, description="prior knowledge of the distribution (2: Gaussian)")
    kappa: Finite = Field(0.0, description="secondary scaling")
    impl: Literal["compiled", "filterpy"] = Field(
        "compiled", description="compiled: the real-time filter; filterpy: the reference implementation"
    )
    disturbance_std: PosFloat = Field(5.0e-4, description="random walk of the disturbance torques [N m per sqrt(s)]")
    process_std: PosFloat = Field(
        0.3, description="white acceleration noise on the motors [rad/s^2 per sqrt(Hz)] (the arms get it divided by n)"
    )
    r_scale: PosFloat = Field(1.0, description="measurement variance in units of q^2 / 12")
    arm_process_std: PosFloat | None = Field(
        None, description="acceleration noise on the arms (inertia mismatch); none: process_std / n"
    )
    update_rate: Literal["controller", "encoder"] = Field(
        "controller",
        description=(
            "controller: one update per controller sample; encoder: predict and update at every latched encoder sample"
        ),
    )
    measurement: Literal["point", "interval"] = Field(
        "point", description="point: a code is a noisy angle; interval: a code says the angle lies inside it"
    )
    friction: Literal["sigmoid", "karnopp", "karnopp_imm"] = Field(
        "sigmoid",
        description=(
            "the filter's friction model: sigmoid (smooth), karnopp (the plant's stick-slip) or karnopp_imm (an "
            "IMM of filters with each motor held by stiction or free)"
        ),
    )
    stick_prob: float = Field(
        0.001, ge=0.0, le=1.0, description="karnopp_imm: the probability per encoder sample that a free motor sticks"
    )
    release_prob: float = Field(
        0.05, ge=0.0, le=1.0,
        description="karnopp_imm: the probability per encoder sample that a held motor breaks away",
    )  # fmt: skip
    estimate_friction: bool = Field(False, description="estimate each motor's Coulomb level as two more filter states")
    friction_walk_std: PosFloat = Field(1.0e-3, description="random walk of the friction levels [N m per sqrt(s)]")
    friction_init_std: PosFloat = Field(
        1.0e-2, description="prior spread of the friction levels around the model's F_c [N m]"
    )
    estimate_payload: bool = Field(
        False, description="estimate the payload mass M_L as one more filter state (the inertias follow it)"
    )
    payload_walk_std: PosFloat = Field(0.05, description="random walk of the payload [kg per sqrt(s)]")
    payload_init_std: PosFloat = Field(0.1, description="prior spread of the payload around the model's M_L [kg]")

    @model_validator(mode="after")
    def _sigma_points(self):
        # the unscented transform needs alpha^2 (n + kappa) > 0 for its points to exist and spread
        n = 10 + 2 * self.estimate_friction + self.estimate_payload
        if not n + self.kappa > 0:
            raise KeyedError("kappa", f"expected kappa > -{n} (the filter's {n} states), got {self.kappa:g}")
        return self

    @model_validator(mode="after")
    def _imm_needs(self):
        # the IMM runs each mode's filter at every latched encoder sample on the codes' intervals, in the C library
        need = {"impl": "compiled", "update_rate": "encoder", "measurement": "interval"}
        for key, value in need.items() if self.friction == "karnopp_imm" else ():
            if getattr(self, key) != value:
                raise KeyedError(key, f"friction: karnopp_imm runs with {key}: {value}, got {getattr(self, key)}")
        return self

    @model_validator(mode="after")
    def _r_scale_with_points(self):
        # the interval update reads the code's width, not a measurement variance: refused when the file is read,
        # not when a sweep's run builds its filter
        if self.measurement == "interval" and self.r_scale != 1.0:
            why = "applies to measurement: point only (interval ignores it)"
            raise KeyedError("r_scale", f"{why}, got {self.r_scale:g}")
        return self


class EstimatorCfg(Strict):
    """Where the MPC's state estimate comes from."""

    kind: Literal["full_state", "ukf"] = Field(
        "full_state", description="full_state: the true state (a ceiling); ukf: output feedback from the encoders"
    )
    ukf: UkfCfg | None = Field(None, description="the UKF's options (kind: ukf)")

    @model_validator(mode="after")
    def _blocks(self):
        if self.kind == "ukf":
            self.ukf = self.ukf or UkfCfg()
        elif self.ukf is not None:
            raise KeyedError("ukf", "only allowed with kind: ukf (to run a UKF scenario on the plant's state, set "
                                    "controller.estimator.ukf to null with the kind)")
        return self


class ModelCfg(Strict):
    """The controller's nominal model."""

    parameters: dict[str, Finite] = Field(
        {},
        description=(
            "the controller's nominal model: these parameters instead of the nominal ones "
            "(the plant is not changed: model-plant mismatch)"
        ),
    )
    identify: bool = Field(
        False,
        description=(
            "identify the run's plant first (the identify section's experiments) and use what it found, "
            "over these parameters; cached by the plant's parameters and FMU"
        ),
    )
    from_plant: bool = Field(
        False,
        description=(
            "tell the controller the plant's own parameters (plant.parameters, over these): the "
            "told-the-truth bound of a study, next to identify"
        ),
    )

    @model_validator(mode="after")
    def _one_source(self):
        if self.identify and self.from_plant:
            raise KeyedError("from_plant", "give identify or from_plant, not both")
        return self


class StepsCfg(Strict):
    """A voltage held from each point's time on (before the first: its value)."""

    steps: list[tuple[Finite, Finite]] = Field(description="[[t, u], ...]: from t [s] on, u [V]")


class RampCfg(Strict):
    """A voltage linear between the points (held before the first and after the last)."""

    ramp: list[tuple[Finite, Finite]] = Field(description="[[t, u], ...]: u [V] at t [s], linear between")


class OpenLoopCfg(Strict):
    """Scripted voltages, no feedback: the first thing to run on a new plant FMU."""

    u: dict[str, Finite | StepsCfg | RampCfg] = Field(
        {}, description="per input (u1 .. uK): a constant [V], {steps: [[t, u], ...]} or {ramp: [[t, u], ...]}"
    )
    table: str | None = Field(
        None, description="a CSV file (relative to the scenario) with a column t [s] and columns u1 .. uK [V]"
    )
    interpolation: Literal["hold", "linear"] = Field("hold", description="between the table's rows")
    feedforward: bool = Field(
        False,
        description="add the reference's u* (the voltages that move the reference and hold it against gravity, "
        "from the model's inverse dynamics) to the scripted ones",
    )

    @model_validator(mode="after")
    def _points(self):
        for name, sig in self.u.items():
            pts = getattr(sig, "steps", None) or getattr(sig, "ramp", None)
            if pts is not None:
                ts = [t for t, _ in pts]
                if not pts or ts != sorted(ts):
                    raise KeyedError(f"u.{name}", "expected at least one [t, u] point, in increasing t")
        return self


# The controller's blocks each kind reads (ControllerCfg refuses the others; an override of controller.kind
# drops the base's others, cosim.scenario_files).
BLOCKS_OF_KIND = {
    "lti": {"lti"},
    "mpc": {"mpc", "estimator"},
    "open_loop": {"open_loop"},
    "fmu": {"fmu", "parameters"},
}
KIND_BLOCKS = set().union(*BLOCKS_OF_KIND.values())


class ControllerCfg(Strict):
    """The controller: kind, rate, who the amplifiers serve, and its block."""

    kind: Literal["lti", "mpc", "fmu", "open_loop"] = Field(
        description="lti: the industrial baseline; mpc: the offset-free MPC; fmu: an exported controller FMU; "
        "open_loop: scripted voltages, no feedback"
    )
    parameters: dict[str, Finite] = Field(
        {},
        description="kind: fmu: values of the FMU's tunable parameters (the UKF's noise levels: process_std, "
        "arm_process_std, disturbance_std, r_scale), set before it starts",
    )
    fmu: str | None = Field(
        None,
        description="kind: fmu: the controller FMU (`cosim export-controller`), relative to this file; its "
        "embedded scenario must match this one's trajectory, duration, rates, encoder and amplifiers",
    )
    rate_hz: PosFloat | None = Field(
        None, description="controller rate; divides the plant rate (default: 5000 for lti, 1000 for mpc)"
    )
    amplifiers: list[list[int]] | None = Field(
        None,
        description="the wiring: a partition of the plant's motors (numbered from 1) into amplifiers, each serving "
        "one of its motors at a time (the others at exactly 0 V), e.g. [[1, 2]]: one amplifier shared by both "
        "motors; default: one amplifier per motor",
    )
    sharing: bool | None = Field(
        None,
        description="the older form of amplifiers on a two-motor plant: true means [[1, 2]], false [[1], [2]]; "
        "read into amplifiers (give one of the two)",
    )
    lti: LtiCfg | None = Field(None, description="the LTI's tuning (kind: lti)")
    mpc: MpcCfg | None = Field(None, description="the MPC's options (kind: mpc)")
    estimator: EstimatorCfg | None = Field(None, description="where the MPC's state comes from (kind: mpc)")
    open_loop: OpenLoopCfg | None = Field(None, description="the scripted voltages (kind: open_loop)")
    model: ModelCfg = Field(ModelCfg(), description="the controller's nominal model")
    command_delay: bool | Literal["sample", "step"] = Field(
        False,
        description="apply each command late: true or sample: one controller sample, as a real target computing "
        "during the sample would; step: one plant step, as a master exchanging values once per communication step "
        "(libcosim's) does",
    )

    @model_validator(mode="after")
    def _blocks(self):
        if self.kind != "fmu" and self.fmu is not None:
            raise KeyedError("fmu", "applies to kind: fmu only")
        if self.kind != "fmu" and self.parameters:
            raise KeyedError("parameters", "applies to kind: fmu only (set the controller's own keys instead)")
        if self.kind != "open_loop" and self.open_loop is not None:
            raise KeyedError("open_loop", f"this block does not apply to kind: {self.kind}")
        if self.kind == "open_loop":
            for block in ("lti", "mpc", "estimator"):
                if getattr(self, block) is not None:
                    raise KeyedError(block, "this block does not apply to kind: open_loop")
            self.open_loop = self.open_loop or OpenLoopCfg()
            self.rate_hz = self.rate_hz or 5000.0
            return self
        if self.kind == "fmu":
            for block in ("lti", "mpc", "estimator"):
                if getattr(self, block) is not None:
                    raise KeyedError(block, "this block does not apply to kind: fmu (the FMU holds its controller)")
            if not self.fmu:
                raise KeyedError("fmu", "kind: fmu needs the path of the controller FMU")
            self.rate_hz = self.rate_hz or 1000.0
            return self
        if self.kind == "lti":
            for block in ("mpc", "estimator"):
                if getattr(self, block) is not None:
                    raise KeyedError(block, "this block does not apply to kind: lti")
            self.lti = self.lti or LtiCfg()
            self.rate_hz = self.rate_hz or 5000.0
            nyquist = self.rate_hz / 2
            for key in ("integrator_hz", "lead_zero_hz", "lead_pole_hz", "notch_hz", "lowpass_hz"):
                f = getattr(self.lti, key)
                f = max(f) if isinstance(f, list) else f
                if f is not None and not f < nyquist:
                    raise KeyedError(f"lti.{key}", f"{f:g} Hz: expected below the controller's Nyquist frequency "
                                     f"{nyquist:g} Hz (half of rate_hz)")  # fmt: skip
        else:
            if self.lti is not None:
                raise KeyedError("lti", "this block does not apply to kind: mpc")
            self.mpc = self.mpc or MpcCfg()
            self.estimator = self.estimator or EstimatorCfg()
            self.rate_hz = self.rate_hz or 1000.0
        return self


class SegmentWindow(Strict):
    """A spec window that is a named segment of the trajectory (kind: segments)."""

    segment: str = Field(description="the segment's name")


class SpecCfg(Strict):
    """One pass/fail criterion on an error signal."""

    name: str = Field(description="the spec's name in reports and JUnit")
    signal: Literal["e_line", "e_abs", "e_z", "e_hand"] = Field(
        description="e_line: signed distance from the reference line; e_abs: distance from the reference point [m]; "
        "on the four-axis plant also e_z: height error [m] and e_hand: the hand's angle error [rad]"
    )
    abs_max: PosFloat | None = Field(None, description="limit on |signal| [m]")
    max: PosFloat | None = Field(None, description="limit on the signal [m]")
    window: tuple[Finite, Finite] | SegmentWindow | None = Field(
        None, description="[start, end] in s, or {segment: NAME}: that segment of a segments trajectory; none: the "
        "whole run"
    )
    _span: tuple[float, float] | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _one_limit(self):
        if (self.abs_max is None) == (self.max is None):
            raise ValueError("give exactly one of abs_max or max")
        if isinstance(self.window, tuple):
            if not self.window[1] > self.window[0]:
                raise KeyedError("window", f"{list(self.window)} must be [start, end] with end > start")
            self._span = self.window
        return self

    @property
    def limit(self) -> float:
        return self.abs_max if self.abs_max is not None else self.max

    @property
    def span(self) -> tuple[float, float] | None:
        """The window in seconds (a segment's resolved against the trajectory); ``None``: the whole run."""
        return self._span


class OptionsCfg(Strict):
    """How the run is executed."""

    fatal_sharing_violation: bool = Field(
        False,
        description="abort the run at the first sample where a motor its amplifier does not serve is not at exactly "
        "0 V, or an amplifier drives two motors (else such samples are counted)",
    )
    hold_on_overrun: bool = Field(
        False,
        description=(
            "keep the previous command when a controller step overruns its period (reacts to "
            "wall-clock time: the run is not reproducible)"
        ),
    )
    isolate: bool = Field(
        True, description="run the plant loop in a supervised process: an FMU crash or hang costs only the run"
    )
    watchdog_s: PosFloat = Field(
        60.0, description="isolated runs: no plant or controller step for this long ends the run"
    )


class Scenario(Strict):
    """A scenario file: one co-simulation run."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$", max_length=100)] = Field(
        description="the run's name (results/<name>/): letters, digits, _ . -, not starting with a dot"
    )
    description: str = Field("", description="free text, shown in reports")
    duration: PosFloat = Field(description="simulated time, a whole number of plant steps")
    plant: PlantCfg = Field(PlantCfg(), description="the plant FMU")
    sensors: SensorsCfg = Field(SensorsCfg(), description="the motor encoders")
    trajectory: Annotated[ExtendRetractCfg | WaypointsCfg | SegmentsCfg, Field(discriminator="kind")] = Field(
        description="the reference motion"
    )
    controller: ControllerCfg = Field(description="the controller")
    specs: list[SpecCfg] = Field([], description="the pass/fail criteria")
    options: OptionsCfg = Field(OptionsCfg(), description="how the run is executed")
    identify: IdentifyCfg = Field(IdentifyCfg(), description="identification of the plant (cosim identify)")
    _source: dict = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _spec_names(self):
        why = "each spec needs its own name (reports and JUnit tell them apart by it)"
        check_unique_names(self.specs, "specs", why)
        return self

    @model_validator(mode="after")
    def _waypoints_in_run(self):
        if self.trajectory.kind == "waypoints":
            for i, pt in enumerate(self.trajectory.points):
                if pt.t > self.duration:
                    raise KeyedError(
                        f"trajectory.points[{i}].t",
                        f"t = {pt.t:g} s lies after duration = {self.duration:g} s: the run would end before it "
                        "(lengthen duration or drop the waypoint)",
                    )
        return self

    @model_validator(mode="after")
    def _controller_for_model(self):
        """What controls this plant model: the two-axis arm's controllers only it; scripted inputs only its own."""
        c = self.controller
        if self.plant.model != "scara":
            u = c.estimator.ukf if c.kind == "mpc" and c.estimator.kind == "ukf" else None
            four_axis_ukf = {"update_rate": "controller", "estimate_friction": False}
            for key, allowed in four_axis_ukf.items() if u is not None else ():
                if getattr(u, key) != allowed:
                    raise KeyedError(f"controller.estimator.ukf.{key}", f"the {self.plant.model} plant's UKF runs "
                                     f"with {key}: {str(allowed).lower()} (the others are the two-axis arm's)")
            if u is not None and u.friction not in ("sigmoid", "karnopp"):
                raise KeyedError("controller.estimator.ukf.friction", f"the {self.plant.model} plant's UKF has "
                                 f"sigmoid or karnopp friction ({u.friction} is the two-axis arm's)")
            if c.model.identify or c.model.from_plant:
                key = "identify" if c.model.identify else "from_plant"
                raise KeyedError(f"controller.model.{key}", "identification fits the two-axis arm's model")
        K = plant_motors(self)
        for name in c.open_loop.u if c.open_loop is not None else ():
            if name not in [f"u{m}" for m in range(1, K + 1)]:
                raise KeyedError(f"controller.open_loop.u.{name}", f"this plant has the inputs u1 .. u{K}")
        return self

    @model_validator(mode="after")
    def _amplifiers(self):
        """``amplifiers`` as a partition of the plant's motors; ``sharing`` read into it, then dropped, so that the
        two spellings of one wiring resolve (and hash) the same."""
        from controller.topology import Topology, TopologyError

        c = self.controller
        K = plant_motors(self)
        if c.sharing is not None and K != 2:
            raise KeyedError("controller.sharing", f"sharing names the wiring of two motors; this plant has {K}: give "
                             "controller.amplifiers")  # fmt: skip
        said = None if c.sharing is None else Topology.from_sharing(c.sharing, K).as_list()
        if c.amplifiers is None:
            c.amplifiers = said or Topology.from_sharing(False, K).as_list()
        try:
            Topology.of(c.amplifiers, K)
        except TopologyError as exc:
            raise KeyedError("controller.amplifiers", str(exc)) from None
        if said is not None and said != c.amplifiers:
            raise KeyedError("controller.sharing", f"sharing: {str(c.sharing).lower()} means amplifiers {said}, but "
                             f"controller.amplifiers is {c.amplifiers}: give one of the two")  # fmt: skip
        c.sharing = None
        return self

    @model_validator(mode="after")
    def _lti_tuning(self):
        """The LTI's per-motor gains and notches: one per motor, the model's defaults where none are given."""
        t = self.controller.lti
        if t is None:
            return self
        K = plant_motors(self)
        defaults = LTI_TUNING[self.plant.model]
        if t.kp is None:
            t.kp = list(defaults["kp"])
        elif len(t.kp) != K:
            raise KeyedError("controller.lti.kp", f"{len(t.kp)} gains for {K} motors: give one per motor")
        if t.notch_hz is None:
            t.notch_hz = defaults["notch_hz"]
        elif isinstance(t.notch_hz, list) and len(t.notch_hz) != K:
            raise KeyedError("controller.lti.notch_hz", f"{len(t.notch_hz)} values for {K} motors: give one, or "
                             "one per motor")  # fmt: skip
        return self

    @model_validator(mode="after")
    def _mpc_weights(self):
        """The MPC's weights: one per motor of the plant, the model's defaults where none are given."""
        m = self.controller.mpc
        if m is None:
            return self
        K = plant_motors(self)
        for name in ("Q", "R", "Q_arm", "P"):
            v = getattr(m, name)
            if v is None:
                v = list(m.Q) if name == "P" else MPC_WEIGHTS[self.plant.model][name]
                setattr(m, name, list(v))
            elif len(v) != K:
                raise KeyedError(f"controller.mpc.{name}", f"{len(v)} weights for {K} motors: give one per motor")
        return self

    @model_validator(mode="after")
    def _segments(self):
        """Segment windows resolved to seconds; the lift and the hand move only on a plant that has them."""
        tr = self.trajectory
        spans = tr.spans() if tr.kind == "segments" else {}
        for i, spec in enumerate(self.specs):
            if isinstance(spec.window, SegmentWindow):
                name = spec.window.segment
                if name not in spans:
                    why = (f"no segment {name!r}{did_you_mean(name, list(spans))}" if spans else
                           "a segment window needs trajectory kind: segments")  # fmt: skip
                    raise KeyedError(f"specs[{i}].window.segment", why)
                spec._span = spans[name]
        if tr.kind == "segments" and self.plant.model == "scara":
            for i, seg in enumerate([tr.start, *tr.segments]):
                where = "start" if i == 0 else f"segments[{i - 1}]"
                for key in ("z", "psi_deg"):
                    if getattr(seg, key) not in (None, 0.0):
                        raise KeyedError(f"trajectory.{where}.{key}", "the two-axis arm has no lift or hand: "
                                         "give plant.model: scara4")  # fmt: skip
        return self

    @model_validator(mode="after")
    def _spec_signals(self):
        for i, spec in enumerate(self.specs):
            if spec.signal in ("e_z", "e_hand") and self.plant.model == "scara":
                raise KeyedError(f"specs[{i}].signal", f"{spec.signal} needs a plant with a lift and a wrist "
                                 "(plant.model: scara4)")  # fmt: skip
        return self

    @model_validator(mode="after")
    def _encoders_per_motor(self):
        K = plant_motors(self)
        sen = self.sensors
        for key in ("encoder_bits", "resolution_rad", "zero_offset_rad"):
            v = getattr(sen, key)
            if isinstance(v, list) and len(v) != K:
                raise KeyedError(f"sensors.{key}", f"{len(v)} values for {K} motors: give one, or one per motor")
        c = self.controller
        ukf = c.kind == "mpc" and c.estimator.kind != "full_state"
        if not sen.uniform and (c.kind == "fmu" or ukf) and self.plant.model == "scara":
            raise KeyedError("sensors", "the two-axis MPC's estimator (and an exported controller) reads every encoder "
                             "with one resolution and zero offset: give one value for all")  # fmt: skip
        return self

    @model_validator(mode="after")
    def _model_parameters(self):
        _check_params(self.controller.model.parameters, "controller.model.parameters", plant_model(self).params)
        if self.plant.fmu == "builtin" or self.plant.fmu.startswith("builtin:"):
            _check_params(self.plant.parameters, "plant.parameters", plant_model(self).params)
        elif self.controller.model.from_plant:
            raise KeyedError(
                "controller.model.from_plant",
                "needs the built-in plant, whose parameters are the model's (a vendor FMU's names are its own)",
            )
        return self

    @model_validator(mode="after")
    def _waypoints_reachable(self):
        """Polar waypoints, starts and segment targets within the arm's reach (of the controller's model, which
        plans the move)."""
        tr = self.trajectory
        if tr.kind == "waypoints":
            points = [(f"trajectory.points[{i}]", pt) for i, pt in enumerate(tr.points)]
        elif tr.kind == "segments":
            points = [("trajectory.start", tr.start)] + [(f"trajectory.segments[{i}]", s)
                                                          for i, s in enumerate(tr.segments)]  # fmt: skip
        else:
            return self
        from controller.reference import polar_to_joint

        params = plant_model(self).params().replace(**self.controller.model.parameters)
        for key, pt in points:
            if getattr(pt, "R", None) is not None:
                try:
                    polar_to_joint(pt.R, math.radians(pt.phi_deg), params)
                except ValueError as exc:
                    raise KeyedError(f"{key}.R", str(exc)) from None
        return self

    @model_validator(mode="after")
    def _timing(self):
        ratio = (1.0 / self.plant.step) / self.controller.rate_hz
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            plant_hz = 1.0 / self.plant.step
            divisors = [plant_hz / k for k in range(1, 11) if abs(plant_hz / k - round(plant_hz / k)) < 1e-9]
            want = (f"expected one of {', '.join(f'{d:g}' for d in divisors)}" if divisors else
                    "expected the plant rate divided by a whole number")  # fmt: skip
            raise KeyedError(
                "controller.rate_hz",
                f"{self.controller.rate_hz:g} does not divide the plant rate {plant_hz:g} Hz "
                f"(plant.step = {self.plant.step:g} s); {want}",
            )
        n = self.duration / self.plant.step
        if abs(n - round(n)) > 1e-9 * n:
            raise KeyedError(
                "duration", f"{self.duration:g} s is not a whole number of plant steps ({self.plant.step:g} s)"
            )
        return self

    # -- derived timing --------------------------------------------------
    @property
    def n_ticks(self) -> int:
        return round(self.duration / self.plant.step)

    @property
    def ratio(self) -> int:
        return round((1.0 / self.plant.step) / self.controller.rate_hz)

    @property
    def topology(self):
        """Who is served: :class:`controller.topology.Topology` of ``controller.amplifiers``."""
        from controller.topology import Topology

        return Topology.of(self.controller.amplifiers, plant_motors(self))

    def resolved(self) -> dict[str, Any]:
        """Every key with its default filled in, as plain data."""
        return self.model_dump(mode="json")

    def source(self) -> dict[str, Any]:
        """Where the scenario came from: ``file``, ``base_dir``, ``overlay``, ``set`` and the flat ``overrides``."""
        return dict(self._source)


def plant_model(scn):
    """The scenario's plant model (:class:`fmu_plant.model.PlantModel`): the contract its FMU offers."""
    from fmu_plant.model import model_named

    return model_named(scn.plant.model)


def plant_motors(scn) -> int:
    """The number of motors of the scenario's plant model."""
    return plant_model(scn).motors


def _check_params(params: dict, key: str, table=None) -> None:
    """Names and values against a model's parameter table (units, bounds): the built-in plant's, or the
    controller's model (the two-axis arm's)."""
    from fmu_plant.model.params import ParameterError
    from fmu_plant.model.scara import ScaraParams

    cls = table or ScaraParams
    names = cls.names()
    for name, value in params.items():
        if name not in names or (key == "plant.parameters" and name == "v_s"):
            known = [n for n in names if not (key == "plant.parameters" and n == "v_s")]
            raise KeyedError(f"{key}.{name}", f"unknown parameter{did_you_mean(name, known)}")
        if isinstance(value, str) or isinstance(value, bool):
            raise KeyedError(f"{key}.{name}", f"expected a number [{cls.unit(name)}], got {value!r}")
    try:
        cls().replace(**params)
    except ParameterError as exc:
        msg = str(exc)
        bad = next((n for n in params if msg.startswith(f"parameter {n}:")), None)
        if bad is None:
            raise KeyedError(key, msg) from None
        raise KeyedError(f"{key}.{bad}", msg.split(": ", 1)[1] + f" [{cls.unit(bad)}]") from None


def parse_scenario(data: Any, file: str = "<scenario>") -> Scenario:
    """Validate plain data into a :class:`Scenario`; raise :class:`InputError` on the first problem."""
    return validate_model(Scenario, data, file, "scenario")


def scenario_hash(resolved: dict) -> str:
    """SHA-256 of the resolved scenario's canonical JSON: the run's identity."""
    return hashlib.sha256(json.dumps(resolved, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
