"""The four-axis SCARA: the two-axis arm on a lift, with a wrist that turns the hand (docs/scara4.md). Its
parameters, states and units, defined once (the C of the same model is ``scara4_dyn.c`` and ``scara4.c``).

Every number is stated with its reasoning in docs/scara4.md. All values are SI (rad, m, s, kg, N m, V).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import ParameterError, Params, PlantModel, param

__all__ = ["STATE_NAMES", "STATE_UNITS", "STATE_DESCRIPTIONS", "Scara4Params", "SCARA4", "lifted_mass",
           "hold_deflection"]  # fmt: skip

STATE_NAMES = (
    "theta1",
    "theta2",
    "z",
    "psi",
    "theta_m1",
    "theta_m2",
    "theta_m3",
    "theta_m4",
    "dtheta1",
    "dtheta2",
    "dz",
    "dpsi",
    "dtheta_m1",
    "dtheta_m2",
    "dtheta_m3",
    "dtheta_m4",
)
STATE_UNITS = ("rad", "rad", "m", "rad", "rad", "rad", "rad", "rad") + ("rad/s", "rad/s", "m/s") + ("rad/s",) * 5
STATE_DESCRIPTIONS = (
    "upper arm angle (absolute)",
    "forearm angle (absolute)",
    "lift height (carriage)",
    "hand angle relative to the wrist housing",
    "motor 1 angle",
    "motor 2 angle",
    "motor 3 (lift) angle",
    "motor 4 (wrist) angle, relative to the housing",
    "upper arm rate",
    "forearm rate",
    "lift speed",
    "hand rate relative to the housing",
    "motor 1 rate",
    "motor 2 rate",
    "motor 3 rate",
    "motor 4 rate",
)


@dataclass(frozen=True)
class Scara4Params(Params):
    """Physical parameters of the four-axis SCARA (docs/scara4.md, Parameters), SI units."""

    # the arm, as the two-axis plant's
    L: float = param(0.30, "m", "link length")
    E: float = param(0.25, "m", "wrist axis to load centre", strict=False)
    m1: float = param(2.5, "kg", "upper arm mass", strict=False)
    c1: float = param(0.15, "m", "upper arm centre of mass", None)
    J1: float = param(0.01875, "kg.m2", "upper arm inertia")
    m_e: float = param(0.8, "kg", "elbow housing mass", strict=False)
    m2: float = param(1.5, "kg", "forearm mass", strict=False)
    c2: float = param(0.15, "m", "forearm centre of mass", None)
    J2: float = param(0.01125, "kg.m2", "forearm inertia")
    m_w: float = param(0.7, "kg", "wrist housing mass, with motor 4 and its reduction", strict=False)
    J_w: float = param(4.0e-4, "kg.m2", "wrist housing inertia about the wrist axis", strict=False)
    m3: float = param(0.6, "kg", "hand (end effector) mass", strict=False)
    c3: float = param(0.12, "m", "hand centre of mass from the wrist axis", None)
    J3: float = param(5.0e-3, "kg.m2", "hand inertia", strict=False)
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
    K1: float = param(0.18, "N.m/V", "motor 1 torque per amplifier volt")
    K2: float = param(0.18, "N.m/V", "motor 2 torque per amplifier volt")
    # the lift: a ball screw raises the carriage with the whole coaxial drive and arm
    m_c: float = param(6.0, "kg", "carriage with the coaxial drive (motors 1, 2, reductions, bearings)", strict=False)
    lead: float = param(0.010, "m", "ball screw lead (per revolution)")
    J_s: float = param(2.0e-5, "kg.m2", "ball screw inertia", strict=False)
    n3: float = param(2.0, "1", "reduction, motor 3 to the screw (timing belt)")
    Jm3: float = param(1.4e-5, "kg.m2", "motor 3 inertia")
    k3: float = param(200.0, "N.m/rad", "stiffness from motor 3 to the screw (belt, coupling, screw; screw side)")
    d3: float = param(0.02, "N.m.s/rad", "damping of the same (screw side)", strict=False)
    bm3: float = param(1.0e-5, "N.m.s/rad", "motor 3 viscous friction", strict=False)
    F_c3: float = param(0.005, "N.m", "motor 3 Coulomb friction", strict=False)
    K3: float = param(0.18, "N.m/V", "motor 3 torque per amplifier volt")
    F_cz: float = param(5.0, "N", "Coulomb friction of the guides and seals on the carriage", strict=False)
    eta_s: float = param(0.9, "1", "ball screw efficiency: 1 - eta_s of the axial load is Coulomb friction", 0.0)
    g: float = param(9.81, "m/s2", "gravity", strict=False)
    # the wrist: motor 4 in the wrist housing turns the hand through a flexible reduction
    n4: float = param(50.0, "1", "reduction, wrist (harmonic drive)")
    Jm4: float = param(2.5e-6, "kg.m2", "motor 4 inertia, with the wave generator")
    k4: float = param(800.0, "N.m/rad", "wrist transmission stiffness (hand side)")
    d4: float = param(0.1, "N.m.s/rad", "wrist transmission damping (hand side)", strict=False)
    bm4: float = param(1.0e-6, "N.m.s/rad", "motor 4 viscous friction", strict=False)
    F_c4: float = param(0.001, "N.m", "motor 4 Coulomb friction", strict=False)
    K4: float = param(0.032, "N.m/V", "motor 4 torque per amplifier volt")
    stiction_ratio: float = param(1.2, "1", "static over Coulomb friction, F_s / F_c (plant only)", 1.0, False)
    u_m: float = param(-10.0, "V", "amplifier lower limit", None)
    u_M: float = param(10.0, "V", "amplifier upper limit", None)
    tau_amp: float = param(0.0, "s", "the amplifier's current loop: time constant, 1 / (2 pi bandwidth); 0: ideal "
                           "(plant only)", 0.0, False)
    v_s: float = param(0.5, "rad/s", "sigmoid friction velocity scale (models only)")

    def _check(self) -> None:
        if self.eta_s > 1.0:
            raise ParameterError(f"parameter eta_s: expected an efficiency <= 1, got {self.eta_s!r}")

    @property
    def n(self) -> np.ndarray:
        return np.array([self.n1, self.n2, self.n3, self.n4])

    @property
    def K(self) -> np.ndarray:
        return np.array([self.K1, self.K2, self.K3, self.K4])

    @property
    def screw(self) -> float:
        """``p = lead / (2 pi)``: the carriage's travel per radian of the screw [m/rad]."""
        return self.lead / (2.0 * math.pi)


def lifted_mass(p: Scara4Params) -> float:
    """Everything the screw lifts: the carriage with the drive, the arm, the wrist, the hand and the payload."""
    return p.m_c + p.m1 + p.m_e + p.m2 + p.m_w + p.m3 + p.M_L


def hold_deflection(p: Scara4Params) -> float:
    """The lift's screw-side deflection that carries the weight at rest: ``p m_z g / k3`` [rad]."""
    return p.screw * lifted_mass(p) * p.g / p.k3


SCARA4 = PlantModel(
    "scara4", 4, STATE_NAMES, STATE_UNITS, Scara4Params, outputs=("x_load", "y_load", "z_load", "hand_angle")
)
