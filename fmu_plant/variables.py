"""The FMU's variables: one list that writes both modelDescription.xml and
the C accessor table ``scara_vars.h``, so the two cannot disagree.

Names, units and start values come from the model's definition (:mod:`fmu_plant.model.scara`);
a test checks that the C defaults in ``scara.c`` equal them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .model.scara import SCARA, STATE_DESCRIPTIONS, STATE_NAMES, STATE_UNITS, ScaraParams

__all__ = ["Variable", "variables", "VARIANTS", "DEFAULT_ALPHA_RETRACTED"]

DEFAULT_ALPHA_RETRACTED = math.radians(70.0)


@dataclass(frozen=True)
class Variable:
    """One model variable.

    ``field`` is the C lvalue in ``ScaraData *d``; the FMU value is
    ``field * scale`` (``scale`` != 1 only for vendor-style variants).
    """

    name: str
    vr: int
    type: str  # Real | Enumeration
    causality: str  # input | output | parameter | independent
    variability: str  # continuous | fixed | tunable
    initial: str | None
    start: float | int | None
    unit: str | None
    field: str
    kind: str  # VK_INPUT | VK_STATE | VK_CALCULATED | VK_PARAMETER | VK_TIME
    description: str
    scale: float = 1.0


def default_state(params: ScaraParams | None = None) -> list[float]:
    """Retracted pose at rest (``alpha = 70 deg``, ``phi = pi``), unloaded transmissions."""
    p = params or ScaraParams()
    th1 = math.pi + DEFAULT_ALPHA_RETRACTED
    th2 = math.pi - DEFAULT_ALPHA_RETRACTED
    return [th1, th2, p.n1 * th1, p.n2 * th2, 0.0, 0.0, 0.0, 0.0]


def _builtin() -> list[Variable]:
    p = ScaraParams()
    out: list[Variable] = []
    for i, name in enumerate(SCARA.inputs):
        out.append(
            Variable(
                name,
                1 + i,
                "Real",
                "input",
                "continuous",
                None,
                0.0,
                "V",
                f"d->u_in[{i}]",
                "VK_INPUT",
                f"amplifier command {i + 1}",
            )
        )
    x0 = default_state(p)
    for i, name in enumerate(STATE_NAMES):
        out.append(
            Variable(
                name,
                10 + i,
                "Real",
                "output",
                "continuous",
                "exact",
                x0[i],
                STATE_UNITS[i],
                f"d->st.x[{i}]",
                "VK_STATE",
                STATE_DESCRIPTIONS[i],
            )
        )
    out.append(
        Variable(
            "x_load",
            20,
            "Real",
            "output",
            "continuous",
            "calculated",
            None,
            "m",
            "d->x_load",
            "VK_CALCULATED",
            "load centre, x",
        )
    )
    out.append(
        Variable(
            "y_load",
            21,
            "Real",
            "output",
            "continuous",
            "calculated",
            None,
            "m",
            "d->y_load",
            "VK_CALCULATED",
            "load centre, y",
        )
    )
    vr = 100
    for name in ScaraParams.names():
        if name == "v_s":  # a property of the smooth models only, not of the plant
            continue
        unit = ScaraParams.unit(name)
        out.append(
            Variable(
                name,
                vr,
                "Real",
                "parameter",
                "fixed",
                "exact",
                getattr(p, name),
                None if unit == "1" else unit,
                f"d->p.{name}",
                "VK_PARAMETER",
                ScaraParams.description(name),
            )
        )
        vr += 1
    out.append(
        Variable(
            "sub_step",
            190,
            "Real",
            "parameter",
            "fixed",
            "exact",
            1.0e-5,
            "s",
            "d->p.sub_step",
            "VK_PARAMETER",
            "internal RK4 step",
        )
    )
    out.append(
        Variable(
            "friction_model",
            200,
            "Enumeration",
            "parameter",
            "fixed",
            "exact",
            1,
            None,
            "d->p.friction_model",
            "VK_PARAMETER",
            "friction in the plant: none or karnopp",
        )
    )
    return out


# A stand-in for a vendor's FMU: other names, angles in degrees.
_VENDOR_NAMES = {
    "u1": "Amp.cmd1",
    "u2": "Amp.cmd2",
    "theta1": "Arm.q1",
    "theta2": "Arm.q2",
    "theta_m1": "Motor1.phi",
    "theta_m2": "Motor2.phi",
    "dtheta1": "Arm.qd1",
    "dtheta2": "Arm.qd2",
    "dtheta_m1": "Motor1.w",
    "dtheta_m2": "Motor2.w",
}
_DEG = 180.0 / math.pi


def _vendor_demo() -> list[Variable]:
    out = []
    for v in _builtin():
        if v.name in _VENDOR_NAMES:
            if v.unit in ("rad", "rad/s"):
                unit = "deg" if v.unit == "rad" else "deg/s"
                start = None if v.start is None else v.start * _DEG
                v = replace(v, unit=unit, start=start, scale=_DEG)
            v = replace(v, name=_VENDOR_NAMES[v.name])
        out.append(v)
    return out


VARIANTS = {
    "builtin": _builtin,
    "vendor-demo": _vendor_demo,
    "fault-demo": _builtin,
    "discard-demo": _builtin,
    "fatal-demo": _builtin,
    "missing-export": _builtin,
    "segv-demo": _builtin,
    "abort-demo": _builtin,
    "hang-demo": _builtin,
    "exit-demo": _builtin,
    "segv-instantiate-demo": _builtin,
    "segv-first-step-demo": _builtin,
}

# Compile-time defines per variant, written into the generated header.
# fault-demo stands for a vendor FMU that fails mid-run: doStep returns an
# error once the time passes 0.5 s (discard-demo: Discard, fatal-demo: Fatal). missing-export lacks fmi2GetStringStatus,
# as a careless vendor build might (it validates, and fails at load time).
VARIANT_DEFINES = {
    "fault-demo": {"SCARA_FAULT_TIME": "0.5"},
    "discard-demo": {"SCARA_FAULT_TIME": "0.5", "SCARA_FAULT_STATUS": "ST_DISCARD"},
    "fatal-demo": {"SCARA_FAULT_TIME": "0.5", "SCARA_FAULT_STATUS": "ST_FATAL"},
    "missing-export": {"SCARA_OMIT_EXPORT": "1"},
    # vendor binaries that crash or hang in doStep once the time passes 0.5 s, or crash in instantiate
    "segv-demo": {"SCARA_CRASH_TIME": "0.5", "SCARA_CRASH_KIND": "1"},
    "abort-demo": {"SCARA_CRASH_TIME": "0.5", "SCARA_CRASH_KIND": "2"},
    "hang-demo": {"SCARA_CRASH_TIME": "0.5", "SCARA_CRASH_KIND": "3"},
    "exit-demo": {"SCARA_CRASH_TIME": "0.5", "SCARA_CRASH_KIND": "4"},
    "segv-instantiate-demo": {"SCARA_CRASH_INSTANTIATE": "1"},
    "segv-first-step-demo": {"SCARA_CRASH_TIME": "0.0", "SCARA_CRASH_KIND": "1"},
}


def variables(variant: str = "builtin") -> list[Variable]:
    """The variable list of a build variant."""
    try:
        return VARIANTS[variant]()
    except KeyError:
        raise ValueError(f"unknown FMU variant {variant!r}; expected one of {sorted(VARIANTS)}") from None
