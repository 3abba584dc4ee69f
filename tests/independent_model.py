"""An independent model of the two-axis SCARA, in numpy, for the tests only: the equations of docs/model.md
written again (the product has them once, in fmu_plant/model/scara_dyn.c), so that the C can be checked against
something it was not derived from. Complex states are allowed (complex-step derivatives)."""

from __future__ import annotations

import numpy as np

FRICTION_KINDS = ("sigmoid", "none")


def inertia(p):
    """The lumped constants ``(a1, a2, b, s, j)`` of docs/model.md."""
    m3p = p.m3 + p.M_L + p.m_w
    s3 = p.m3 * p.c3 + p.M_L * p.E
    J3W = p.J3 + p.m3 * p.c3**2 + p.J_L + p.M_L * p.E**2
    L2 = p.L**2
    a1 = p.J1 + p.m1 * p.c1**2 + (p.m_e + p.m2 + m3p) * L2
    a2 = p.J2 + p.m2 * p.c2**2 + m3p * L2
    b = p.m2 * p.c2 * p.L + m3p * L2
    return a1, a2, b, s3 * p.L, J3W / 4.0


class ScaraModel:
    """Nominal dynamics ``dx = f(x) + B u - friction`` for a parameter set.

    Parameters
    ----------
    params : ScaraParams
        Physical parameters.
    friction : {"sigmoid", "none"}
        Smooth Coulomb friction ``F_c tanh(dtheta_m / v_s)`` or none.
    """

    def __init__(self, params, friction: str = "sigmoid") -> None:
        if friction not in FRICTION_KINDS:
            raise ValueError(f"friction: expected one of {FRICTION_KINDS}, got {friction!r}")
        self.params = params
        self.friction = friction
        p = self.params
        self.a1, self.a2, self.b, self.s, self.j = inertia(p)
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


def jacobian(model, x: np.ndarray) -> np.ndarray:
    """``df/dx`` of the friction-free model at states ``x``, shape ``(..., 8, 8)``."""
    x = np.asarray(x, dtype=float)
    batch = x.shape[:-1]
    n, k, d, Jm, bm = model.n, model.k, model.d, model.Jm, model.bm
    G = np.zeros((2, 8))  # d tau / dx
    for i in range(2):
        G[i, i], G[i, 2 + i], G[i, 4 + i], G[i, 6 + i] = -k[i], k[i] / n[i], -d[i], d[i] / n[i]
    M = model.mass_matrix(x)
    Minv = np.linalg.inv(M)
    tau = model.transmission_torque(x)
    h = model.coriolis(x)
    acc = np.einsum("...ij,...j->...i", Minv, tau - h)
    D = x[..., 0] - x[..., 1]
    sH, cH = np.sin(0.5 * D), np.cos(0.5 * D)
    s, b = model.s, model.b
    p = -0.5 * s * sH
    q = -b * np.sin(D) - 0.5 * s * sH
    dp = -0.25 * s * cH
    dq = -b * np.cos(D) - 0.25 * s * cH
    w1, w2 = x[..., 4], x[..., 5]
    dh_dD = np.stack(
        [
            0.5 * dp * w1**2 - dp * w1 * w2 - 0.5 * dp * w2**2 - dq * w2**2,
            dq * w1**2 + 0.5 * dp * w1**2 + dp * w1 * w2 - 0.5 * dp * w2**2,
        ],
        axis=-1,
    )
    dh_dw = np.empty(batch + (2, 2))
    dh_dw[..., 0, 0] = p * w1 - p * w2
    dh_dw[..., 0, 1] = -p * w1 - p * w2 - 2 * q * w2
    dh_dw[..., 1, 0] = 2 * q * w1 + p * w1 + p * w2
    dh_dw[..., 1, 1] = p * w1 - p * w2
    # M' acc, with M' = dM/dD = [[p, q], [q, p]]
    dM_acc = np.stack([p * acc[..., 0] + q * acc[..., 1], q * acc[..., 0] + p * acc[..., 1]], axis=-1)
    dr = np.broadcast_to(G, batch + (2, 8)).copy()
    dD_col = dh_dD + dM_acc  # coefficient of dD: -(dh/dD + M' acc)
    dr[..., :, 0] -= dD_col
    dr[..., :, 1] += dD_col
    dr[..., :, 4:6] -= dh_dw
    A = np.zeros(batch + (8, 8))
    A[..., 0, 4] = A[..., 1, 5] = A[..., 2, 6] = A[..., 3, 7] = 1.0
    A[..., 4:6, :] = np.einsum("...ij,...jk->...ik", Minv, dr)
    motor = -G / n[:, None]
    motor[0, 6] -= bm[0]
    motor[1, 7] -= bm[1]
    A[..., 6:8, :] = motor / Jm[:, None]
    return A



def arm_torque(model, th, w, a, jerk):
    """``tau* = M ddtheta + h`` and its time derivative, analytically."""
    x = np.zeros((th.shape[0], 8))
    x[:, 0:2] = th
    x[:, 4:6] = w
    M = model.mass_matrix(x)
    tau = np.einsum("kij,kj->ki", M, a) + model.coriolis(x)
    D = th[:, 0] - th[:, 1]
    dD = w[:, 0] - w[:, 1]
    s, b = model.s, model.b
    sH, cH = np.sin(0.5 * D), np.cos(0.5 * D)
    p = -0.5 * s * sH
    q = -b * np.sin(D) - 0.5 * s * sH
    dp = -0.25 * s * cH
    dq = -b * np.cos(D) - 0.25 * s * cH
    w1, w2 = w[:, 0], w[:, 1]
    a1, a2 = a[:, 0], a[:, 1]
    # d/dt (M a) = M' dD a + M jerk, with M' = [[p, q], [q, p]]
    dMa = np.stack([p * a1 + q * a2, q * a1 + p * a2], axis=1) * dD[:, None]
    dMa += np.einsum("kij,kj->ki", M, jerk)
    # d/dt h = (dh/dD) dD + (dh/dw) a
    dh1_dD = 0.5 * dp * w1**2 - dp * w1 * w2 - 0.5 * dp * w2**2 - dq * w2**2
    dh2_dD = dq * w1**2 + 0.5 * dp * w1**2 + dp * w1 * w2 - 0.5 * dp * w2**2
    dh1 = dh1_dD * dD + (p * w1 - p * w2) * a1 + (-p * w1 - p * w2 - 2 * q * w2) * a2
    dh2 = dh2_dD * dD + (2 * q * w1 + p * w1 + p * w2) * a1 + (p * w1 - p * w2) * a2
    dtau = dMa + np.stack([dh1, dh2], axis=1)
    return tau, dtau


