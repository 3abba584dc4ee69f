"""MPC backends. Each solves the same problem and returns a :class:`Solution`.

- ``fast``: compiled exact enumeration over ``S`` with pruning (:mod:`controller.qp`);
- ``cvxpy_enum``: one CVXPY QP per sequence of ``S`` (the reference);
- ``cvxpy``: one Boolean MIQP through CVXPY (``solver``: GUROBI or SCIP),
  its ``sigma`` confirmed by re-solving that sequence's QP exactly.

All give the same optimum; ties (within ``TIE_ABS``) go to the first
sequence of ``S`` in its fixed order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mpc_data import MpcData
from .qp import TIE_ABS, reduce_sequence, solve_sequences
from .qp_bb import solve_full_bb
from .status import SolverStatus

__all__ = ["Solution", "FastBackend", "CvxpyEnumBackend", "CvxpyMiqpBackend", "make_backend"]


@dataclass
class Solution:
    z: np.ndarray  # (2N,) input deviations u~ over the horizon
    seq_index: int  # row of S; -1 when the solver did not return one
    cost: float
    n_qp: int
    status: SolverStatus


class FastBackend:
    """Compiled exact solves (numba): enumeration with pruning over ``S``, or, for the
    full set (``Ns = N``), branch and bound warm-started from the previous plan shifted."""

    def __init__(self, data: MpcData) -> None:
        self.data = data
        self.z = np.zeros(2 * data.N)
        self.full = data.opts.sharing and data.opts.Ns == data.opts.N
        self.last_code = -1
        self.n_nodes = 0

    def solve(self, k, f, const, c, u_prev, seqs, last_sigma) -> Solution:
        d = self.data
        zfix = -d.u_star_stack[k]
        if self.full and len(seqs) == 2**d.N:
            N = d.N
            hint = -1
            if self.last_code >= 0:  # previous plan shifted: drop sigma_k, alternate at the end
                hint = ((self.last_code << 1) & (2**N - 1)) | (1 - (self.last_code & 1))
            code, cost, n_qp, n_nodes, st = solve_full_bb(d.H[k], f, const, d.lb[k], d.ub[k], zfix, N, hint, self.z)
            self.n_nodes = int(n_nodes)
            if st != 0 or code < 0:
                return Solution(self.z.copy(), -1, np.inf, int(n_qp), SolverStatus.FAILED)
            self.last_code = int(code)
            return Solution(self.z.copy(), 2**N - 1 - int(code), float(cost), int(n_qp), SolverStatus.OPTIMAL)
        idx, cost, n_qp, st = solve_sequences(d.H[k], f, const, d.lb[k], d.ub[k], zfix, seqs, d.opts.sharing, self.z)
        status = SolverStatus.OPTIMAL if st == 0 and idx >= 0 else SolverStatus.FAILED
        return Solution(self.z.copy(), int(idx), float(cost), int(n_qp), status)


def _reduce(d: MpcData, k: int, f: np.ndarray, const: float, seq: np.ndarray):
    n = 2 * d.N
    Ha, ga = np.empty((n, n)), np.empty(n)
    ia, ifx = np.empty(n, np.int64), np.empty(n, np.int64)
    zfix = -d.u_star_stack[k]
    na, cs = reduce_sequence(d.H[k], f, const, zfix, seq, d.opts.sharing, Ha, ga, ia, ifx)
    return Ha[:na, :na].copy(), ga[:na].copy(), ia[:na].copy(), cs, zfix


def _solver_kwargs(name: str) -> dict:
    """Tolerances tight enough that the CVXPY path is exact at our cost scale."""
    if name == "OSQP":  # only with polishing and tight tolerances (MODEL.md section 10)
        return {"polish": True, "eps_abs": 1e-12, "eps_rel": 1e-12, "max_iter": 200000}
    if name == "CLARABEL":
        return {"tol_gap_abs": 1e-14, "tol_gap_rel": 1e-14, "tol_feas": 1e-12}
    if name == "SCIP":
        # a tight gap only: tightening numerics/feastol makes SCIP stall on this problem
        return {"scip_params": {"limits/gap": 1e-10}}
    if name == "GUROBI":
        return {"MIPGap": 1e-12, "MIPGapAbs": 1e-14, "FeasibilityTol": 1e-9, "OptimalityTol": 1e-9}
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
        na = data.N if data.opts.sharing else 2 * data.N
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

    def solve(self, k, f, const, c, u_prev, seqs, last_sigma) -> Solution:
        best, best_idx, best_z = np.inf, -1, None
        for s, seq in enumerate(seqs):
            z, cost = self.solve_one(k, f, const, seq)
            if z is not None and (cost < best - TIE_ABS or (abs(cost - best) <= TIE_ABS and s < best_idx)):
                best, best_idx, best_z = cost, s, z
        if best_z is None:
            return Solution(np.zeros(2 * self.data.N), -1, np.inf, len(seqs), SolverStatus.FAILED)
        return Solution(best_z, best_idx, best, len(seqs), SolverStatus.OPTIMAL)


class CvxpyMiqpBackend:
    """Problem (28) as one Boolean MIQP in ``U^v`` and ``sigma``, formulated once (DPP).

    Tight big-M from the voltage limits; constraints for ``i = 0..N-1``;
    the set ``S`` as linear equalities on ``sigma`` (alternation after the
    switch horizon). The returned ``sigma`` is rounded and confirmed by
    re-solving its sequence's QP exactly; the unserved input is then
    exactly 0 V (an integrality tolerance would otherwise leave ~1e-5 V).
    """

    def __init__(self, data: MpcData, solver: str | None = None) -> None:
        import cvxpy as cp

        self.data = data
        opts = data.opts
        N, n2 = opts.N, 2 * opts.N
        if solver is None:
            solver = "GUROBI" if "GUROBI" in cp.installed_solvers() else "SCIP"
        self.solver = solver.upper()
        if self.solver not in cp.installed_solvers():
            raise ValueError(f"MIQP solver {self.solver} is not installed (pip install pyscipopt or gurobipy)")
        self.Dinv = np.linalg.inv(data.D)
        self.Uv = cp.Variable(n2)
        self.sigma = cp.Variable(N, boolean=True)
        self.S_uv = cp.Parameter((n2, n2))
        self.c0 = cp.Parameter(n2)
        self.u_base = cp.Parameter(n2)  # u* stacked plus u~_{k-1} on every step
        self.last = cp.Parameter()
        # the cost is scaled to O(1) per sample (solver tolerances are absolute); the scale
        # enters through parameter values only, so the problem stays DPP
        self.Qh = np.sqrt(np.diag(data.Qbar))
        self.Rh = np.sqrt(np.diag(data.Rbar))
        self.Rh_s = cp.Parameter(n2, nonneg=True)
        Lc = np.kron(np.tril(np.ones((N, N))), np.eye(2))  # cumulative sum of increments
        u = self.u_base + Lc @ self.Uv
        um, uM = data.params.u_m, data.params.u_M
        cons = [u >= um, u <= uM]
        if opts.sharing:
            cons += [
                um * self.sigma <= u[0::2],
                u[0::2] <= uM * self.sigma,
                um * (1 - self.sigma) <= u[1::2],
                u[1::2] <= uM * (1 - self.sigma),
            ]
            start = max(opts.Ns - 1, 0)
            cons += [self.sigma[i + 1] == 1 - self.sigma[i] for i in range(start, N - 1)]
            if opts.Ns == 0:
                cons.append(self.sigma[0] == 1 - self.last)
        else:
            cons.append(self.sigma == 1)  # unused without sharing
        obj = cp.sum_squares(self.S_uv @ self.Uv + self.c0) + cp.sum_squares(cp.multiply(self.Rh_s, self.Uv))
        self.prob = cp.Problem(cp.Minimize(obj), cons)
        self.kwargs = _solver_kwargs(self.solver)
        self.fast = FastBackend(data)

    def solve(self, k, f, const, c, u_prev, seqs, last_sigma) -> Solution:
        d = self.data
        S_uv = d.Sz[k] @ self.Dinv
        root = 1.0 / np.sqrt(max(float(np.trace(d.H[k])) * 1e-4, 1e-30))
        self.S_uv.value = root * self.Qh[:, None] * S_uv
        self.c0.value = root * self.Qh * (c + S_uv @ (d.E @ u_prev))
        self.Rh_s.value = root * self.Rh
        self.u_base.value = d.u_star_stack[k] + np.tile(u_prev, d.N)
        self.last.value = float(last_sigma)
        try:
            self.prob.solve(solver=self.solver, **self.kwargs)
        except Exception:
            return Solution(np.zeros(2 * d.N), -1, np.inf, 1, SolverStatus.FAILED)
        if self.prob.status not in ("optimal", "optimal_inaccurate") or self.sigma.value is None:
            return Solution(np.zeros(2 * d.N), -1, np.inf, 1, SolverStatus.INFEASIBLE)
        sig = np.round(self.sigma.value).astype(np.int8)
        match = np.flatnonzero((seqs == sig).all(axis=1)) if d.opts.sharing else np.array([0])
        if match.size == 0:
            return Solution(np.zeros(2 * d.N), -1, np.inf, 1, SolverStatus.FAILED)
        # confirm: the exact QP of the returned sequence gives the plan and the cost
        sol = self.fast.solve(k, f, const, c, u_prev, seqs[match[:1]], last_sigma)
        sol.seq_index = int(match[0])
        sol.n_qp += 1
        return sol


def make_backend(data: MpcData):
    name = data.opts.backend
    if name == "fast":
        return FastBackend(data)
    if name == "cvxpy_enum":
        return CvxpyEnumBackend(data, data.opts.solver)
    if name == "cvxpy":
        return CvxpyMiqpBackend(data, data.opts.solver)
    raise ValueError(f"unknown MPC backend {name!r}")
