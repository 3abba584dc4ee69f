"""The UKF's process model, compiled: 8 plant states plus 2 motor disturbance torques.

States are deviations from the reference, ``z = [x - x*, d]``, so that the
filter's numbers stay small (motor angles are hundreds of radians in
absolute terms). Propagation from sample ``k`` to ``k + 1``: RK4 on the
absolute state ``x*_k + z`` with the input held, then subtract
``x*_{k+1}``. One call propagates every sigma point.

Friction: the paper's sigmoid ``F_c tanh(v / v_s)`` (``friction = 0``), or
the plant's Karnopp stick-slip (``friction = 1``, docs/model.md, Friction), with
the mode decided once per RK4 sub-step as the plant does. The filter has no
stuck flag in its state, so a motor counts as stuck when friction alone
could stop it within the sub-step (``|v| <= F_c h / Jm``) and stiction holds
the net torque (disturbance included); a sliding motor that reverses within
a sub-step sticks if stiction then holds it. The UKF needs no derivatives,
so the non-smooth model is allowed.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from controller.model import ScaraParams

__all__ = ["pack_params", "propagate", "propagate_batch", "NZ"]

NZ = 10  # 8 plant states and 2 disturbance torques; then, when estimated, the 2 friction levels and the payload


FRICTION_MODES = {"sigmoid": 0.0, "karnopp": 1.0}


def pack_params(p: ScaraParams, friction: str = "sigmoid", friction_index: int = -1, payload_index: int = -1):
    """The model's numbers in one vector: the friction mode (``FRICTION_MODES``), then where the state holds
    the friction levels' and the payload's deviations from the model (-1: not estimated)."""
    if friction not in FRICTION_MODES:
        raise ValueError(f"friction: expected one of {tuple(FRICTION_MODES)}, got {friction!r}")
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
            p.stiction_ratio,
            FRICTION_MODES[friction],
            p.L,
            p.E,
            friction_index,
            payload_index,
            p.M_L,
        ]
    )


@njit(cache=True, fastmath=False, inline="always")
def _deriv(p, x, u, d, out):
    """The sigmoid model."""
    _deriv_f(p, x, u, d, p[15] * np.tanh(x[6] / p[19]), p[16] * np.tanh(x[7] / p[19]), out)


@njit(cache=True, fastmath=False, inline="always")
def _deriv_f(p, x, u, d, f1, f2, out):
    """The dynamics with the motor friction torques ``f1, f2`` given."""
    a1, a2, b, s, j = p[0], p[1], p[2], p[3], p[4]
    n1, n2, k1, k2, d1, d2 = p[5], p[6], p[7], p[8], p[9], p[10]
    Jm1, Jm2, bm1, bm2, K1, K2 = p[11], p[12], p[13], p[14], p[17], p[18]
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
    out[6] = (K1 * u[0] - t1 / n1 - bm1 * x[6] - f1 + d[0]) / Jm1
    out[7] = (K2 * u[1] - t2 / n2 - bm2 * x[7] - f2 + d[1]) / Jm2


@njit(cache=True, fastmath=False, inline="always")
def _deriv_karnopp(p, x, u, d, F1, F2, stuck1, stuck2, out):
    """``_deriv`` with the friction torques given and stuck motors frozen."""
    _deriv_f(p, x, u, d, F1, F2, out)
    if stuck1:
        out[2] = 0.0
        out[6] = 0.0
    if stuck2:
        out[3] = 0.0
        out[7] = 0.0


@njit(cache=True, inline="always")
def _net_motor_torque(p, x, u, d, i):
    """Motor torque without Coulomb friction: what stiction has to hold."""
    n, k, dd = p[5 + i], p[7 + i], p[9 + i]
    tau = k * (x[2 + i] / n - x[i]) + dd * (x[6 + i] / n - x[4 + i])
    return p[17 + i] * u[i] - tau / n - p[13 + i] * x[6 + i] + d[i]


@njit(cache=True, inline="always")
def _mode(p, x, u, d, h, i):
    """``(stuck, direction)`` of motor ``i`` for the coming sub-step; a stuck motor's velocity is zeroed."""
    Fc = p[15 + i]
    Tn = _net_motor_torque(p, x, u, d, i)
    if abs(x[6 + i]) <= Fc * h / p[11 + i] and abs(Tn) <= p[20] * Fc:
        x[6 + i] = 0.0
        return True, 0.0
    v = x[6 + i]
    return False, (np.sign(v) if v != 0.0 else np.sign(Tn))


@njit(cache=True, inline="always")
def _stick_on_reversal(p, x, u, d, i, dirn):
    """A sliding motor whose velocity reached or crossed zero sticks if stiction can hold it."""
    if dirn != 0.0 and x[6 + i] * dirn <= 0.0:
        v = x[6 + i]
        x[6 + i] = 0.0
        if abs(_net_motor_torque(p, x, u, d, i)) > p[20] * p[15 + i]:
            x[6 + i] = v


@njit(cache=True, inline="always")
def _rk4_karnopp(p, x, u, d, h, xt, k1, k2, k3, k4):
    """One sub-step with the stick-slip mode decided at its start (as the plant does)."""
    s1, dir1 = _mode(p, x, u, d, h, 0)
    s2, dir2 = _mode(p, x, u, d, h, 1)
    F1, F2 = p[15] * dir1, p[16] * dir2
    _deriv_karnopp(p, x, u, d, F1, F2, s1, s2, k1)
    for i in range(8):
        xt[i] = x[i] + 0.5 * h * k1[i]
    _deriv_karnopp(p, xt, u, d, F1, F2, s1, s2, k2)
    for i in range(8):
        xt[i] = x[i] + 0.5 * h * k2[i]
    _deriv_karnopp(p, xt, u, d, F1, F2, s1, s2, k3)
    for i in range(8):
        xt[i] = x[i] + h * k3[i]
    _deriv_karnopp(p, xt, u, d, F1, F2, s1, s2, k4)
    for i in range(8):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    if not s1:
        _stick_on_reversal(p, x, u, d, 0, dir1)
    if not s2:
        _stick_on_reversal(p, x, u, d, 1, dir2)


@njit(cache=True)
def propagate(p, z, xs0, xs1, u, h, n_sub, out):
    """One point: ``out = [RK4(x*_k + z[:8]) - x*_{k+1}, z[8:]]``."""
    _propagate(p, z, xs0, xs1, u, h, n_sub, out, np.empty((6, 8)), p.copy())


@njit(cache=True)
def _propagate(p, z, xs0, xs1, u, h, n_sub, out, ws, pz):
    """:func:`propagate` with its work arrays given (``ws`` 6 x 8, ``pz`` a copy of ``p``), so a batch
    allocates them once. With friction-level states (each ``F_c``'s deviation from the model's, at ``p[24]``) or a
    payload state (``M_L``'s, at ``p[25]``) the point's own values, kept >= 0, replace the model's."""
    if p[24] >= 0.0 or p[25] >= 0.0:  # pz starts as a copy of p; only these entries differ per point
        if p[24] >= 0.0:
            i = int(p[24])
            pz[15] = max(p[15] + z[i], 0.0)
            pz[16] = max(p[16] + z[i + 1], 0.0)
        if p[25] >= 0.0:
            # every lumped inertia is linear in M_L (docs/model.md, Equations of motion; J_L is not estimated)
            dm = max(z[int(p[25])], -p[26])
            L, E = p[22], p[23]
            pz[0] = p[0] + dm * L * L
            pz[1] = p[1] + dm * L * L
            pz[2] = p[2] + dm * L * L
            pz[3] = p[3] + dm * E * L
            pz[4] = p[4] + dm * E * E / 4.0
    else:
        pz = p
    x, xt, k1, k2, k3, k4 = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]
    d = z[8:10]
    for i in range(8):
        x[i] = xs0[i] + z[i]
    if pz[21] == 1.0:
        for _ in range(n_sub):
            _rk4_karnopp(pz, x, u, d, h, xt, k1, k2, k3, k4)
    else:  # the sigmoid's RK4 written out: one shared body with a mode test per stage ran 1.8x slower (measured)
        for _ in range(n_sub):
            _deriv(pz, x, u, d, k1)
            for i in range(8):
                xt[i] = x[i] + 0.5 * h * k1[i]
            _deriv(pz, xt, u, d, k2)
            for i in range(8):
                xt[i] = x[i] + 0.5 * h * k2[i]
            _deriv(pz, xt, u, d, k3)
            for i in range(8):
                xt[i] = x[i] + h * k3[i]
            _deriv(pz, xt, u, d, k4)
            for i in range(8):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    for i in range(8):
        out[i] = x[i] - xs1[i]
    for i in range(8, z.shape[0]):
        out[i] = z[i]


@njit(cache=True)
def propagate_batch(p, Z, xs0, xs1, u, h, n_sub, out):
    """Every row of ``Z`` (the sigma points) at once."""
    ws = np.empty((6, 8))
    pz = p.copy()
    for r in range(Z.shape[0]):
        _propagate(p, Z[r], xs0, xs1, u, h, n_sub, out[r], ws, pz)
