"""What every plant model's definition is made of: validated parameter sets and the model's contract.

A parameter set is a frozen dataclass of floats, each field with its unit, description and bound (``param``);
it validates when built and :meth:`Params.replace` derives another. A :class:`PlantModel` tells the rest of the
project what it needs of a model: its motors, its named states and units, its parameters.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["ParameterError", "param", "Params", "PlantModel"]


class ParameterError(ValueError):
    """A model parameter has a value outside its admissible range."""


def param(default: float, unit: str, description: str, minimum: float | None = 0.0, strict: bool = True) -> Any:
    return field(
        default=default,
        metadata={"unit": unit, "description": description, "min": minimum, "strict": strict},
    )


class Params:
    """The mixin of a model's parameter dataclass: validation when built, names, units, descriptions."""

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
        if not getattr(self, "tau_amp", 0.0) <= 1.0:  # a current loop slower than a second is a typo
            raise ParameterError(f"parameter tau_amp: expected at most 1 s, got {self.tau_amp!r}")
        self._check()

    def _check(self) -> None:
        """Checks across parameters, beyond each one's bound (a model's set adds its own)."""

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

    def replace(self, **changes: float) -> Params:
        """Return a validated copy with ``changes`` applied; unknown names are errors."""
        unknown = set(changes) - set(self.names())
        if unknown:
            raise ParameterError(f"unknown model parameter(s) {sorted(unknown)}; known: {', '.join(self.names())}")
        return dataclasses.replace(self, **{k: float(v) for k, v in changes.items()})

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)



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
    outputs: tuple[str, ...] = ("x_load", "y_load")  # computed outputs of the FMU besides the states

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


