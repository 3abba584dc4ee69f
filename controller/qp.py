"""Exact small dense QPs for the single-amplifier MPC, in the controller's C library (``csrc/qp.c``).

For a fixed switching sequence the MIQP is a QP in the served inputs only,
with box bounds (docs/controllers.md, One amplifier)::

    min_z  z' H z + 2 g' z + c     s.t.  lb <= z <= ub

solved by a primal active-set method (finite, exact up to round-off). The
enumeration over a set of sequences prunes by the unconstrained optimum of
each candidate, a lower bound on its cost, so it stays exact; the full set
is searched by branch and bound (:meth:`ExactQp.solve_full`).

A sequence is a row of pattern indices of a :class:`~controller.topology.Topology` (its
:meth:`~controller.topology.Topology.switching_set`), one per step of the horizon; the C takes the
topology's service patterns, generic in motors and amplifiers. Status codes are those of
:class:`controller.status.SolverStatus`.
"""

from __future__ import annotations

import ctypes
import functools

import numpy as np

from .clib import library
from .topology import Topology

__all__ = ["ExactQp", "solve_sequences", "solve_full", "reduce_sequence", "tie_band", "set_tree_depth", "TIE_REL",
           "TIE_ABS", "TREE_MIN_ROWS"]  # fmt: skip

TIE_REL = 1e-9  # exact costs within this relative distance of the minimum are ties (QP_TIE_REL in qp.h)
TIE_ABS = 1e-300  # only so that a zero minimum still has a tie band
TREE_MIN_ROWS = 64  # a set S(N, Ns) of this many rows or more is searched by branch and bound (MPC_TREE_MIN_ROWS)


def set_tree_depth(topology: Topology, N: int, Ns: int) -> int:
    """The depth of the branch and bound that searches ``S(N, Ns)`` (``Ns``), or 0 where enumerating it is faster
    (a small set, ``Ns = 0``) or it is the full set (``Ns = N``, :meth:`ExactQp.solve_full`)."""
    if not topology.shares or Ns <= 0 or Ns >= N:
        return 0
    return Ns if topology.n_pat**Ns >= TREE_MIN_ROWS else 0


def tie_band(best: float) -> float:
    """Costs up to this value tie with the minimum ``best``; the lowest sequence index among them wins."""
    return best + TIE_REL * abs(best) + TIE_ABS


class QpResult(ctypes.Structure):
    _fields_ = [
        ("index", ctypes.c_long),
        ("cost", ctypes.c_double),
        ("n_qp", ctypes.c_int),
        ("n_nodes", ctypes.c_int),
        ("status", ctypes.c_int),
    ]


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


class ExactQp:
    """One workspace of the C solver for horizon ``N`` and a service topology.

    Parameters
    ----------
    N : int
        Horizon (steps); the input vector is ``K N`` long, step-major (``u~1 .. u~K`` per step).
    topology : Topology
        Who is served: a sequence's step serves the motors of its pattern; the others stay at ``zfix``.
    n_seq_max : int
        The largest set :meth:`solve_sequences` is given.
    full : bool
        Also allocate the branch and bound over all ``n_pat^N`` sequences (:meth:`solve_full`).
    set_depth : int
        Or the branch and bound over a set ``S(N, set_depth)`` (:meth:`solve_set`); 0: none.
    """

    def __init__(self, N: int, topology: Topology, n_seq_max: int = 1, full: bool = False, set_depth: int = 0) -> None:
        self.lib = library()
        self.N, self.topology, self.n_seq_max = N, topology, max(int(n_seq_max), 1)
        self.K = topology.K
        self.full = bool(full) and topology.shares
        self.depth = N if self.full else (int(set_depth) if topology.shares else 0)
        patterns = np.ascontiguousarray(topology.patterns)
        self._patterns = patterns
        n_pat = len(patterns)
        size = self.lib.qp_size(self.K, N, n_pat, self.n_seq_max, self.depth)
        if size == 0:
            raise ValueError(f"exact QP: dimensions out of range (N = {N}, {self.n_seq_max} sequences)")
        self._work = ctypes.create_string_buffer(size + 8)
        self.work = (ctypes.addressof(self._work) + 7) & ~7  # aligned for doubles
        if self.lib.qp_init(self.work, self.K, N, n_pat, _ptr(patterns), self.n_seq_max, self.depth) != 0:
            raise ValueError(f"exact QP: could not set up N = {N}")
        self.res = QpResult()
        self._res = ctypes.byref(self.res)
        self._seq_cache: dict[int, tuple[np.ndarray, np.ndarray, int]] = {}

    def patterns_ptr(self, seqs: np.ndarray) -> tuple[np.ndarray, int]:
        """``seqs`` as contiguous int32 pattern rows and the address of its data, cached per array."""
        hit = self._seq_cache.get(id(seqs))
        if hit is not None and hit[0] is seqs:
            return hit[1], hit[2]
        p = np.ascontiguousarray(seqs, dtype=np.int32)
        if len(p) > self.n_seq_max:
            raise ValueError(f"exact QP: {len(p)} sequences, set up for at most {self.n_seq_max}")
        if len(self._seq_cache) > 8:
            self._seq_cache.clear()
        self._seq_cache[id(seqs)] = (seqs, p, p.ctypes.data)
        return p, p.ctypes.data

    def solve_sequences(self, H, f, const, lb, ub, zfix, seqs, z_out) -> tuple[int, float, int, int]:
        """Exact minimum over the rows of ``seqs``: ``(row, cost, n_qp, status)``; the plan in ``z_out``."""
        p = self.patterns_ptr(seqs)[0]
        H, f, lb, ub, zfix = _f64(H), _f64(f), _f64(lb), _f64(ub), _f64(zfix)
        self.lib.qp_solve_sequences(
            self.work, _ptr(H), _ptr(f), float(const), _ptr(lb), _ptr(ub), _ptr(zfix), _ptr(p), len(p), _ptr(z_out),
            self._res,
        )  # fmt: skip
        r = self.res
        return int(r.index), float(r.cost), int(r.n_qp), int(r.status)

    def solve_full(self, H, f, const, lb, ub, zfix, hint_row, z_out) -> tuple[int, float, int, int, int]:
        """Exact minimum over all ``n_pat^N`` sequences: ``(row, cost, n_qp, n_nodes, status)``.

        ``row`` is the optimum's row in ``topology.switching_set(N, N)`` (its pattern number); ``hint_row`` a
        row solved first (the previous plan shifted), or -1.
        """
        if not self.full:
            raise ValueError("exact QP: set up without the full set (full=False)")
        H, f, lb, ub, zfix = _f64(H), _f64(f), _f64(lb), _f64(ub), _f64(zfix)
        self.lib.qp_solve_full(
            self.work, _ptr(H), _ptr(f), float(const), _ptr(lb), _ptr(ub), _ptr(zfix), int(hint_row), _ptr(z_out),
            self._res,
        )  # fmt: skip
        r = self.res
        return int(r.index), float(r.cost), int(r.n_qp), int(r.n_nodes), int(r.status)

    def solve_set(self, H, f, const, lb, ub, zfix, seqs, hint_row, z_out) -> tuple[int, float, int, int, int]:
        """:meth:`solve_sequences` over ``S(N, set_depth)`` by branch and bound: the same row, cost and plan, bit
        for bit, with fewer QPs on a large set: ``(row, cost, n_qp, n_nodes, status)``; ``hint_row`` a row solved
        first, or -1."""
        if self.depth < 1 or self.full:
            raise ValueError("exact QP: set up without a set's branch and bound (set_depth=0)")
        p = self.patterns_ptr(seqs)[0]
        rows = self.topology.n_pat**self.depth
        if len(p) != rows:
            raise ValueError(f"exact QP: {len(p)} sequences, not the {rows} of S(N, {self.depth})")
        H, f, lb, ub, zfix = _f64(H), _f64(f), _f64(lb), _f64(ub), _f64(zfix)
        self.lib.qp_solve_set(
            self.work, _ptr(H), _ptr(f), float(const), _ptr(lb), _ptr(ub), _ptr(zfix), _ptr(p), len(p),
            int(hint_row), _ptr(z_out), self._res,
        )  # fmt: skip
        r = self.res
        return int(r.index), float(r.cost), int(r.n_qp), int(r.n_nodes), int(r.status)

    def reduce(self, H, f, const, zfix, seq) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """The reduced problem of one sequence: ``(Ha, ga, served indices, constant)``."""
        n = self.K * self.N
        Ha, ga, idx = np.empty(n * n), np.empty(n), np.empty(n, np.int32)
        na = ctypes.c_int()
        p = self.patterns_ptr(np.asarray(seq).reshape(1, -1))[0]
        H, f, zfix = _f64(H), _f64(f), _f64(zfix)
        cs = self.lib.qp_reduce(
            self.work, _ptr(H), _ptr(f), float(const), _ptr(zfix), _ptr(p), _ptr(Ha), _ptr(ga), _ptr(idx),
            ctypes.byref(na),
        )  # fmt: skip
        m = na.value
        return Ha[: m * m].reshape(m, m).copy(), ga[:m].copy(), idx[:m].astype(np.int64), float(cs)


@functools.lru_cache(maxsize=16)
def _solver(N: int, topology: Topology, n_seq_max: int, full: bool) -> ExactQp:
    return ExactQp(N, topology, n_seq_max, full)


def _pow2(n: int) -> int:
    return 1 << max(n - 1, 0).bit_length()


def solve_sequences(H, f, const, lb, ub, zfix, seqs, topology, z_out) -> tuple[int, float, int, int]:
    """:meth:`ExactQp.solve_sequences` on a shared workspace (for tests and reference paths, not a loop)."""
    seqs = np.asarray(seqs)
    return _solver(seqs.shape[1], topology, _pow2(len(seqs)), False).solve_sequences(
        H, f, const, lb, ub, zfix, seqs, z_out
    )


def solve_full(H, f, const, lb, ub, zfix, N, topology, hint_row, z_out) -> tuple[int, float, int, int, int]:
    """:meth:`ExactQp.solve_full` on a shared workspace."""
    return _solver(int(N), topology, 1, True).solve_full(H, f, const, lb, ub, zfix, hint_row, z_out)


def reduce_sequence(H, f, const, zfix, seq, topology) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """:meth:`ExactQp.reduce` on a shared workspace."""
    return _solver(len(seq), topology, 1, False).reduce(H, f, const, zfix, seq)
