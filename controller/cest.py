"""The UKF's controller sample in the controller's C library (``csrc/est.c``): predict with the command applied,
correct with the encoders, once per controller sample or at every latched encoder sample. The exported
controller FMU runs the same C.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .clib import library

__all__ = ["CompiledEstimator"]

_dp = ctypes.c_void_p
MAX_LATCH = 64  # EST_MAX_LATCH in est.c: encoder samples per controller sample


class EstSetup(ctypes.Structure):
    """``EstSetup`` of ``csrc/est.h``."""

    _fields_ = [
        ("nz", ctypes.c_int),
        ("Wm", _dp),
        ("Wc", _dp),
        ("scale", ctypes.c_double),
        ("Q", _dp),
        ("Q_fine", _dp),
        ("R", _dp),
        ("P0", _dp),
        ("model", _dp),
        ("n_ref", ctypes.c_long),
        ("x_star", _dp),
        ("theta_m", _dp),
        ("n_fine", ctypes.c_long),
        ("x_star_fine", _dp),
        ("theta_m_fine", _dp),
        ("n_sub", ctypes.c_int),
        ("Ts", ctypes.c_double),
        ("dt_fine", ctypes.c_double),
        ("encoder_rate", ctypes.c_int),
        ("interval", ctypes.c_int),
        ("q", ctypes.c_double),
        ("nx", ctypes.c_int),
        ("nm", ctypes.c_int),
        ("q_motor", _dp),
        ("model4", _dp),
        ("imm", ctypes.c_int),
        ("imm_stick", ctypes.c_double),
        ("imm_release", ctypes.c_double),
    ]


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


class CompiledEstimator:
    """One C workspace of the estimator; ``x`` and ``P`` are the filter's, read and written in place."""

    def __init__(self, *, Wm, Wc, scale, Q, Q_fine, R, P0, p, ref, ref_fine, n_sub, encoder_rate, interval, q,
                 imm=None):  # fmt: skip
        from .ukf_model4 import Ukf4Model

        self.lib = library()
        self.model = p  # the process model (UkfModel, or the four-axis Ukf4Model), kept alive with the workspace
        four = isinstance(p, Ukf4Model)
        self.arrays = {"Wm": _f64(Wm), "Wc": _f64(Wc), "Q": _f64(Q), "R": _f64(R), "P0": _f64(P0)}
        self.arrays["x_star"], self.arrays["theta_m"] = _f64(ref.x_star), _f64(ref.theta_m)
        s = EstSetup()
        s.nz = len(self.arrays["Wm"]) // 2
        s.scale = float(scale)
        s.n_ref = len(ref.x_star)
        s.n_sub, s.Ts = int(n_sub), float(ref.dt)
        K = 4 if four else 2
        if four:  # the four-axis machine: 16 states, four encoders each with its resolution
            self.arrays["q_motor"] = _f64(q)
            s.nx, s.nm, q = 16, 4, float(np.min(q))
        s.encoder_rate, s.interval, s.q = int(bool(encoder_rate)), int(bool(interval)), float(q)
        if encoder_rate:
            self.arrays["Q_fine"] = _f64(Q_fine)
            self.arrays["x_star_fine"], self.arrays["theta_m_fine"] = _f64(ref_fine.x_star), _f64(ref_fine.theta_m)
            s.n_fine, s.dt_fine = len(ref_fine.x_star), float(ref_fine.dt)
        if imm is not None:  # the IMM over the motors' held and free modes (csrc/imm.h): (p_stick, p_release)
            s.imm, s.imm_stick, s.imm_release = 1, float(imm[0]), float(imm[1])
        for name, a in self.arrays.items():
            setattr(s, name, a.ctypes.data)
        if four:
            s.model4 = ctypes.addressof(self.model)
        else:
            s.model = ctypes.addressof(self.model)
        self.setup = s
        size = self.lib.est_size(ctypes.byref(s))
        if size == 0:
            raise ValueError(f"UKF: the C library refused the setup (state dimension {s.nz})")
        self._work = ctypes.create_string_buffer(size + 8)
        self.work = (ctypes.addressof(self._work) + 7) & ~7
        if self.lib.est_init(self.work, ctypes.byref(s)) != 0:
            raise ValueError("UKF: the C library refused the setup")
        n = s.nz
        self._x = np.ctypeslib.as_array((ctypes.c_double * n).from_address(self.lib.est_x(self.work)))
        self._P = np.ctypeslib.as_array((ctypes.c_double * (n * n)).from_address(self.lib.est_P(self.work)))
        self._P = self._P.reshape(n, n)
        self.mode_p = None  # the IMM's mode probabilities, read in place
        if s.imm:
            addr = self.lib.est_mode_p(self.work)
            self.mode_p = np.ctypeslib.as_array((ctypes.c_double * 4).from_address(addr))
        self.xhat = np.zeros(4 * K)
        self.y, self.u = np.zeros(K), np.zeros(K)
        self.ys = np.zeros((MAX_LATCH, 2))  # the latched samples, copied in: no address lookup per sample
        self._ptr = {k: getattr(self, k).ctypes.data for k in ("xhat", "y", "u", "ys")}

    @property
    def x(self) -> np.ndarray:
        return self._x

    @x.setter
    def x(self, v) -> None:
        self._x[:] = v

    @property
    def P(self) -> np.ndarray:
        return self._P

    @P.setter
    def P(self, v) -> None:
        self._P[:] = v

    def reset(self) -> None:
        self.lib.est_reset(self.work)

    def update(self, j: int, y, u_prev, ys=None, tick0: int = 0) -> np.ndarray:
        """The estimate of the plant state at sample ``j`` (a new array)."""
        self.y[:] = y
        self.u[:] = u_prev
        yp, n = None, 0
        if ys is not None:
            n = len(ys)
            if n > MAX_LATCH:
                raise ValueError(f"UKF: {n} encoder samples in one controller sample, at most {MAX_LATCH}")
            self.ys[:n] = ys
            yp = self._ptr["ys"]
        st = self.lib.est_update(self.work, j, self._ptr["y"], self._ptr["u"], yp, n, int(tick0), self._ptr["xhat"])
        if st != 0:
            raise np.linalg.LinAlgError("UKF: the covariance is not positive definite")
        return self.xhat.copy()
