"""The controller's nominal four-axis model: the plant's own dynamics (``fmu_plant/model/scara4_dyn.c``), called
from Python through the controller's C library (docs/scara4.md).

Friction-free, as the prediction model and the reference use it (friction is part of the disturbance the
offset-free MPC removes). Unlike the two-axis arm, the input matrix depends on the state: motor 4 sits in the
wrist housing and its torque reaches its rotor through the coupled block's mass matrix, so ``B(x)`` is returned
per state. State order: :data:`fmu_plant.model.scara4.STATE_NAMES`.
"""

from __future__ import annotations

import ctypes

import numpy as np

from fmu_plant.model.scara4 import Scara4Params

from .clib import library
from .model import _rows

__all__ = ["Scara4Dyn", "Scara4Model", "scara4_dyn", "four_axis", "NX4", "NU4"]

NX4, NU4 = 16, 4
_d4 = ctypes.c_double * 4


class Scara4Dyn(ctypes.Structure):
    """``Scara4Dyn`` of ``fmu_plant/model/scara4_dyn.h``."""

    _fields_ = [
        *[(name, ctypes.c_double) for name in ("a1", "a2", "b", "sh", "JhT", "Jw")],
        *[(name, _d4) for name in ("n", "k", "d", "Jm", "bm", "K")],
        *[(name, ctypes.c_double) for name in ("m_z", "J_s", "p", "g")],
    ]


def scara4_dyn(p: Scara4Params) -> Scara4Dyn:
    """The equations' constants of a parameter set (the lumped inertias by the C, ``scara4_inertia``)."""
    d = Scara4Dyn()
    library().scara4_inertia(p.L, p.E, p.m1, p.c1, p.J1, p.m_e, p.m2, p.c2, p.J2, p.m_w, p.J_w, p.m3, p.c3, p.J3,
                             p.M_L, p.J_L, p.m_c, ctypes.byref(d))  # fmt: skip
    for name in ("n", "k", "d", "Jm", "bm", "K"):
        getattr(d, name)[:] = [getattr(p, f"{name}{i}") for i in range(1, 5)]
    d.J_s, d.p, d.g = p.J_s, p.screw, p.g
    return d


def four_axis(params) -> bool:
    """Whether ``params`` are the four-axis machine's (16 states, four motors) rather than the two-axis arm's."""
    return len(params.n) == 4


class Scara4Model:
    """Nominal friction-free dynamics ``dx = f(x) + B(x) u`` of the four-axis SCARA.

    Parameters
    ----------
    params : Scara4Params
    """

    nx, nu = NX4, NU4

    def __init__(self, params: Scara4Params | None = None) -> None:
        self.params = params or Scara4Params()
        self.dyn = scara4_dyn(self.params)
        self._dyn = ctypes.byref(self.dyn)

    def deriv(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State derivative, ``x`` ``(..., 16)`` and ``u`` ``(..., 4)`` [V] broadcast together."""
        x = np.asarray(x, dtype=float)
        shape = np.broadcast_shapes(x.shape[:-1], np.shape(u)[:-1])
        X, _ = _rows(np.broadcast_to(x, shape + (NX4,)), NX4)
        U, _ = _rows(np.broadcast_to(np.asarray(u, dtype=float), shape + (NU4,)), NU4)
        out = np.empty_like(X)
        library().scara4_rhs_batch(self._dyn, len(X), X.ctypes.data, U.ctypes.data, out.ctypes.data)
        return out.reshape(shape + (NX4,))

    def input_matrix(self, x: np.ndarray) -> np.ndarray:
        """``B(x) = df/du``, shape ``(..., 16, 4)`` (exact: ``f`` is affine in ``u``)."""
        x = np.asarray(x, dtype=float)
        f0 = self.deriv(x, np.zeros(NU4))
        cols = [self.deriv(x, np.eye(NU4)[i]) - f0 for i in range(NU4)]
        return np.stack(cols, axis=-1)

    def jacobian(self, x: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """``df/dx`` at states ``x`` (and inputs ``u``, default 0), shape ``(..., 16, 16)``, by central differences
        with a step of ``1e-6 (1 + |x_j|)`` per state (relative error about 1e-9: the model is smooth)."""
        x = np.asarray(x, dtype=float)
        u = np.zeros(x.shape[:-1] + (NU4,)) if u is None else np.broadcast_to(u, x.shape[:-1] + (NU4,))
        h = 1e-6 * (1.0 + np.abs(x))
        cols = []
        for j in range(NX4):
            e = np.zeros(NX4)
            e[j] = 1.0
            step = h[..., j : j + 1] * e
            cols.append((self.deriv(x + step, u) - self.deriv(x - step, u)) / (2.0 * h[..., j : j + 1]))
        return np.stack(cols, axis=-1)

    def rk4(self, x: np.ndarray, u: np.ndarray, h: float, n_sub: int = 1) -> np.ndarray:
        """``n_sub`` RK4 steps of length ``h`` with ``u`` held."""
        x = np.array(x, dtype=float)
        for _ in range(n_sub):
            k1 = self.deriv(x, u)
            k2 = self.deriv(x + 0.5 * h * k1, u)
            k3 = self.deriv(x + 0.5 * h * k2, u)
            k4 = self.deriv(x + h * k3, u)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def block_forces(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The coupled block's ``Ma(alpha, psi) a + h(q, v)`` ``(n, 4)`` over ``q = [theta1, theta2, psi,
        theta_m4]``, its rates ``v`` and accelerations ``a`` (each ``(n, 4)``): the inverse dynamics."""
        q, _ = _rows(q, 4)
        v, a = _rows(v, 4)[0], _rows(a, 4)[0]
        out = np.empty_like(q)
        library().scara4_inverse_batch(self._dyn, len(q), q.ctypes.data, v.ctypes.data, a.ctypes.data,
                                       out.ctypes.data)  # fmt: skip
        return out
