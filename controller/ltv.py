"""LTV prediction model along the reference (docs/controllers.md, Prediction model).

``A_k = df/dx (x*(k Ts))`` analytically (friction omitted: ``x*``, ``u*`` are
friction-free and friction is part of the disturbance), and its ZOH
discretisation at ``Ts`` by one ``expm`` of the augmented matrix
``[[A, B], [0, 0]] Ts``. Everything depends only on the reference, so it is
computed once per scenario, before the loop.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from .model import ScaraModel

__all__ = ["jacobian", "zoh", "ltv_along"]


def jacobian(model: ScaraModel, x: np.ndarray) -> np.ndarray:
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


def zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold ``(A^d, B^d)`` for a stack of ``A`` ``(K, n, n)`` and a constant ``B`` ``(n, m)``."""
    A = np.asarray(A, dtype=float)
    K, n = A.shape[0], A.shape[-1]
    m = B.shape[1]
    aug = np.zeros((K, n + m, n + m))
    aug[:, :n, :n] = A * Ts
    aug[:, :n, n:] = B * Ts
    E = expm(aug)
    return E[:, :n, :n].copy(), E[:, :n, n:].copy()


def ltv_along(model: ScaraModel, x_star: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH LTV matrices ``(A^d_k, B^d_k)`` at every reference sample ``x_star[k]``."""
    return zoh(jacobian(model, x_star), model.B, Ts)
