"""Scenario files: load, override, validate, resolve (DESIGN.md "Scenario YAML").

Validation happens before anything runs. Every error is one line naming the
file, the key, the value and what was expected. Keys with a unit suffix
(``_deg``, ``_hz``, ``_rad``, ``_s``) take that unit; everything else is SI.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import InputError

__all__ = ["Scenario", "load_scenario", "load_overlay", "parse_scenario", "apply_overrides", "scenario_hash"]

PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class KeyedError(ValueError):
    """A cross-field error that knows which key (relative to its model) is wrong."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=False)


class PlantCfg(_Strict):
    fmu: str = "builtin"  # builtin, builtin:<variant> (vendor-demo, fault-demo), or a path
    scale: dict[str, PosFloat] = {}  # contract name -> SI per FMU unit, for units the FMU does not define
    fmi: Literal[2, 3] = 2
    step: PosFloat = 2.0e-4
    parameters: dict[str, float | int | str] = {}
    variables: dict[str, str] = {}
    initial: dict[str, str] = {}


class SensorsCfg(_Strict):
    encoder_bits: Annotated[int, Field(ge=1, le=32)] | None = 12
    resolution_rad: PosFloat | None = None
    zero_offset_rad: Finite = 0.0

    @model_validator(mode="after")
    def _one_resolution(self):
        if self.resolution_rad is not None:
            if "encoder_bits" in self.model_fields_set and self.encoder_bits is not None:
                raise KeyedError("resolution_rad", "give encoder_bits or resolution_rad, not both")
            self.encoder_bits = None
        elif self.encoder_bits is None:
            raise ValueError("one of encoder_bits or resolution_rad is required")
        return self

    @property
    def resolution(self) -> float:
        return self.resolution_rad if self.resolution_rad is not None else 2 * math.pi / 2**self.encoder_bits


class ExtendRetractCfg(_Strict):
    kind: Literal["extend_retract"]
    alpha_retracted_deg: Annotated[float, Field(ge=0, lt=180)] = 70.0
    alpha_extended_deg: Annotated[float, Field(ge=0, lt=180)] = 0.0
    phi_deg: Finite = 180.0
    move_s: Annotated[float, Field(gt=0, le=1.0e4, allow_inf_nan=False)] = 0.9
    dwell_s: Annotated[float, Field(ge=0, le=1.0e4, allow_inf_nan=False)] = 0.5


class JointPoint(_Strict):
    t: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    theta1_deg: Finite
    theta2_deg: Finite


class PolarPoint(_Strict):
    t: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    R: PosFloat
    phi_deg: Finite


class WaypointsCfg(_Strict):
    kind: Literal["waypoints"]
    points: Annotated[list[JointPoint | PolarPoint], Field(min_length=1)]

    @model_validator(mode="after")
    def _increasing(self):
        for i in range(1, len(self.points)):
            if not self.points[i].t > self.points[i - 1].t:
                raise KeyedError(f"points[{i}].t", f"{self.points[i].t} must be greater than the previous time")
        return self


class LtiCfg(_Strict):
    kp: tuple[PosFloat, PosFloat] = (1.26, 0.81)
    integrator_hz: PosFloat = 2.5
    lead_zero_hz: PosFloat = 3.0
    lead_pole_hz: PosFloat = 75.0
    notch_hz: PosFloat = 48.5
    notch_zeta_zero: Annotated[float, Field(ge=0)] = 0.05
    notch_zeta_pole: PosFloat = 0.3
    lowpass_hz: PosFloat = 150.0
    lowpass_zeta: PosFloat = 0.7
    gain_scale: PosFloat = 1.0


class MpcCfg(_Strict):
    N: Annotated[int, Field(ge=1, le=30)] = 10
    Ns: Annotated[int, Field(ge=0, le=30)] = 3
    form: Literal["velocity", "standard"] = "velocity"
    backend: Literal["fast", "cvxpy", "cvxpy_enum"] = "fast"
    solver: str | None = None
    Q: tuple[PosFloat, PosFloat] = (100.0, 80.0)
    P: tuple[PosFloat, PosFloat] = (100.0, 80.0)
    R: tuple[PosFloat, PosFloat] = (7.0e-5, 8.0e-5)
    Q_arm: tuple[NonNegFloat, NonNegFloat] = (0.0, 0.0)  # on n_i (theta_i - theta_i*): lets the MPC damp the arms
    quiet_after_s: PosFloat | None = None  # standstill: u = u* once the reference has been still this long

    @model_validator(mode="after")
    def _ns_le_n(self):
        if self.Ns > self.N:
            raise KeyedError("Ns", f"Ns = {self.Ns} must be <= N = {self.N}")
        return self


class UkfCfg(_Strict):
    alpha: PosFloat = 0.5
    beta: Finite = 2.0
    kappa: Finite = 0.0
    impl: Literal["compiled", "filterpy"] = "compiled"
    disturbance_std: PosFloat = 5.0e-4  # N m per sqrt(s): random walk of the disturbance torques
    process_std: PosFloat = 0.3  # rad/s^2 per sqrt(Hz): white acceleration noise on the motors (arms: / n)
    r_scale: PosFloat = 1.0  # measurement variance in units of q^2 / 12
    arm_process_std: PosFloat | None = None  # on the arms (inertia mismatch); default process_std / n
    update_rate: Literal["controller", "encoder"] = "controller"  # encoder: predict + update per latched sample
    measurement: Literal["point", "interval"] = "point"  # interval: a code says the angle is inside it
    friction: Literal["sigmoid", "karnopp"] = "sigmoid"  # karnopp: the plant's stick-slip in the process model
    estimate_friction: bool = False  # each motor's Coulomb level as two more filter states
    friction_walk_std: PosFloat = 1.0e-3  # N m per sqrt(s): random walk of the friction levels
    friction_init_std: PosFloat = 1.0e-2  # N m: prior spread around the model's F_c
    estimate_payload: bool = False  # the payload mass M_L as one more filter state (the inertias follow)
    payload_walk_std: PosFloat = 0.05  # kg per sqrt(s): random walk of the payload
    payload_init_std: PosFloat = 0.1  # kg: prior spread around the model's M_L


class EstimatorCfg(_Strict):
    kind: Literal["full_state", "ukf"] = "full_state"
    ukf: UkfCfg | None = None

    @model_validator(mode="after")
    def _blocks(self):
        if self.kind == "ukf":
            self.ukf = self.ukf or UkfCfg()
        elif self.ukf is not None:
            raise KeyedError("ukf", "only allowed with kind: ukf")
        return self


class ModelCfg(_Strict):
    parameters: dict[str, Finite] = {}


class ControllerCfg(_Strict):
    kind: Literal["lti", "mpc"]
    rate_hz: PosFloat | None = None
    sharing: bool = False
    lti: LtiCfg | None = None
    mpc: MpcCfg | None = None
    estimator: EstimatorCfg | None = None
    model: ModelCfg = ModelCfg()
    command_delay: bool = False  # apply each command one controller sample late (a real target's delay)

    @model_validator(mode="after")
    def _blocks(self):
        if self.kind == "lti":
            for block in ("mpc", "estimator"):
                if getattr(self, block) is not None:
                    raise KeyedError(block, "this block does not apply to kind: lti")
            self.lti = self.lti or LtiCfg()
            self.rate_hz = self.rate_hz or 5000.0
        else:
            if self.lti is not None:
                raise KeyedError("lti", "this block does not apply to kind: mpc")
            self.mpc = self.mpc or MpcCfg()
            self.estimator = self.estimator or EstimatorCfg()
            self.rate_hz = self.rate_hz or 1000.0
        return self


class SpecCfg(_Strict):
    name: str
    signal: Literal["e_line", "e_abs"]
    abs_max: PosFloat | None = None
    max: PosFloat | None = None
    window: tuple[Finite, Finite] | None = None

    @model_validator(mode="after")
    def _one_limit(self):
        if (self.abs_max is None) == (self.max is None):
            raise ValueError("give exactly one of abs_max or max")
        if self.window is not None and not self.window[1] > self.window[0]:
            raise KeyedError("window", f"{list(self.window)} must be [start, end] with end > start")
        return self

    @property
    def limit(self) -> float:
        return self.abs_max if self.abs_max is not None else self.max


class OptionsCfg(_Strict):
    fatal_sharing_violation: bool = False
    hold_on_overrun: bool = False  # reacts to wall-clock time: makes the run non-deterministic
    isolate: bool = True  # the plant FMU in a supervised process: a crash or hang costs only the run
    watchdog_s: PosFloat = 60.0  # isolated runs: no plant or controller step for this long ends the run


class Scenario(_Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.\-]+$", max_length=100)]
    description: str = ""
    duration: PosFloat
    plant: PlantCfg = PlantCfg()
    sensors: SensorsCfg = SensorsCfg()
    trajectory: Annotated[ExtendRetractCfg | WaypointsCfg, Field(discriminator="kind")]
    controller: ControllerCfg
    specs: list[SpecCfg] = []
    options: OptionsCfg = OptionsCfg()

    @model_validator(mode="after")
    def _timing(self):
        ratio = (1.0 / self.plant.step) / self.controller.rate_hz
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            plant_hz = 1.0 / self.plant.step
            divisors = [plant_hz / k for k in range(1, 11) if abs(plant_hz / k - round(plant_hz / k)) < 1e-9]
            raise KeyedError(
                "controller.rate_hz",
                f"{self.controller.rate_hz:g} does not divide the plant rate {plant_hz:g} Hz "
                f"(plant.step = {self.plant.step:g} s); expected one of {', '.join(f'{d:g}' for d in divisors)}",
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

    def resolved(self) -> dict[str, Any]:
        """Every key with its default filled in, as plain data."""
        return self.model_dump(mode="json")


# -- loading and errors ---------------------------------------------------
def _key(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and part.startswith("["):
            out += part
        elif not part or part in ("extend_retract", "waypoints") + _UNION_TAGS:
            continue  # pydantic's union/discriminator tags are not keys of the file
        else:
            out += ("." if out else "") + str(part)
    return out


_UNION_TAGS = ("JointPoint", "PolarPoint")


def _format(exc: ValidationError) -> tuple[str, str]:
    errors = exc.errors()

    # A union reports one error list per alternative: keep the alternative
    # that came closest (fewest errors), then the deepest error in it.
    def member(e):
        loc = tuple(e["loc"])
        for i, part in enumerate(loc):
            if part in _UNION_TAGS:
                return loc[:i], part
        return None

    counts: dict = {}
    for e in errors:
        counts[member(e)] = counts.get(member(e), 0) + 1
    err = min(errors, key=lambda e: (counts[member(e)] if member(e) else 0, -len(e["loc"])))
    loc = tuple(err["loc"])
    cause = (err.get("ctx") or {}).get("error")
    if isinstance(cause, KeyedError):
        return _key(loc + tuple(cause.key.replace("[", ".[").split("."))), str(cause)
    key = _key(loc)
    msg = err["msg"].removeprefix("Value error, ")
    value = err.get("input")
    if err["type"] == "extra_forbidden":
        return key, "unknown key (misspelt, or not allowed here)"
    if err["type"] == "missing":
        return key, "required key is missing"
    if isinstance(value, dict):
        return key, msg
    return key, f"{msg} (got {value!r})"


def parse_scenario(data: Any, file: str = "<scenario>") -> Scenario:
    """Validate plain data into a :class:`Scenario`; raise :class:`InputError` on the first problem."""
    if not isinstance(data, dict):
        raise InputError(f"expected a mapping of keys at top level, got {type(data).__name__}", file=file)
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        key, msg = _format(exc)
        raise InputError(msg, file=file, key=key or None) from None


class _Loader(yaml.SafeLoader):
    """YAML 1.1 reads ``2.2e4`` (no dot, no exponent sign) as a string; read it as the number it means."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def read_yaml(path: str | Path) -> Any:
    path = Path(path)
    if not path.is_file():
        raise InputError("file not found", file=str(path))
    try:
        return yaml.load(path.read_text(), Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark else ""
        raise InputError(f"{where}not valid YAML ({getattr(exc, 'problem', exc)})", file=str(path)) from None


def apply_overrides(data: dict, overrides: list[str] | dict[str, Any], file: str = "--set") -> dict:
    """Apply ``key.sub=value`` overrides (values parsed as YAML) to a copy of ``data``.

    A part that is a whole number indexes a list (``controller.mpc.R.0=1e-4``);
    a list the data does not have yet is first taken from the schema's default.
    """
    data = json.loads(json.dumps(data))
    items = overrides.items() if isinstance(overrides, dict) else [_split(o, file) for o in overrides]
    for key, value in items:
        parts = key.split(".")
        node: Any = data
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise InputError(
                        f"expected a list index 0..{len(node) - 1} at {part!r} (got {value!r})", file=file, key=key
                    )
                part = int(part)
            elif not isinstance(node, dict):
                raise InputError(f"cannot set inside a {type(node).__name__}", file=file, key=key)
            if last:
                node[part] = value
                break
            child = node[part] if isinstance(node, list) else node.get(part)
            if child is None and parts[depth + 1].isdigit():
                child = _schema_default(parts[: depth + 1])
                if child is None:
                    raise InputError("cannot index: the schema has no default list here", file=file, key=key)
                child = list(child)
            elif child is None:
                child = {}
            node[part] = child
            node = child
    return data


def _schema_default(parts: list[str]) -> Any:
    """The schema's default value at a dotted path (through optional sub-blocks), or None."""
    import typing

    model: Any = Scenario
    for i, part in enumerate(parts):
        field = getattr(model, "model_fields", {}).get(part)
        if field is None:
            return None
        if i == len(parts) - 1:
            d = field.get_default(call_default_factory=True)
            return list(d) if isinstance(d, tuple) else d
        ann = field.annotation
        subs = [a for a in typing.get_args(ann) or (ann,) if isinstance(a, type) and issubclass(a, BaseModel)]
        if not subs:
            return None
        model = subs[0]
    return None


def _split(item: str, file: str) -> tuple[str, Any]:
    if "=" not in item:
        raise InputError(f"expected KEY=VALUE, got {item!r}", file=file)
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise InputError(f"expected a dotted key such as controller.mpc.Ns, got {key!r}", file=file)
    try:
        value = yaml.load(raw, Loader=_Loader) if raw.strip() else ""  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError:
        value = raw
    return key, value


def load_scenario(
    path: str | Path, overrides: list[str] | None = None, overlay: str | Path | None = None
) -> tuple[Scenario, Path]:
    """Read, override and validate a scenario file. Returns the scenario and its folder.

    ``overlay``: a YAML file of dotted-key overrides (such as a tuning's ``best.yaml``), applied
    before ``overrides``.
    """
    path = Path(path)
    data = read_yaml(path)
    layers = []
    if overlay is not None:
        layers.append((load_overlay(overlay), str(overlay)))
    if overrides:
        layers.append((overrides, "--set"))
    for layer, source in layers:
        if not isinstance(data, dict):
            raise InputError("expected a mapping of keys at top level", file=str(path))
        data = apply_overrides(data, layer, file=source)
    return parse_scenario(data, file=str(path)), path.resolve().parent


def load_overlay(path: str | Path) -> dict[str, Any]:
    """A file of ``dotted.key: value`` overrides; nested mappings are flattened to dotted keys."""
    data = read_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise InputError(f"expected a mapping of dotted keys to values, got {type(data).__name__}", file=str(path))

    def flat(d: dict, prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in d.items():
            if not isinstance(k, (str, int)) or not str(k) or any(not p for p in str(k).split(".")):
                raise InputError(f"expected a dotted key such as controller.mpc.Ns, got {k!r}", file=str(path))
            out.update(flat(v, f"{prefix}{k}.") if isinstance(v, dict) and v else {f"{prefix}{k}": v})
        return out

    return flat(data)


def scenario_hash(resolved: dict) -> str:
    """SHA-256 of the resolved scenario's canonical JSON: the run's identity."""
    return hashlib.sha256(json.dumps(resolved, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
