"""The UKF's process model, compiled: 8 plant states plus 2 motor disturbance torques.

States are deviations from the reference, ``z = [x - x*, d]``, so that the
filter's numbers stay small (motor angles are hundreds of radians in
absolute terms). Propagation from sample ``k`` to ``k + 1``: RK4 on the
absolute state ``x*_k + z`` with sigmoid friction and the input held, then
subtract ``x*_{k+1}``. One call propagates every sigma point.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .model import ScaraParams

__all__ = ["pack_params", "propagate", "propagate_batch", "NZ"]

NZ = 10


def pack_params(p: ScaraParams) -> np.ndarray:
    a1, a2, b, s, j = p.inertia
    return np.array(
        [
            a1,
            a2,
            b,
            s,
            j,
            p.n1,
            p.n2,
            p.k1,
            p.k2,
            p.d1,
            p.d2,
            p.Jm1,
            p.Jm2,
            p.bm1,
            p.bm2,
            p.F_c1,
            p.F_c2,
            p.K1,
            p.K2,
            p.v_s,
        ]
    )


@njit(cache=True, fastmath=False)
def _deriv(p, x, u, d, out):
    a1, a2, b, s, j = p[0], p[1], p[2], p[3], p[4]
    n1, n2, k1, k2, d1, d2 = p[5], p[6], p[7], p[8], p[9], p[10]
    Jm1, Jm2, bm1, bm2, Fc1, Fc2, K1, K2, vs = p[11], p[12], p[13], p[14], p[15], p[16], p[17], p[18], p[19]
    D = x[0] - x[1]
    cH = np.cos(0.5 * D)
    sH = np.sin(0.5 * D)
    cD = 2.0 * cH * cH - 1.0
    sD = 2.0 * sH * cH
    M11 = a1 + s * cH + j
    M22 = a2 + s * cH + j
    M12 = b * cD + s * cH + j
    pc = -0.5 * s * sH
    qc = -b * sD - 0.5 * s * sH
    w1 = x[4]
    w2 = x[5]
    h1 = 0.5 * pc * w1 * w1 - pc * w1 * w2 - 0.5 * pc * w2 * w2 - qc * w2 * w2
    h2 = qc * w1 * w1 + 0.5 * pc * w1 * w1 + pc * w1 * w2 - 0.5 * pc * w2 * w2
    t1 = k1 * (x[2] / n1 - x[0]) + d1 * (x[6] / n1 - x[4])
    t2 = k2 * (x[3] / n2 - x[1]) + d2 * (x[7] / n2 - x[5])
    r1 = t1 - h1
    r2 = t2 - h2
    det = M11 * M22 - M12 * M12
    out[0] = w1
    out[1] = w2
    out[2] = x[6]
    out[3] = x[7]
    out[4] = (M22 * r1 - M12 * r2) / det
    out[5] = (M11 * r2 - M12 * r1) / det
    out[6] = (K1 * u[0] - t1 / n1 - bm1 * x[6] - Fc1 * np.tanh(x[6] / vs) + d[0]) / Jm1
    out[7] = (K2 * u[1] - t2 / n2 - bm2 * x[7] - Fc2 * np.tanh(x[7] / vs) + d[1]) / Jm2


@njit(cache=True)
def propagate(p, z, xs0, xs1, u, h, n_sub, out):
    """One point: ``out = [RK4(x*_k + z[:8]) - x*_{k+1}, z[8:]]``."""
    x = np.empty(8)
    xt = np.empty(8)
    k1 = np.empty(8)
    k2 = np.empty(8)
    k3 = np.empty(8)
    k4 = np.empty(8)
    d = z[8:10]
    for i in range(8):
        x[i] = xs0[i] + z[i]
    for _ in range(n_sub):
        _deriv(p, x, u, d, k1)
        for i in range(8):
            xt[i] = x[i] + 0.5 * h * k1[i]
        _deriv(p, xt, u, d, k2)
        for i in range(8):
            xt[i] = x[i] + 0.5 * h * k2[i]
        _deriv(p, xt, u, d, k3)
        for i in range(8):
            xt[i] = x[i] + h * k3[i]
        _deriv(p, xt, u, d, k4)
        for i in range(8):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    for i in range(8):
        out[i] = x[i] - xs1[i]
    out[8] = z[8]
    out[9] = z[9]


@njit(cache=True)
def propagate_batch(p, Z, xs0, xs1, u, h, n_sub, out):
    """Every row of ``Z`` (the sigma points) at once."""
    for r in range(Z.shape[0]):
        propagate(p, Z[r], xs0, xs1, u, h, n_sub, out[r])
