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
from .switching import switching_set

__all__ = ["CompiledMpc", "patterns", "pattern_sets"]

MAX_PAT = 64  # MPC_MAX_PAT in mpc.h
_dp = ctypes.c_void_p


class MpcSetup(ctypes.Structure):
    _fields_ = [
        ("nx", ctypes.c_int),
        ("nu", ctypes.c_int),
        ("ny", ctypes.c_int),
        ("N", ctypes.c_int),
        ("n_samples", ctypes.c_long),
        ("velocity", ctypes.c_int),
        ("sharing", ctypes.c_int),
        ("full", ctypes.c_int),
        ("n_pat", ctypes.c_int),
        ("patterns", _dp),
        ("first_pattern", ctypes.c_int),
        ("n_seq", ctypes.c_int * MAX_PAT),
        ("sets", _dp * MAX_PAT),
        ("u_min", ctypes.c_double),
        ("u_max", ctypes.c_double),
        *[(name, _dp) for name in ("G", "SzQ", "H", "DRE", "Qbar", "R0", "Q0", "C", "lb", "ub", "u_star_stack")],
        ("x_star", _dp),
        ("u_star", _dp),
        ("quiet", _dp),
    ]


class MpcInfo(ctypes.Structure):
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


def patterns(sharing: bool) -> np.ndarray:
    """The service patterns of two motors: one amplifier serves motor 1 (``sigma = 1``, pattern 0) or motor 2
    (pattern 1); without sharing one pattern serves both."""
    return np.array([[1, 0], [0, 1]] if sharing else [[1, 1]], np.int8)


def pattern_sets(N: int, Ns: int, sharing: bool) -> list[np.ndarray]:
    """Per previous pattern, its switching set as pattern indices (``switching_set`` with ``sigma = 1 - p``)."""
    if not sharing:
        return [np.zeros((1, N), np.int32)]
    return [np.ascontiguousarray(1 - switching_set(N, Ns, last_sigma=1 - p), dtype=np.int32) for p in (0, 1)]


class CompiledMpc:
    """One C workspace running the MPC's samples.

    Parameters
    ----------
    data : MpcData
        The precomputed data (kept alive here).
    quiet : numpy.ndarray
        Per controller sample, whether it is a standstill sample (the feed-forward alone).
    """

    def __init__(self, data: MpcData, quiet: np.ndarray) -> None:
        self.lib = library()
        o, p = data.opts, data.params
        f64 = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        self.arrays = {
            "G": f64(data.G), "SzQ": f64(data.SzQ), "H": f64(data.H), "DRE": f64(data.DRE), "Qbar": f64(data.Qbar),
            "R0": f64(data.R0), "Q0": f64(data.Q0), "C": f64(data.C), "lb": f64(data.lb), "ub": f64(data.ub),
            "u_star_stack": f64(data.u_star_stack), "x_star": f64(data.x_star), "u_star": f64(data.u_star),
        }  # fmt: skip
        self.quiet = np.ascontiguousarray(quiet, dtype=np.uint8)
        self.patterns = patterns(o.sharing)
        self.sets = pattern_sets(o.N, o.Ns, o.sharing)
        n_samples = data.H.shape[0]
        s = MpcSetup()
        s.nx, s.nu, s.ny, s.N = data.C.shape[1], 2, data.C.shape[0], o.N
        s.n_samples = n_samples
        s.velocity, s.sharing = int(o.form == "velocity"), int(o.sharing)
        s.full = int(o.sharing and o.Ns == o.N)
        s.n_pat = len(self.patterns)
        s.patterns = self.patterns.ctypes.data
        s.first_pattern = 1 if o.sharing else 0  # sigma_{-1} = 0: the first sample may serve motor 1
        for i, st in enumerate(self.sets):
            s.n_seq[i] = len(st)
            s.sets[i] = st.ctypes.data
        s.u_min, s.u_max = float(p.u_m), float(p.u_M)
        for name, a in self.arrays.items():
            setattr(s, name, a.ctypes.data)
        s.quiet = self.quiet.ctypes.data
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
        self.n = 2 * o.N
        self.x = np.zeros(s.nx)
        self.u = np.zeros(2)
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
        """The last plan (input deviations over the horizon) and its sequence as ``sigma`` rows, or ``None``."""
        z, seq = np.zeros(self.n), np.zeros(self.setup.N, np.int32)
        if not self.lib.mpc_plan(self.work, z.ctypes.data, seq.ctypes.data):
            return None, None
        sigma = (1 - seq) if self.setup.sharing else np.ones_like(seq)
        return z, sigma.astype(np.int8)

    def last_instance(self) -> tuple[int, np.ndarray, float, int]:
        """The last QP solved: ``(k, f, const, last_sigma)``."""
        f, c, prev = np.zeros(self.n), ctypes.c_double(), ctypes.c_int()
        k = self.lib.mpc_last_instance(self.work, f.ctypes.data, ctypes.byref(c), ctypes.byref(prev))
        return int(k), f, float(c.value), (1 - prev.value) if self.setup.sharing else 0

    def inject_failures(self, n: int) -> None:
        """Make the next ``n`` solves fail as a crashed solver would (tests of the fallbacks)."""
        self.lib.mpc_inject_failures(self.work, int(n))

    @staticmethod
    def status(info: MpcInfo) -> SolverStatus:
        return SolverStatus(info.status)
