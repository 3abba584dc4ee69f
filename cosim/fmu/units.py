"""Units of mapped FMU variables: the factor from the FMU's unit to SI.

Known units are converted directly (deg, rad, mrad, deg/s, rad/s, rpm, V,
mV); any other unit whose ``<Unit>`` definition gives base-unit exponents of
the right dimension and a factor (no offset) is converted by that factor.
Anything else is an error unless the scenario declares ``plant.scale``.
"""

from __future__ import annotations

import math

__all__ = ["KIND_OF", "si_factor", "UnitProblem"]

def _kinds() -> dict[str, str]:
    """Contract name -> physical kind, from the plant models' definitions (inputs volts, states by unit)."""
    from fmu_plant.model import MODELS

    out: dict[str, str] = {}
    for model in MODELS.values():
        out.update({n: "voltage" for n in model.inputs})
        for name, unit in zip(model.state_names, model.state_units, strict=True):
            out[name] = {"rad": "angle", "rad/s": "rate", "m": "length", "m/s": "speed"}.get(unit, unit)
    return out


KIND_OF = _kinds()  # contract variable -> the dimension it must have

KNOWN = {
    "angle": {"rad": 1.0, "deg": math.pi / 180, "mrad": 1e-3, "rev": 2 * math.pi},
    "rate": {
        "rad/s": 1.0,
        "deg/s": math.pi / 180,
        "rpm": 2 * math.pi / 60,
        "1/min": 2 * math.pi / 60,
        "rev/s": 2 * math.pi,
        "mrad/s": 1e-3,
    },
    "voltage": {"V": 1.0, "mV": 1e-3, "kV": 1e3},
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6},
    "speed": {"m/s": 1.0, "mm/s": 1e-3},
}
EXPONENTS = {
    "angle": {"rad": 1},
    "rate": {"rad": 1, "s": -1},
    "voltage": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "length": {"m": 1},
    "speed": {"m": 1, "s": -1},
}
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class UnitProblem(ValueError):
    """A mapped variable's unit cannot be converted to SI."""


def si_factor(unit: str | None, kind: str, definitions) -> tuple[float, str]:
    """``(factor, how)`` such that ``SI = factor * FMU value``.

    ``definitions`` is fmpy's ``modelDescription.unitDefinitions``. A missing
    unit is taken as SI (``how`` says so, for the pre-flight warnings).
    """
    if not unit:
        return 1.0, "no unit declared: taken as SI"
    if unit in KNOWN[kind]:
        return KNOWN[kind][unit], f"{unit} (known)"
    for d in definitions or []:
        if d.name != unit or d.baseUnit is None:
            continue
        b = d.baseUnit
        exps = {k: getattr(b, k, 0) or 0 for k in _BASE}
        want = {k: EXPONENTS[kind].get(k, 0) for k in _BASE}
        # an angle may also be declared dimensionless (rad exponent 0)
        alt = dict(want, rad=0)
        if exps != want and exps != alt:
            raise UnitProblem(f"unit {unit!r} has base units {_fmt(exps)}, expected a {kind} ({_fmt(want)})")
        if getattr(b, "offset", 0) not in (0, 0.0, None):
            raise UnitProblem(f"unit {unit!r} has an offset; only factors are supported")
        return float(getattr(b, "factor", 1.0) or 1.0), f"{unit} (factor {b.factor} from its definition)"
    raise UnitProblem(f"unknown unit {unit!r} for a {kind}: declare plant.scale for it")


def _fmt(exps: dict) -> str:
    return " ".join(f"{k}^{v}" for k, v in exps.items() if v) or "1"
