"""MPC backends. Each solves the same problem and returns a :class:`Solution`.

- ``fast``: the C library's exact enumeration over ``S`` with pruning, or branch and bound (:mod:`controller.qp`);
- ``cvxpy_enum``: one CVXPY QP per sequence of ``S`` (the reference);
- ``cvxpy``: one Boolean MIQP through CVXPY (``solver``: SCIP, GUROBI or
  CPLEX), scaled per instance, its service pattern per step confirmed by
  re-solving that sequence's QP exactly (:mod:`controller.miqp`).

All give the same optimum; ties (exact costs within ``TIE_REL`` of the
minimum) go to the first sequence of ``S`` in its fixed order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mpc_data import MpcData
from .qp import ExactQp, reduce_sequence, set_tree_depth, tie_band
from .status import SolverStatus

__all__ = ["Solution", "FastBackend", "CvxpyEnumBackend", "CvxpyMiqpBackend", "make_backend"]


@dataclass
class Solution:
    z: np.ndarray  # (K N,) input deviations u~ over the horizon
    seq_index: int  # row of S; -1 when the solver did not return one
    cost: float
    n_qp: int
    status: SolverStatus


def shifted_hint(topology, last_row: int, depth: int) -> int:
    """The previous optimum ``last_row`` shifted by one sample, as a row of the tree of ``depth`` free steps: its
    steps after the first, then the successor of its last (-1 before the first optimum)."""
    if last_row < 0:
        return -1
    t = topology
    return (last_row % t.n_pat ** (depth - 1)) * t.n_pat + t.successor(last_row % t.n_pat)


class FastBackend:
    """Exact solves in the controller's C library: enumeration with pruning over ``S``, or, for the
    full set (``Ns = N``), branch and bound warm-started from the previous plan shifted."""

    def __init__(self, data: MpcData) -> None:
        self.data = data
        opts = data.opts
        t = self.topology = opts.topology
        self.n = t.K * data.N
        self.z = np.zeros(self.n)
        self.full = opts.full
        self.set_depth = 0 if self.full else set_tree_depth(t, data.N, opts.Ns)
        self.qp = ExactQp(data.N, t, 1 if self.full else t.n_pat**opts.Ns, self.full, self.set_depth)
        self.last_row = -1
        self.n_nodes = 0
        self._ptrs = None

    def solve(self, k, f, const, c, u_prev, seqs, last_pattern) -> Solution:
        d, qp, lib = self.data, self.qp, self.qp.lib
        # the arrays' addresses once, the instance's by offset: numpy's .ctypes costs microseconds a call
        if self._ptrs is None:
            zfix = -d.u_star_stack  # the unserved inputs' deviations: 0 V in total
            self._arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (d.H, d.lb, d.ub, zfix)]
            self._f = np.zeros(self.n)
            self._ptrs = [a.ctypes.data for a in (*self._arrays, self._f, self.z)]
        H, lb, ub, zf, fp, zo = self._ptrs
        n = self.n
        self._f[:] = f
        Hk, lbk, ubk, zp = H + 8 * n * n * k, lb + 8 * n * k, ub + 8 * n * k, zf + 8 * n * k
        r = qp.res
        if self.full:
            hint = shifted_hint(self.topology, self.last_row, d.N)
            lib.qp_solve_full(qp.work, Hk, fp, float(const), lbk, ubk, zp, hint, zo, qp._res)
            self.n_nodes = int(r.n_nodes)
            if r.status != 0 or r.index < 0:
                return Solution(self.z.copy(), -1, np.inf, int(r.n_qp), SolverStatus.FAILED)
            self.last_row = int(r.index)
            return Solution(self.z.copy(), int(r.index), float(r.cost), int(r.n_qp), SolverStatus.OPTIMAL)
        p, pp = qp.patterns_ptr(seqs)
        if self.set_depth:
            hint = shifted_hint(self.topology, self.last_row, self.set_depth)
            lib.qp_solve_set(qp.work, Hk, fp, float(const), lbk, ubk, zp, pp, len(p), hint, zo, qp._res)
            self.n_nodes = int(r.n_nodes)
            if r.status == 0 and r.index >= 0:
                self.last_row = int(r.index)
        else:
            lib.qp_solve_sequences(qp.work, Hk, fp, float(const), lbk, ubk, zp, pp, len(p), zo, qp._res)
        status = SolverStatus.OPTIMAL if r.status == 0 and r.index >= 0 else SolverStatus.FAILED
        return Solution(self.z.copy(), int(r.index), float(r.cost), int(r.n_qp), status)


def _reduce(d: MpcData, k: int, f: np.ndarray, const: float, seq: np.ndarray):
    zfix = -d.u_star_stack[k]
    Ha, ga, ia, cs = reduce_sequence(d.H[k], f, const, zfix, seq, d.opts.topology)
    return Ha, ga, ia, cs, zfix


def _solver_kwargs(name: str) -> dict:
    """QP tolerances tight enough that the CVXPY enumeration is exact at our cost scale (the QP is scaled to O(1))."""
    if name == "OSQP":  # only with polishing and tight tolerances (docs/controllers.md, Backends)
        import osqp

        polish = "polishing" if int(osqp.__version__.split(".")[0]) >= 1 else "polish"  # renamed in OSQP 1.0
        return {polish: True, "eps_abs": 1e-12, "eps_rel": 1e-12, "max_iter": 200000}
    if name == "CLARABEL":
        return {"tol_gap_abs": 1e-14, "tol_gap_rel": 1e-14, "tol_feas": 1e-12}
    return {}


class CvxpyEnumBackend:
    """One CVXPY QP per sequence (DPP: built once, parameters updated per solve).

    The QP is scaled so its optimal value is O(1): the solvers' absolute
    tolerances then mean the same thing at every sample.
    """

    def __init__(self, data: MpcData, solver: str | None = None) -> None:
        import cvxpy as cp

        self.data = data
        self.solver = (solver or "CLARABEL").upper()
        if self.solver not in cp.installed_solvers():
            raise ValueError(
                f"QP solver {self.solver} is not installed; installed: {', '.join(cp.installed_solvers())}"
            )
        na = data.N * data.opts.topology.n_amp  # one served input per amplifier and step
        self.z = cp.Variable(na)
        self.F = cp.Parameter((na, na))
        self.h = cp.Parameter(na)
        self.lb = cp.Parameter(na)
        self.ub = cp.Parameter(na)
        self.prob = cp.Problem(
            cp.Minimize(cp.sum_squares(self.F @ self.z + self.h)), [self.z >= self.lb, self.z <= self.ub]
        )
        self.kwargs = _solver_kwargs(self.solver)

    def solve_one(self, k, f, const, seq):
        """``(z_full, cost)`` of one sequence, or ``(None, inf)`` if the solver failed."""
        d = self.data
        Ha, ga, ia, cs, zfix = _reduce(d, k, f, const, seq)
        scale = float(np.abs(np.diag(Ha)).max())
        L = np.linalg.cholesky(Ha / scale)
        # z' Ha z + 2 ga' z = scale (||L' z + L^-1 ga / scale||^2 - ||L^-1 ga / scale||^2)
        hv = np.linalg.solve(L, ga / scale)
        self.F.value, self.h.value = L.T, hv
        self.lb.value, self.ub.value = d.lb[k][ia], d.ub[k][ia]
        try:
            self.prob.solve(solver=self.solver, warm_start=False, **self.kwargs)
        except Exception:
            return None, np.inf
        if self.prob.status not in ("optimal", "optimal_inaccurate") or self.z.value is None:
            return None, np.inf
        za = np.clip(self.z.value, self.lb.value, self.ub.value)
        cost = float(za @ Ha @ za + 2 * ga @ za + cs)
        z = zfix.copy()
        z[ia] = za
        return z, cost

    def solve(self, k, f, const, c, u_prev, seqs, last_pattern) -> Solution:
        plans = [self.solve_one(k, f, const, seq) for seq in seqs]
        costs = np.array([cost for _, cost in plans])
        if not np.isfinite(costs).any():
            n = self.data.opts.topology.K * self.data.N
            return Solution(np.zeros(n), -1, np.inf, len(seqs), SolverStatus.FAILED)
        s = int(np.flatnonzero(costs <= tie_band(costs.min()))[0])
        return Solution(plans[s][0], s, float(costs[s]), len(seqs), SolverStatus.OPTIMAL)


class CvxpyMiqpBackend:
    """Problem (28) as one Boolean MIQP through CVXPY, scaled per instance (:mod:`controller.miqp`).

    ``solver``: SCIP (open, the default), GUROBI or CPLEX. The returned sequence of
    patterns is confirmed by re-solving its QP exactly, so every unserved input is
    exactly 0 V; ties follow the enumeration's rule.
    """

    def __init__(self, data: MpcData, solver: str | None = None) -> None:
        from .miqp import MiqpFormulation

        self.data = data
        opts = data.opts
        self.solver = (solver or "SCIP").upper()
        self.miqp = MiqpFormulation(opts.N, opts.Ns, opts.topology, self.solver)
        self.z = np.zeros(opts.topology.K * opts.N)

    def solve(self, k, f, const, c, u_prev, seqs, last_pattern) -> Solution:
        d = self.data
        row, cost, n_qp, status = self.miqp.solve(
            d.H[k], f, const, d.lb[k], d.ub[k], -d.u_star_stack[k], seqs, last_pattern, self.z
        )
        return Solution(self.z.copy(), row, cost, n_qp, status)


def make_backend(data: MpcData):
    name = data.opts.backend
    if name == "fast":
        return FastBackend(data)
    if name == "cvxpy_enum":
        return CvxpyEnumBackend(data, data.opts.solver)
    if name == "cvxpy":
        return CvxpyMiqpBackend(data, data.opts.solver)
    raise ValueError(f"unknown MPC backend {name!r}")
