"""The UKF's process model, in the controller's C library (``csrc/ukf_model.c``): 8 plant states plus 2 motor
disturbance torques.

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

from .clib import library
from .model import ScaraParams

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


def propagate(p, z, xs0, xs1, u, h, n_sub, out) -> None:
    """One point: ``out = [RK4(x*_k + z[:8]) - x*_{k+1}, z[8:]]`` (``csrc/ukf_model.c``)."""
    c = _contiguous
    p, z, xs0, xs1, u = c(p), c(z), c(xs0), c(xs1), c(u)
    library().ukf_propagate(
        p.ctypes.data, z.ctypes.data, z.shape[0], xs0.ctypes.data, xs1.ctypes.data, u.ctypes.data, float(h),
        int(n_sub), out.ctypes.data,
    )  # fmt: skip


def propagate_batch(p, Z, xs0, xs1, u, h, n_sub, out) -> None:
    """Every row of ``Z`` (the sigma points) at once, into the rows of ``out`` (C-contiguous)."""
    c = _contiguous
    p, Z, xs0, xs1, u = c(p), c(Z), c(xs0), c(xs1), c(u)
    if not out.flags.c_contiguous or out.shape != Z.shape:
        raise ValueError("propagate_batch: out must be C-contiguous and shaped like Z")
    library().ukf_propagate_batch(
        p.ctypes.data, Z.ctypes.data, Z.shape[0], Z.shape[1], xs0.ctypes.data, xs1.ctypes.data, u.ctypes.data,
        float(h), int(n_sub), out.ctypes.data,
    )  # fmt: skip


def _contiguous(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)
