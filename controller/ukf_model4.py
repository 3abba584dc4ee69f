"""The UKF's process model on the four-axis machine, in the controller's C library (``csrc/ukf_model4.c``): its
16 states plus the four motors' disturbance torques (and, when estimated, the payload's deviation), smooth friction
on the motors and the carriage.

As :mod:`controller.ukf_model` for the two-axis arm: states are deviations from the reference, propagated by RK4
on ``x*_k + z`` with the input held, and ``x*_{k+1}`` subtracted; one call propagates every sigma point.
"""

from __future__ import annotations

import ctypes

import numpy as np

from fmu_plant.model.scara4 import Scara4Params

from .model4 import Scara4Dyn, scara4_dyn

__all__ = ["Ukf4Model", "process_model4", "propagate4_batch", "NZ4"]

NZ4 = 20  # 16 plant states and 4 disturbance torques


class Ukf4Model(ctypes.Structure):
    """``Ukf4Model`` of ``csrc/ukf_model4.h``."""

    _fields_ = [
        ("dyn", Scara4Dyn),
        ("F_c", ctypes.c_double * 4),
        ("F_cz", ctypes.c_double),
        ("eta_s", ctypes.c_double),
        ("v_s", ctypes.c_double),
        ("stiction_ratio", ctypes.c_double),
        ("karnopp", ctypes.c_double),
        ("L", ctypes.c_double),
        ("E", ctypes.c_double),
        ("M_L", ctypes.c_double),
        ("payload_index", ctypes.c_int),
    ]

    def records(self) -> dict[str, np.ndarray]:
        """Every field as a named array, as the exported controller's data file holds them (``csrc/ctrl.c``)."""
        from .ukf_model import struct_records

        return struct_records(self)


def process_model4(p: Scara4Params, friction: str = "sigmoid", payload_index: int = -1) -> Ukf4Model:
    """The process model of a parameter set: the nominal model's friction levels, as a sigmoid of scale ``v_s``
    or as the plant's stick-slip (``friction``: ``sigmoid`` or ``karnopp``); ``payload_index``: where the state
    holds the payload's deviation from ``p.M_L`` (-1: not estimated)."""
    if friction not in ("sigmoid", "karnopp"):
        raise ValueError(f"friction: expected sigmoid or karnopp (the others: two-axis only), got {friction!r}")
    m = Ukf4Model()
    m.dyn = scara4_dyn(p)
    m.F_c[:] = (p.F_c1, p.F_c2, p.F_c3, p.F_c4)
    m.F_cz, m.eta_s, m.v_s, m.stiction_ratio = p.F_cz, p.eta_s, p.v_s, p.stiction_ratio
    m.karnopp = 1.0 if friction == "karnopp" else 0.0
    m.L, m.E, m.M_L, m.payload_index = p.L, p.E, p.M_L, int(payload_index)
    return m


def propagate4_batch(model: Ukf4Model, Z, xs0, xs1, u, h, n_sub, out) -> None:
    """Every row of ``Z`` (the sigma points) at once, into the rows of ``out`` (C-contiguous)."""
    from .ukf_model import propagate_batch

    propagate_batch(model, Z, xs0, xs1, u, h, n_sub, out, kernel="ukf4_propagate_batch")
