"""The FMU's variables: one list that writes both modelDescription.xml and
the C accessor table ``scara_vars.h``, so the two cannot disagree.

Names, units and start values come from the model's definition (:mod:`fmu_plant.model.scara`);
a test checks that the C defaults in ``scara.c`` equal them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .model import scara4 as S4
from .model.scara import SCARA, STATE_DESCRIPTIONS, ScaraParams
from .model.scara4 import SCARA4, Scara4Params, hold_deflection

__all__ = ["Variable", "variables", "VARIANTS", "DEFAULT_ALPHA_RETRACTED"]

DEFAULT_ALPHA_RETRACTED = math.radians(70.0)


@dataclass(frozen=True)
class Variable:
    """One model variable.

    ``field`` is the C lvalue in ``PlantData *d``; the FMU value is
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


def default_state4(params: Scara4Params | None = None) -> list[float]:
    """The four-axis machine at rest in the retracted pose, the carriage at z = 0 held by the lift's
    transmission (its deflection carries the weight), the hand straight (``psi = 0``)."""
    p = params or Scara4Params()
    th1 = math.pi + DEFAULT_ALPHA_RETRACTED
    th2 = math.pi - DEFAULT_ALPHA_RETRACTED
    hold = hold_deflection(p)  # the screw-side deflection that carries the weight
    q = [th1, th2, 0.0, 0.0, p.n1 * th1, p.n2 * th2, p.n3 * hold, 0.0]
    return q + [0.0] * 8


# the computed outputs of each model: name, unit, description
_OUTPUTS = {
    "x_load": ("m", "load centre, x"),
    "y_load": ("m", "load centre, y"),
    "z_load": ("m", "load height (the carriage's)"),
    "hand_angle": ("rad", "the hand's angle, phi + psi"),
}


def _model_variables(model, p, x0, descriptions, output_vr: int) -> list[Variable]:
    """The variables of a plant model: inputs from 1, states from 10, the computed outputs from ``output_vr``,
    the parameters from 100, then the integrator's sub-step and the friction model."""
    out: list[Variable] = []
    for i, name in enumerate(model.inputs):
        out.append(Variable(name, 1 + i, "Real", "input", "continuous", None, 0.0, "V", f"d->u_in[{i}]", "VK_INPUT",
                            f"amplifier command {i + 1}"))  # fmt: skip
    for i, name in enumerate(model.state_names):
        out.append(Variable(name, 10 + i, "Real", "output", "continuous", "exact", x0[i], model.state_units[i],
                            f"d->st.x[{i}]", "VK_STATE", descriptions[i]))  # fmt: skip
    for k, name in enumerate(model.outputs):
        unit, desc = _OUTPUTS[name]
        out.append(Variable(name, output_vr + k, "Real", "output", "continuous", "calculated", None, unit,
                            f"d->out[{k}]", "VK_CALCULATED", desc))  # fmt: skip
    cls = model.params
    vr = 100
    for name in cls.names():
        if name == "v_s":  # a property of the smooth models only, not of the plant
            continue
        unit = cls.unit(name)
        out.append(Variable(name, vr, "Real", "parameter", "fixed", "exact", getattr(p, name),
                            None if unit == "1" else unit, f"d->p.{name}", "VK_PARAMETER", cls.description(name)))
        vr += 1  # fmt: skip
    out.append(Variable("sub_step", 190, "Real", "parameter", "fixed", "exact", 1.0e-5, "s", "d->p.sub_step",
                        "VK_PARAMETER", "internal RK4 step"))  # fmt: skip
    out.append(Variable("friction_model", 200, "Enumeration", "parameter", "fixed", "exact", 1, None,
                        "d->p.friction_model", "VK_PARAMETER", "friction in the plant: none or karnopp"))  # fmt: skip
    return out


def _builtin() -> list[Variable]:
    p = ScaraParams()
    return _model_variables(SCARA, p, default_state(p), STATE_DESCRIPTIONS, 20)


def _builtin4() -> list[Variable]:
    p = Scara4Params()
    return _model_variables(SCARA4, p, default_state4(p), S4.STATE_DESCRIPTIONS, 30)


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


_VENDOR_NAMES4 = {
    **_VENDOR_NAMES,
    "u3": "Amp.cmd3",
    "u4": "Amp.cmd4",
    "z": "Lift.z",
    "psi": "Wrist.q",
    "theta_m3": "Motor3.phi",
    "theta_m4": "Motor4.phi",
    "dz": "Lift.v",
    "dpsi": "Wrist.qd",
    "dtheta_m3": "Motor3.w",
    "dtheta_m4": "Motor4.w",
}


def _vendor(builtin, names: dict[str, str]) -> list[Variable]:
    """A built-in variable list with the contract's variables renamed, their angles in degrees."""
    out = []
    for v in builtin():
        if v.name in names:
            if v.unit in ("rad", "rad/s"):
                unit = "deg" if v.unit == "rad" else "deg/s"
                start = None if v.start is None else v.start * _DEG
                v = replace(v, unit=unit, start=start, scale=_DEG)
            v = replace(v, name=names[v.name])
        out.append(v)
    return out


def _vendor_demo() -> list[Variable]:
    return _vendor(_builtin, _VENDOR_NAMES)


def _vendor_demo4() -> list[Variable]:
    return _vendor(_builtin4, _VENDOR_NAMES4)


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


# the four-axis machine's variants: the same names and defines, over its own variables
VARIANTS4 = {name: _builtin4 for name in VARIANTS} | {"vendor-demo": _vendor_demo4}


def variables(variant: str = "builtin", model: str = "scara") -> list[Variable]:
    """The variable list of a build variant of a plant model."""
    table = {"scara": VARIANTS, "scara4": VARIANTS4}.get(model)
    if table is None:
        raise ValueError(f"unknown plant model {model!r}; expected scara or scara4")
    try:
        return table[variant]()
    except KeyError:
        raise ValueError(f"unknown FMU variant {variant!r} of {model}; expected one of {sorted(table)}") from None
