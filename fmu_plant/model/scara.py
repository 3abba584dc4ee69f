"""The two-axis SCARA: its parameters, states and units, defined once (the C of the same model is ``scara.c``).

Everything about the machine that is not an equation lives here: the plant FMU's variables
(:mod:`fmu_plant.variables`) and the controller's nominal model (:mod:`controller.model`) both read it.
All values are SI (rad, m, s, kg, N m, V); docs/model.md has the reasoning behind every number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import ParameterError, Params, PlantModel, param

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

@dataclass(frozen=True)
class ScaraParams(Params):
    """Physical parameters of the SCARA plant (docs/model.md, Parameters), SI units.

    Values are validated on construction; use :meth:`replace` to derive a
    modified set (it validates again).
    """

    L: float = param(0.30, "m", "link length")
    E: float = param(0.25, "m", "wrist to load centre", strict=False)
    m1: float = param(2.5, "kg", "upper arm mass", strict=False)
    c1: float = param(0.15, "m", "upper arm centre of mass", None)
    J1: float = param(0.01875, "kg.m2", "upper arm inertia")
    m_e: float = param(0.8, "kg", "elbow housing mass", strict=False)
    m2: float = param(1.5, "kg", "forearm mass", strict=False)
    c2: float = param(0.15, "m", "forearm centre of mass", None)
    J2: float = param(0.01125, "kg.m2", "forearm inertia")
    m_w: float = param(0.4, "kg", "wrist housing mass", strict=False)
    m3: float = param(0.6, "kg", "end effector mass", strict=False)
    c3: float = param(0.12, "m", "end effector centre of mass", None)
    J3: float = param(5.0e-3, "kg.m2", "end effector inertia", strict=False)
    M_L: float = param(0.15, "kg", "payload mass", strict=False)
    J_L: float = param(1.7e-3, "kg.m2", "payload inertia", strict=False)
    n1: float = param(80.0, "1", "reduction, joint 1")
    n2: float = param(80.0, "1", "reduction, joint 2")
    Jm1: float = param(5.0e-5, "kg.m2", "motor 1 inertia")
    Jm2: float = param(5.0e-5, "kg.m2", "motor 2 inertia")
    k1: float = param(2.0e4, "N.m/rad", "transmission stiffness 1 (arm side)")
    k2: float = param(1.2e4, "N.m/rad", "transmission stiffness 2 (arm side)")
    d1: float = param(3.0, "N.m.s/rad", "transmission damping 1 (arm side)", strict=False)
    d2: float = param(2.0, "N.m.s/rad", "transmission damping 2 (arm side)", strict=False)
    bm1: float = param(2.0e-5, "N.m.s/rad", "motor 1 viscous friction", strict=False)
    bm2: float = param(2.0e-5, "N.m.s/rad", "motor 2 viscous friction", strict=False)
    F_c1: float = param(0.003, "N.m", "motor 1 Coulomb friction", strict=False)
    F_c2: float = param(0.003, "N.m", "motor 2 Coulomb friction", strict=False)
    stiction_ratio: float = param(1.2, "1", "static over Coulomb friction, F_s / F_c (plant only)", 1.0, False)
    K1: float = param(0.18, "N.m/V", "motor 1 torque per amplifier volt")
    K2: float = param(0.18, "N.m/V", "motor 2 torque per amplifier volt")
    u_m: float = param(-10.0, "V", "amplifier lower limit", None)
    u_M: float = param(10.0, "V", "amplifier upper limit", None)
    tau_amp: float = param(0.0, "s", "the amplifier's current loop: time constant, 1 / (2 pi bandwidth); 0: ideal "
                           "(plant only)", 0.0, False)
    v_s: float = param(0.5, "rad/s", "sigmoid friction velocity scale (models only)")

    @property
    def n(self) -> np.ndarray:
        return np.array([self.n1, self.n2])

    @property
    def K(self) -> np.ndarray:
        return np.array([self.K1, self.K2])


SCARA = PlantModel("scara", 2, STATE_NAMES, STATE_UNITS, ScaraParams)
