"""The controller's nominal SCARA model: the plant's own dynamics (``fmu_plant/model/scara_dyn.c``), called from
Python through the controller's C library, never written again here.

The same equations as the plant FMU, with smooth friction (``F = F_c tanh(dtheta_m / v_s)``) or none, as the
paper's observer and prediction models use. Every function takes a leading batch of states: ``x`` may be ``(8,)``
or ``(..., 8)``. State order: ``[theta1, theta2, theta_m1, theta_m2, dtheta1, dtheta2, dtheta_m1, dtheta_m2]``.
The parameters, state names and units are the model's definition (:mod:`fmu_plant.model.scara`).
"""

from __future__ import annotations

import ctypes

import numpy as np

from fmu_plant.model.scara import STATE_NAMES, ParameterError, ScaraParams

from .clib import library

__all__ = ["STATE_NAMES", "ScaraParams", "ScaraModel", "ParameterError", "load_position", "load_pose4"]

FRICTION_KINDS = ("sigmoid", "none")


def _rows(a, width: int) -> tuple[np.ndarray, tuple[int, ...]]:
    """``a`` as C-contiguous rows of ``width`` and the batch shape it had."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    return a.reshape(-1, width), a.shape[:-1]


def load_position(theta1, theta2, L: float, E: float) -> tuple[np.ndarray, np.ndarray]:
    """Load centre ``(x_load, y_load)`` [m] from the arm angles (paper eqs. 1-2), any shape."""
    t1 = np.ascontiguousarray(theta1, dtype=np.float64)
    t2 = np.ascontiguousarray(np.broadcast_to(theta2, t1.shape), dtype=np.float64)
    x, y = np.empty_like(t1), np.empty_like(t1)
    library().scara_load_batch(float(L), float(E), t1.size, t1.ctypes.data, t2.ctypes.data, x.ctypes.data,
                               y.ctypes.data)  # fmt: skip
    return x, y


def load_pose4(x: np.ndarray, L: float, E: float) -> np.ndarray:
    """The four-axis machine's load pose from its states ``(n, 16)``: ``(n, 4)`` of x, y, z [m] and the hand's
    angle [rad] (``fmu_plant/model/scara4_dyn.c``, the plant's own kinematics)."""
    X, batch = _rows(x, 16)
    out = np.empty((len(X), 4))
    library().scara4_load_batch(float(L), float(E), len(X), X.ctypes.data, out.ctypes.data)
    return out.reshape(batch + (4,))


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
        from .ukf_model import scara_dyn

        if friction not in FRICTION_KINDS:
            raise ParameterError(f"friction: expected one of {FRICTION_KINDS}, got {friction!r}")
        self.params = params or ScaraParams()
        self.friction = friction
        p = self.params
        self.dyn = scara_dyn(p)
        self._dyn = ctypes.byref(self.dyn)
        self.a1, self.a2, self.b, self.s, self.j = (getattr(self.dyn, k) for k in ("a1", "a2", "b", "s", "j"))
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
        """Arm mass matrix ``M(D)``, shape ``(..., 2, 2)``."""
        x = np.asarray(x, dtype=float)
        D = np.ascontiguousarray(x[..., 0] - x[..., 1]).reshape(-1)
        m = np.empty((D.size, 3))
        library().scara_mass_batch(self._dyn, D.size, D.ctypes.data, m.ctypes.data)
        M = np.stack([m[:, 0], m[:, 1], m[:, 1], m[:, 2]], axis=1).reshape(x.shape[:-1] + (2, 2))
        return M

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
        shape = np.broadcast_shapes(x.shape[:-1], np.shape(u)[:-1],
                                    () if disturbance is None else np.shape(disturbance)[:-1])  # fmt: skip
        X, _ = _rows(np.broadcast_to(x, shape + (8,)), 8)
        U, _ = _rows(np.broadcast_to(np.asarray(u, dtype=float), shape + (2,)), 2)
        dist = None if disturbance is None else _rows(np.broadcast_to(disturbance, shape + (2,)), 2)[0]
        out = np.empty_like(X)
        Fc = np.ascontiguousarray(self.Fc)
        library().scara_rhs_batch(
            self._dyn, len(X), X.ctypes.data, U.ctypes.data, Fc.ctypes.data if self.friction == "sigmoid" else None,
            float(self.params.v_s), None if dist is None else dist.ctypes.data, out.ctypes.data,
        )  # fmt: skip
        return out.reshape(shape + (8,))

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

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """``df/dx`` of the friction-free model at states ``x``, shape ``(..., 8, 8)``."""
        X, batch = _rows(x, 8)
        A = np.empty((len(X), 8, 8))
        library().scara_jacobian_batch(self._dyn, len(X), X.ctypes.data, A.ctypes.data)
        return A.reshape(batch + (8, 8))

    def inverse_dynamics(self, theta, dtheta, ddtheta, jerk) -> tuple[np.ndarray, np.ndarray]:
        """Arm torques ``tau = M ddtheta + h`` along a motion ``(n, 2)`` each, and their time derivative."""
        th, _ = _rows(theta, 2)
        w, a, j = (_rows(v, 2)[0] for v in (dtheta, ddtheta, jerk))
        tau, dtau = np.empty_like(th), np.empty_like(th)
        library().scara_inverse_dynamics_batch(
            self._dyn, len(th), th.ctypes.data, w.ctypes.data, a.ctypes.data, j.ctypes.data, tau.ctypes.data,
            dtau.ctypes.data,
        )  # fmt: skip
        return tau, dtau

    # -- derived outputs -------------------------------------------------
    def energy(self, x: np.ndarray) -> np.ndarray:
        """Kinetic plus elastic energy [J] (conserved without damping and friction)."""
        X, batch = _rows(x, 8)
        E = np.empty(len(X))
        library().scara_energy_batch(self._dyn, len(X), X.ctypes.data, E.ctypes.data)
        return E.reshape(batch)

    def load_position(self, theta1, theta2) -> tuple[np.ndarray, np.ndarray]:
        """Load centre ``(x_load, y_load)`` from the arm angles (paper eqs. 1-2)."""
        return load_position(theta1, theta2, self.params.L, self.params.E)

    def rest_state(self, theta1: float, theta2: float) -> np.ndarray:
        """State at rest with unloaded transmissions at the given arm angles."""
        return np.array([theta1, theta2, self.n[0] * theta1, self.n[1] * theta2, 0, 0, 0, 0], dtype=float)
