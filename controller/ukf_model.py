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

import ctypes

import numpy as np

from fmu_plant.model.scara import ScaraParams

from .clib import library

__all__ = ["UkfModel", "ScaraDyn", "process_model", "scara_dyn", "propagate", "propagate_batch", "NZ", "struct_records"]

NZ = 10  # 8 plant states and 2 disturbance torques; then, when estimated, the 2 friction levels and the payload

# UKF_FRICTION_* in csrc/ukf_model.h; karnopp_imm: the IMM of held and free modes (csrc/imm.h), Karnopp in each
FRICTION_MODES = {"sigmoid": 0, "karnopp": 1, "karnopp_imm": 1}

_d2 = ctypes.c_double * 2


class ScaraDyn(ctypes.Structure):
    """``ScaraDyn`` of ``fmu_plant/model/scara_dyn.h``: what the equations of motion read."""

    _fields_ = [
        *[(name, ctypes.c_double) for name in ("a1", "a2", "b", "s", "j")],
        *[(name, _d2) for name in ("n", "k", "d", "Jm", "bm", "K")],
    ]


class UkfModel(ctypes.Structure):
    """``UkfModel`` of ``csrc/ukf_model.h``: the process model's numbers, by name."""

    _fields_ = [
        ("dyn", ScaraDyn),
        ("F_c", _d2),
        ("v_s", ctypes.c_double),
        ("stiction_ratio", ctypes.c_double),
        ("L", ctypes.c_double),
        ("E", ctypes.c_double),
        ("M_L", ctypes.c_double),
        ("friction", ctypes.c_int),
        ("friction_index", ctypes.c_int),
        ("payload_index", ctypes.c_int),
        ("held", ctypes.c_int),
    ]

    def records(self) -> dict[str, np.ndarray]:
        """Every field as a named array (``dyn.n``: two values), as the exported controller's data file holds
        them (``csrc/ctrl.c`` reads them back by name)."""
        return struct_records(self)


def struct_records(obj: ctypes.Structure) -> dict[str, np.ndarray]:
    """Every field of a ctypes structure (nested ones by dotted name) as a named array."""
    out: dict[str, np.ndarray] = {}

    def walk(o, prefix):
        for name, ctype in o._fields_:
            v = getattr(o, name)
            if isinstance(v, ctypes.Structure):
                walk(v, f"{prefix}{name}.")
            elif ctype is ctypes.c_int:
                out[prefix + name] = np.array([v], np.int32)
            else:
                out[prefix + name] = np.array(list(v) if isinstance(v, ctypes.Array) else [v], float)

    walk(obj, "")
    return out


def scara_dyn(p: ScaraParams) -> ScaraDyn:
    """The equations' constants of a parameter set (the lumped inertias by the C, ``scara_dyn_inertia``)."""
    d = ScaraDyn()
    library().scara_dyn_inertia(
        p.L, p.E, p.m1, p.c1, p.J1, p.m_e, p.m2, p.c2, p.J2, p.m_w, p.m3, p.c3, p.J3, p.M_L, p.J_L, ctypes.byref(d)
    )
    d.n[:] = (p.n1, p.n2)
    d.k[:] = (p.k1, p.k2)
    d.d[:] = (p.d1, p.d2)
    d.Jm[:] = (p.Jm1, p.Jm2)
    d.bm[:] = (p.bm1, p.bm2)
    d.K[:] = (p.K1, p.K2)
    return d


def process_model(
    p: ScaraParams, friction: str = "sigmoid", friction_index: int = -1, payload_index: int = -1
) -> UkfModel:
    """The UKF's process model of a parameter set: its dynamics, the friction law (``sigmoid`` or ``karnopp``) and
    where the state holds the friction levels' and the payload's deviations from the model (-1: not estimated)."""
    if friction not in FRICTION_MODES:
        raise ValueError(f"friction: expected one of {tuple(FRICTION_MODES)}, got {friction!r}")
    m = UkfModel()
    m.dyn = scara_dyn(p)
    m.F_c[:] = (p.F_c1, p.F_c2)
    m.v_s, m.stiction_ratio, m.L, m.E, m.M_L = p.v_s, p.stiction_ratio, p.L, p.E, p.M_L
    m.friction, m.friction_index, m.payload_index = FRICTION_MODES[friction], int(friction_index), int(payload_index)
    return m


def propagate(model: UkfModel, z, xs0, xs1, u, h, n_sub, out) -> None:
    """One point: ``out = [RK4(x*_k + z[:8]) - x*_{k+1}, z[8:]]`` (``csrc/ukf_model.c``)."""
    c = _contiguous
    z, xs0, xs1, u = c(z), c(xs0), c(xs1), c(u)
    library().ukf_propagate(
        ctypes.byref(model), z.ctypes.data, z.shape[0], xs0.ctypes.data, xs1.ctypes.data, u.ctypes.data, float(h),
        int(n_sub), out.ctypes.data,
    )  # fmt: skip


def propagate_batch(model: UkfModel, Z, xs0, xs1, u, h, n_sub, out, kernel: str = "ukf_propagate_batch") -> None:
    """Every row of ``Z`` (the sigma points) at once, into the rows of ``out`` (C-contiguous); ``kernel``: the C
    function of the model's kind (the four-axis machine's: ``ukf4_propagate_batch``)."""
    c = _contiguous
    Z, xs0, xs1, u = c(Z), c(xs0), c(xs1), c(u)
    if not out.flags.c_contiguous or out.shape != Z.shape:
        raise ValueError("propagate_batch: out must be C-contiguous and shaped like Z")
    getattr(library(), kernel)(
        ctypes.byref(model), Z.ctypes.data, Z.shape[0], Z.shape[1], xs0.ctypes.data, xs1.ctypes.data, u.ctypes.data,
        float(h), int(n_sub), out.ctypes.data,
    )  # fmt: skip


def _contiguous(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)
