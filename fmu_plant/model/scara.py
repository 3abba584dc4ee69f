"""The two-axis SCARA: its parameters, states and units, defined once (the C of the same model is ``scara.c``).

Everything about the machine that is not an equation lives here: the plant FMU's variables
(:mod:`fmu_plant.variables`) and the controller's nominal model (:mod:`controller.model`) both read it.
All values are SI (rad, m, s, kg, N m, V); docs/model.md has the reasoning behind every number.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["STATE_NAMES", "STATE_UNITS", "STATE_DESCRIPTIONS", "ScaraParams", "ParameterError", "SCARA"]

STATE_NAMES = (
    "theta1",
    "theta2",
    "theta_m1",
    "theta_m2",
    "dtheta1",
    "dtheta2",
    "dtheta_m1",
    "dtheta_m2",
)
STATE_UNITS = ("rad",) * 4 + ("rad/s",) * 4
STATE_DESCRIPTIONS = (
    "upper arm angle (absolute)",
    "forearm angle (absolute)",
    "motor 1 angle",
    "motor 2 angle",
    "upper arm rate",
    "forearm rate",
    "motor 1 rate",
    "motor 2 rate",
)

class ParameterError(ValueError):
    """A model parameter has a value outside its admissible range."""


def _p(default: float, unit: str, description: str, minimum: float | None = 0.0, strict: bool = True) -> Any:
    return field(
        default=default,
        metadata={"unit": unit, "description": description, "min": minimum, "strict": strict},
    )


@dataclass(frozen=True)
class ScaraParams:
    """Physical parameters of the SCARA plant (docs/model.md, Parameters), SI units.

    Values are validated on construction; use :meth:`replace` to derive a
    modified set (it validates again).
    """

    L: float = _p(0.30, "m", "link length")
    E: float = _p(0.25, "m", "wrist to load centre", strict=False)
    m1: float = _p(2.5, "kg", "upper arm mass", strict=False)
    c1: float = _p(0.15, "m", "upper arm centre of mass", None)
    J1: float = _p(0.01875, "kg.m2", "upper arm inertia")
    m_e: float = _p(0.8, "kg", "elbow housing mass", strict=False)
    m2: float = _p(1.5, "kg", "forearm mass", strict=False)
    c2: float = _p(0.15, "m", "forearm centre of mass", None)
    J2: float = _p(0.01125, "kg.m2", "forearm inertia")
    m_w: float = _p(0.4, "kg", "wrist housing mass", strict=False)
    m3: float = _p(0.6, "kg", "end effector mass", strict=False)
    c3: float = _p(0.12, "m", "end effector centre of mass", None)
    J3: float = _p(5.0e-3, "kg.m2", "end effector inertia", strict=False)
    M_L: float = _p(0.15, "kg", "payload mass", strict=False)
    J_L: float = _p(1.7e-3, "kg.m2", "payload inertia", strict=False)
    n1: float = _p(80.0, "1", "reduction, joint 1")
    n2: float = _p(80.0, "1", "reduction, joint 2")
    Jm1: float = _p(5.0e-5, "kg.m2", "motor 1 inertia")
    Jm2: float = _p(5.0e-5, "kg.m2", "motor 2 inertia")
    k1: float = _p(2.0e4, "N.m/rad", "transmission stiffness 1 (arm side)")
    k2: float = _p(1.2e4, "N.m/rad", "transmission stiffness 2 (arm side)")
    d1: float = _p(3.0, "N.m.s/rad", "transmission damping 1 (arm side)", strict=False)
    d2: float = _p(2.0, "N.m.s/rad", "transmission damping 2 (arm side)", strict=False)
    bm1: float = _p(2.0e-5, "N.m.s/rad", "motor 1 viscous friction", strict=False)
    bm2: float = _p(2.0e-5, "N.m.s/rad", "motor 2 viscous friction", strict=False)
    F_c1: float = _p(0.003, "N.m", "motor 1 Coulomb friction", strict=False)
    F_c2: float = _p(0.003, "N.m", "motor 2 Coulomb friction", strict=False)
    stiction_ratio: float = _p(1.2, "1", "static over Coulomb friction, F_s / F_c (plant only)", 1.0, False)
    K1: float = _p(0.18, "N.m/V", "motor 1 torque per amplifier volt")
    K2: float = _p(0.18, "N.m/V", "motor 2 torque per amplifier volt")
    u_m: float = _p(-10.0, "V", "amplifier lower limit", None)
    u_M: float = _p(10.0, "V", "amplifier upper limit", None)
    v_s: float = _p(0.5, "rad/s", "sigmoid friction velocity scale (models only)")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"parameter {f.name}: expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f"parameter {f.name}: expected a finite number, got {value!r}")
            lo = f.metadata.get("min")
            if lo is not None:
                bad = value <= lo if f.metadata.get("strict") else value < lo
                if bad:
                    op = ">" if f.metadata.get("strict") else ">="
                    raise ParameterError(f"parameter {f.name}: expected {op} {lo}, got {value!r}")
        if not self.u_m < self.u_M:
            raise ParameterError(f"parameters u_m, u_M: expected u_m < u_M, got {self.u_m} and {self.u_M}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Names of all parameters, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def unit(cls, name: str) -> str:
        """SI unit of parameter ``name`` as written in the model description."""
        return {f.name: f.metadata["unit"] for f in dataclasses.fields(cls)}[name]

    @classmethod
    def description(cls, name: str) -> str:
        return {f.name: f.metadata["description"] for f in dataclasses.fields(cls)}[name]

    def replace(self, **changes: float) -> ScaraParams:
        """Return a validated copy with ``changes`` applied; unknown names are errors."""
        unknown = set(changes) - set(self.names())
        if unknown:
            raise ParameterError(f"unknown model parameter(s) {sorted(unknown)}; known: {', '.join(self.names())}")
        return dataclasses.replace(self, **{k: float(v) for k, v in changes.items()})

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    @property
    def n(self) -> np.ndarray:
        return np.array([self.n1, self.n2])

    @property
    def K(self) -> np.ndarray:
        return np.array([self.K1, self.K2])


@dataclass(frozen=True)
class PlantModel:
    """What the rest of the project needs to know of a plant model: its motors and its named states.

    The plant contract of such a model: inputs ``u1 .. uK`` [V], the state outputs by ``state_names`` (positions
    first, then rates), the motor encoders reading ``measured``.
    """

    name: str
    motors: int
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    params: type

    @property
    def inputs(self) -> tuple[str, ...]:
        return tuple(f"u{m}" for m in range(1, self.motors + 1))

    @property
    def measured(self) -> tuple[str, ...]:
        """The motor angles the encoders read, ``theta_m1 .. theta_mK``."""
        return tuple(f"theta_m{m}" for m in range(1, self.motors + 1))

    @property
    def positions(self) -> tuple[str, ...]:
        """The angle states (the first half of the state): what every run needs from the plant."""
        return self.state_names[: len(self.state_names) // 2]


SCARA = PlantModel("scara", 2, STATE_NAMES, STATE_UNITS, ScaraParams)
