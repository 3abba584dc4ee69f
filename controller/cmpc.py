"""The MPC sample in the controller's C library (``csrc/mpc.c``), set up from :class:`~controller.mpc_data.MpcData`.

What a sample does (``backend: fast``): the velocity-form features, the QP's
linear term, the exact MIQP, the first input with the unserved motor at
exactly 0 V, the fallbacks and the standstill feed-forward, all in one C call
on arrays handed over once. The exported controller FMU runs the same C.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .clib import library
from .mpc_data import MpcData
from .status import SolverStatus
from .topology import CTopology

__all__ = ["CompiledMpc"]

_dp = ctypes.c_void_p


class MpcSetup(ctypes.Structure):
    """``MpcSetup`` of ``csrc/mpc.h``."""

    _fields_ = [
        ("nx", ctypes.c_int),
        ("nu", ctypes.c_int),
        ("ny", ctypes.c_int),
        ("N", ctypes.c_int),
        ("Ns", ctypes.c_int),
        ("n_samples", ctypes.c_long),
        ("velocity", ctypes.c_int),
        ("full", ctypes.c_int),
        ("first_pattern", ctypes.c_int),
        ("topo", CTopology),
        ("u_min", ctypes.c_double),
        ("u_max", ctypes.c_double),
        *[(name, _dp) for name in ("G", "SzQ", "H", "DRE", "Qbar", "R0", "Q0", "C", "lb", "ub", "u_star_stack")],
        ("x_star", _dp),
        ("u_star", _dp),
        ("quiet", _dp),
        ("dither", _dp),
        ("still", _dp),
    ]


class MpcInfo(ctypes.Structure):
    """``MpcInfo`` of ``csrc/mpc.h``."""

    _fields_ = [
        ("cost", ctypes.c_double),
        ("status", ctypes.c_int),
        ("solver_status", ctypes.c_int),
        ("n_qp", ctypes.c_int),
        ("n_nodes", ctypes.c_int),
        ("seq_index", ctypes.c_long),
        ("pattern", ctypes.c_int),
        ("quiet", ctypes.c_int),
    ]


class CompiledMpc:
    """One C workspace running the MPC's samples.

    Parameters
    ----------
    data : MpcData
        The precomputed data (kept alive here).
    quiet : numpy.ndarray
        Per controller sample, whether it is a standstill sample (the feed-forward alone).
    still : numpy.ndarray, optional
        Per controller sample, whether the reference is still over the horizon: where the options'
        ``dither_V`` acts (needed with it).
    """

    def __init__(self, data: MpcData, quiet: np.ndarray, still: np.ndarray | None = None) -> None:
        self.lib = library()
        o, p = data.opts, data.params
        f64 = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        self.arrays = {
            "G": f64(data.G), "SzQ": f64(data.SzQ), "H": f64(data.H), "DRE": f64(data.DRE), "Qbar": f64(data.Qbar),
            "R0": f64(data.R0), "Q0": f64(data.Q0), "C": f64(data.C), "lb": f64(data.lb), "ub": f64(data.ub),
            "u_star_stack": f64(data.u_star_stack), "x_star": f64(data.x_star), "u_star": f64(data.u_star),
        }  # fmt: skip
        self.quiet = np.ascontiguousarray(quiet, dtype=np.uint8)
        self.dither = self.still = None
        if o.dither_V is not None:
            if still is None:
                raise ValueError("MPC: the dither needs the samples where the reference is still")
            self.dither = np.ascontiguousarray(o.dither_V, dtype=np.float64)
            self.still = np.ascontiguousarray(still, dtype=np.uint8)
        self.topology = t = o.topology
        n_samples = data.H.shape[0]
        s = MpcSetup()
        s.nx, s.nu, s.ny, s.N, s.Ns = data.C.shape[1], t.K, data.C.shape[0], o.N, o.Ns
        s.n_samples = n_samples
        s.velocity = int(o.form == "velocity")
        s.full = int(o.full)
        s.first_pattern = t.first_pattern  # so that the first sample with Ns = 0 serves every first motor
        s.topo = t.to_c()
        s.u_min, s.u_max = float(p.u_m), float(p.u_M)
        for name, a in self.arrays.items():
            setattr(s, name, a.ctypes.data)
        s.quiet = self.quiet.ctypes.data
        if self.dither is not None:
            s.dither, s.still = self.dither.ctypes.data, self.still.ctypes.data
        if len(self.arrays["x_star"]) < n_samples or len(self.arrays["u_star"]) < n_samples:
            raise ValueError("MPC: the reference is shorter than the run")
        self.setup = s
        size = self.lib.mpc_size(ctypes.byref(s))
        if size == 0:
            raise ValueError(f"MPC: dimensions out of range for the C library (N = {o.N}, Ns = {o.Ns})")
        self._work = ctypes.create_string_buffer(size + 8)
        self.work = (ctypes.addressof(self._work) + 7) & ~7
        if self.lib.mpc_init(self.work, ctypes.byref(s)) != 0:
            raise ValueError("MPC: the C library refused the setup")
        self.n = t.K * o.N
        self.x = np.zeros(s.nx)
        self.u = np.zeros(t.K)
        self._x, self._u = self.x.ctypes.data, self.u.ctypes.data
        self.info = MpcInfo()
        self._info = ctypes.byref(self.info)
        self._step = self.lib.mpc_step

    def reset(self) -> None:
        self.lib.mpc_reset(self.work)

    def step(self, j: int, xhat: np.ndarray) -> tuple[np.ndarray, MpcInfo]:
        """The commands of sample ``j`` for the estimate ``xhat`` (a new array) and the sample's statistics."""
        self.x[:] = xhat
        self._step(self.work, j, self._x, self._u, self._info)
        return self.u.copy(), self.info

    def plan(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The last plan (input deviations over the horizon) and its sequence of patterns, or ``None``."""
        z, seq = np.zeros(self.n), np.zeros(self.setup.N, np.int32)
        if not self.lib.mpc_plan(self.work, z.ctypes.data, seq.ctypes.data):
            return None, None
        return z, seq

    def last_instance(self) -> tuple[int, np.ndarray, float, int]:
        """The last QP solved: ``(k, f, const, last_pattern)`` (the pattern its switching set followed)."""
        f, c, prev = np.zeros(self.n), ctypes.c_double(), ctypes.c_int()
        k = self.lib.mpc_last_instance(self.work, f.ctypes.data, ctypes.byref(c), ctypes.byref(prev))
        return int(k), f, float(c.value), int(prev.value)

    def inject_failures(self, n: int) -> None:
        """Make the next ``n`` solves fail as a crashed solver would (tests of the fallbacks)."""
        self.lib.mpc_inject_failures(self.work, int(n))

    @staticmethod
    def status(info: MpcInfo) -> SolverStatus:
        return SolverStatus(info.status)
