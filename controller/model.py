"""Nominal SCARA dynamics in numpy (docs/model.md).

The same equations as the C plant in ``fmu_plant/model/scara.c``, but with
smooth friction (``F = F_c tanh(dtheta_m / v_s)``) or none, as the paper's
observer and prediction models use. Every function is vectorised over a
leading batch of states: ``x`` may be ``(8,)`` or ``(..., 8)``.

State order: ``[theta1, theta2, theta_m1, theta_m2, dtheta1, dtheta2,
dtheta_m1, dtheta_m2]``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "STATE_NAMES",
    "ScaraParams",
    "ScaraModel",
    "ParameterError",
]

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

FRICTION_KINDS = ("sigmoid", "none")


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
    def inertia(self) -> tuple[float, float, float, float, float]:
        """Lumped constants ``(a1, a2, b, s, j)`` of docs/model.md, Equations of motion."""
        m3p = self.m3 + self.M_L + self.m_w
        s3 = self.m3 * self.c3 + self.M_L * self.E
        J3W = self.J3 + self.m3 * self.c3**2 + self.J_L + self.M_L * self.E**2
        L2 = self.L**2
        a1 = self.J1 + self.m1 * self.c1**2 + (self.m_e + self.m2 + m3p) * L2
        a2 = self.J2 + self.m2 * self.c2**2 + m3p * L2
        b = self.m2 * self.c2 * self.L + m3p * L2
        return a1, a2, b, s3 * self.L, J3W / 4.0

    @property
    def n(self) -> np.ndarray:
        return np.array([self.n1, self.n2])

    @property
    def K(self) -> np.ndarray:
        return np.array([self.K1, self.K2])


class ScaraModel:
    """Nominal dynamics ``dx = f(x) + B u - friction`` for a parameter set.

    Parameters
    ----------
    params : ScaraParams
        Physical parameters.
    friction : {"sigmoid", "none"}
        Smooth Coulomb friction ``F_c tanh(dtheta_m / v_s)`` or none.
    """

    def __init__(self, params: ScaraParams | None = None, friction: str = "sigmoid") -> None:
        if friction not in FRICTION_KINDS:
            raise ParameterError(f"friction: expected one of {FRICTION_KINDS}, got {friction!r}")
        self.params = params or ScaraParams()
        self.friction = friction
        p = self.params
        self.a1, self.a2, self.b, self.s, self.j = p.inertia
        self.n = p.n
        self.k = np.array([p.k1, p.k2])
        self.d = np.array([p.d1, p.d2])
        self.Jm = np.array([p.Jm1, p.Jm2])
        self.bm = np.array([p.bm1, p.bm2])
        self.Fc = np.array([p.F_c1, p.F_c2]) if friction == "sigmoid" else np.zeros(2)
        self.K = p.K
        self.B = np.zeros((8, 2))
        self.B[6, 0] = p.K1 / p.Jm1
        self.B[7, 1] = p.K2 / p.Jm2

    # -- mechanics -------------------------------------------------------
    def mass_matrix(self, x: np.ndarray) -> np.ndarray:
        """Arm mass matrix ``M(D)``, shape ``(..., 2, 2)`` (complex input allowed, for complex-step tests)."""
        x = np.asarray(x)
        D = x[..., 0] - x[..., 1]
        cH = np.cos(0.5 * D)
        M = np.empty(x.shape[:-1] + (2, 2), dtype=np.result_type(x, float))
        M[..., 0, 0] = self.a1 + self.s * cH + self.j
        M[..., 1, 1] = self.a2 + self.s * cH + self.j
        M[..., 0, 1] = M[..., 1, 0] = self.b * np.cos(D) + self.s * cH + self.j
        return M

    def coriolis(self, x: np.ndarray) -> np.ndarray:
        """Coriolis and centrifugal torques ``h``, shape ``(..., 2)``."""
        x = np.asarray(x, dtype=float)
        D = x[..., 0] - x[..., 1]
        sH = np.sin(0.5 * D)
        p = -0.5 * self.s * sH
        q = -self.b * np.sin(D) - 0.5 * self.s * sH
        w1, w2 = x[..., 4], x[..., 5]
        h = np.empty(x.shape[:-1] + (2,))
        h[..., 0] = 0.5 * p * w1**2 - p * w1 * w2 - 0.5 * p * w2**2 - q * w2**2
        h[..., 1] = q * w1**2 + 0.5 * p * w1**2 + p * w1 * w2 - 0.5 * p * w2**2
        return h

    def transmission_torque(self, x: np.ndarray) -> np.ndarray:
        """Arm-side torques ``tau_i = k_i delta_i + d_i ddelta_i``, shape ``(..., 2)``."""
        x = np.asarray(x, dtype=float)
        delta = x[..., 2:4] / self.n - x[..., 0:2]
        ddelta = x[..., 6:8] / self.n - x[..., 4:6]
        return self.k * delta + self.d * ddelta

    def friction_torque(self, x: np.ndarray) -> np.ndarray:
        """Motor-side friction of the nominal model, shape ``(..., 2)``."""
        x = np.asarray(x, dtype=float)
        return self.Fc * np.tanh(x[..., 6:8] / self.params.v_s)

    def deriv(self, x: np.ndarray, u: np.ndarray, disturbance: np.ndarray | None = None) -> np.ndarray:
        """State derivative.

        Parameters
        ----------
        x : array_like, shape (..., 8)
        u : array_like, shape (..., 2)
            Amplifier voltages [V].
        disturbance : array_like, shape (..., 2), optional
            Additive motor torques [N m] (the UKF's disturbance states).
        """
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        M = self.mass_matrix(x)
        tau = self.transmission_torque(x)
        rhs = tau - self.coriolis(x)
        det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] ** 2
        dx = np.empty(np.broadcast_shapes(x.shape, u.shape[:-1] + (8,)))
        dx[..., 0:2] = x[..., 4:6]
        dx[..., 2:4] = x[..., 6:8]
        dx[..., 4] = (M[..., 1, 1] * rhs[..., 0] - M[..., 0, 1] * rhs[..., 1]) / det
        dx[..., 5] = (M[..., 0, 0] * rhs[..., 1] - M[..., 0, 1] * rhs[..., 0]) / det
        motor = self.K * u - tau / self.n - self.bm * x[..., 6:8] - self.friction_torque(x)
        if disturbance is not None:
            motor = motor + disturbance
        dx[..., 6:8] = motor / self.Jm
        return dx

    def rk4(self, x: np.ndarray, u: np.ndarray, h: float, n_sub: int = 1, disturbance=None) -> np.ndarray:
        """``n_sub`` RK4 steps of length ``h`` with ``u`` held."""
        x = np.array(x, dtype=float)
        for _ in range(n_sub):
            k1 = self.deriv(x, u, disturbance)
            k2 = self.deriv(x + 0.5 * h * k1, u, disturbance)
            k3 = self.deriv(x + 0.5 * h * k2, u, disturbance)
            k4 = self.deriv(x + h * k3, u, disturbance)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    # -- derived outputs -------------------------------------------------
    def energy(self, x: np.ndarray) -> np.ndarray:
        """Kinetic plus elastic energy [J] (conserved without damping and friction)."""
        x = np.asarray(x)
        M = self.mass_matrix(x)
        w = x[..., 4:6]
        kin_arm = 0.5 * np.einsum("...i,...ij,...j->...", w, M, w)
        kin_motor = 0.5 * np.sum(self.Jm * x[..., 6:8] ** 2, axis=-1)
        delta = x[..., 2:4] / self.n - x[..., 0:2]
        return kin_arm + kin_motor + 0.5 * np.sum(self.k * delta**2, axis=-1)

    def load_position(self, theta1, theta2) -> tuple[np.ndarray, np.ndarray]:
        """Load centre ``(x_load, y_load)`` from the arm angles (paper eqs. 1-2)."""
        R = 2.0 * self.params.L * np.cos(0.5 * (np.asarray(theta1) - theta2)) + self.params.E
        phi = 0.5 * (np.asarray(theta1) + theta2)
        return R * np.cos(phi), R * np.sin(phi)

    def rest_state(self, theta1: float, theta2: float) -> np.ndarray:
        """State at rest with unloaded transmissions at the given arm angles."""
        return np.array([theta1, theta2, self.n[0] * theta1, self.n[1] * theta2, 0, 0, 0, 0], dtype=float)
