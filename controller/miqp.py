"""Problem (28) as one Boolean MIQP in CVXPY, scaled per instance so that an open solver is exact.

The cost of (28) is a quadratic form in the stacked input deviations ``z``
(``J(z) = z'Hz + 2f'z + const``, ``H = Sz' Qbar Sz + D' Rbar D``, see
:mod:`controller.mpc_data`). A Boolean ``b[i, m]`` per step ``i`` and motor
``m`` says whether ``m`` is served; each amplifier serves exactly one of its
motors per step, the steps after the first ``Ns`` follow the topology's
default successor, and an unserved input is exactly 0 V (``z = zfix = -u*``).

Why it needs care: at start-up and at standstill the costs are ~1e-10 and
the commands ~1e-3 V. With the voltage limits as big-M, a solver's
integrality tolerance (1e-5 .. 1e-6) lets the "unserved" input carry up to
1e-4 V, and its absolute gap and feasibility tolerances are larger than the
differences between sequences; the solver then returns a mixed point and a
wrong ``sigma`` (measured before this module: SCIP chose another sequence
than the enumeration in 26 of 51 start-up steps). So each instance is
rewritten before the solve:

1. ``z0 = -H^-1 f`` (the unconstrained optimum) and an incumbent: for every
   sequence of ``S``, ``z0`` projected on it (served inputs clipped to the
   box, the others at 0 V); ``delta`` = the best of those ``J - J0`` plus the
   tie band. Every optimal (and every tied) plan lies in the ellipsoid
   ``(z - z0)' H (z - z0) <= delta``.
2. Variables ``w = (z - z0) / r`` with ``r_i = sqrt(delta (H^-1)_ii)``, the
   half-width of that ellipsoid along ``z_i``: a valid per-instance bound,
   so ``|w| <= 1``, and the cost ``||L' diag(r) w||^2 / delta`` is in [0, 1].
3. Big-M per input from that bound: ``M`` is at most 2 whenever 0 V is
   reachable; where it is not, the solver sees that the input must be served.

The solver's ``b`` is rounded, read as a sequence of patterns and re-solved
exactly by the compiled QP. Ties: the enumeration's rule is the lowest row of ``S`` among
the exact costs within ``TIE_REL`` of the minimum. A row for which the
optimal plan is feasible too ties exactly, and the lowest such row is
returned. Two other ways were tried and dropped: asking the solver for the
lowest row subject to the cost within the band (a quadratic constraint),
and a bisection over MIQPs restricted to the rows above; SCIP ran into its
30 s time limit on both (it branches spatially on the conic form CVXPY
gives it when the restriction fixes every binary).
"""

from __future__ import annotations

import numpy as np

from .qp import TIE_REL, solve_sequences
from .status import SolverStatus
from .topology import Topology

__all__ = ["MiqpFormulation", "solver_options", "MIQP_SOLVERS"]

MIQP_SOLVERS = ("SCIP", "GUROBI", "CPLEX")


def solver_options(name: str) -> dict:
    """Per-solver settings; the problem is O(1) by construction, so these mean the same at every sample.

    The relative optimality gap is the tie band, ``TIE_REL``.
    """
    gap = TIE_REL
    if name == "SCIP":
        # the relative gap at the tie band; feasibility at 1e-7: at SCIP's default (1e-6) a bound-active
        # four-axis instance came out on a sequence 2.7e-8 worse than the optimum; 1e-8 took 30 s on another
        # and 1e-9 stalls for minutes (on the scaled problem the big-M is at most 2)
        return {"scip_params": {"limits/gap": gap, "limits/time": 30.0, "numerics/feastol": 1e-7}}
    if name == "GUROBI":
        return {
            "MIPGap": gap,
            "MIPGapAbs": 1e-12,
            "FeasibilityTol": 1e-9,
            "IntFeasTol": 1e-9,
            "OptimalityTol": 1e-9,
            "OutputFlag": 0,
        }
    if name == "CPLEX":
        return {
            "cplex_params": {
                "mip.tolerances.mipgap": gap,
                "mip.tolerances.absmipgap": 1e-12,
                "mip.tolerances.integrality": 0.0,
                "simplex.tolerances.feasibility": 1e-9,
            }
        }
    return {}


class MiqpFormulation:
    """The scaled MIQP for fixed ``N``, ``Ns`` and topology, built once (DPP) and solved per instance.

    Parameters
    ----------
    N, Ns : int
        Horizon and switch horizon (``S(N, Ns)``).
    topology : Topology
        Who is served; with one pattern the Booleans are all fixed at 1 and the problem is a QP.
    solver : str
        A CVXPY MIQP solver (``SCIP``, ``GUROBI``, ``CPLEX``).
    """

    def __init__(self, N: int, Ns: int, topology: Topology, solver: str) -> None:
        import cvxpy as cp

        self.N, self.Ns, self.topology, self.solver = N, Ns, topology, solver.upper()
        if self.solver not in cp.installed_solvers():
            raise ValueError(
                f"MIQP solver {self.solver} is not installed (pip install 'scara-cosim[miqp]' for GUROBI and "
                f"CPLEX; SCIP comes with pyscipopt); installed: {', '.join(cp.installed_solvers())}"
            )
        K = topology.K
        n = K * N
        self.w = cp.Variable(n)
        self.b = cp.Variable((N, K), boolean=True)  # b[i, m]: motor m served at step i
        self.F = cp.Parameter((n, n))
        self.wlo, self.whi, self.a = cp.Parameter(n), cp.Parameter(n), cp.Parameter(n)
        self.Mlo, self.Mhi = cp.Parameter(n, nonpos=True), cp.Parameter(n, nonneg=True)
        self.last = cp.Parameter(K)  # the motors the last applied pattern served
        served = cp.reshape(self.b, (n,), order="C")  # step-major, as z
        cons = [self.w >= self.wlo, self.w <= self.whi]
        if topology.shares:
            cons += [self.w - self.a >= cp.multiply(self.Mlo, served), self.w - self.a <= cp.multiply(self.Mhi, served)]
            for amp in topology.amplifiers:
                idx = [m - 1 for m in amp]
                cons.append(cp.sum(self.b[:, idx], axis=1) == 1)  # one served motor per amplifier and step
            # the default successor: every amplifier hands over to its next motor
            nxt = [(m - 1, amp[(j + 1) % len(amp)] - 1) for amp in topology.amplifiers for j, m in enumerate(amp)]
            for i in range(max(Ns - 1, 0), N - 1):
                cons += [self.b[i + 1, q] == self.b[i, m] for m, q in nxt]
            if Ns == 0:
                cons += [self.b[0, q] == self.last[m] for m, q in nxt]
        else:
            cons.append(self.b == 1)
        self.nfree = Ns if topology.shares else 0
        self.prob = cp.Problem(cp.Minimize(cp.sum_squares(self.F @ self.w)), cons)
        self.kwargs = solver_options(self.solver)
        self._index = {tuple(row): p for p, row in enumerate(topology.patterns.tolist())}

    def _served(self, seqs: np.ndarray) -> np.ndarray:
        """``(rows, K N)`` booleans: the entries of ``z`` each sequence serves."""
        return self.topology.patterns[np.asarray(seqs)].reshape(len(seqs), -1).astype(bool)

    def _scale(self, H, f, lb, ub, zfix, seqs):
        L = np.linalg.cholesky(H)
        z0 = -np.linalg.solve(H, f)
        Hinv_diag = np.diag(np.linalg.inv(H))
        # incumbent: z0 projected on each sequence; its excess over the unconstrained optimum
        Z = np.where(self._served(seqs), np.clip(z0, lb, ub), zfix)
        D = Z - z0
        excess = np.einsum("si,ij,sj->s", D, H, D)
        return L, z0, Hinv_diag, float(excess.min())

    def solve(self, H, f, const, lb, ub, zfix, seqs, last_pattern, z_out):
        """``(row, cost, n_qp, status)`` like the enumeration; ``z_out`` receives the plan."""
        L, z0, hd, excess = self._scale(H, f, lb, ub, zfix, seqs)
        J0 = float(const + f @ z0)
        J_ub = J0 + excess
        delta = excess + TIE_REL * abs(J_ub) + 1e-300
        r = np.sqrt(delta * hd)
        wlo = np.maximum((lb - z0) / r, -1.0)
        whi = np.minimum((ub - z0) / r, 1.0)
        a = (zfix - z0) / r
        self.F.value = (L.T * r[None, :]) / np.sqrt(delta)
        self.wlo.value, self.whi.value, self.a.value = wlo, whi, a
        self.Mlo.value = np.minimum(wlo - a, 0.0)
        self.Mhi.value = np.maximum(whi - a, 0.0)
        self.last.value = self.topology.patterns[int(last_pattern)].astype(float)
        row = self._solve(seqs)
        if row < 0:
            return -1, np.inf, 1, SolverStatus.FAILED
        cost, n_qp = self._exact(H, f, const, lb, ub, zfix, seqs, row, z_out)
        if not np.isfinite(cost):
            return -1, np.inf, n_qp, SolverStatus.FAILED
        if self.nfree and row > 0:
            row = self._lowest_tied_row(seqs, row, z_out, zfix)
        return row, float(cost), n_qp, SolverStatus.OPTIMAL

    def _exact(self, H, f, const, lb, ub, zfix, seqs, row, z_out):
        """The compiled QP of one row: the exact cost and plan (the unserved input exactly 0 V)."""
        _, cost, n_qp, st = solve_sequences(H, f, const, lb, ub, zfix, seqs[row : row + 1], self.topology, z_out)
        return (cost if st == 0 else np.inf), n_qp + 1

    def _lowest_tied_row(self, seqs, row, z_plan, zfix):
        """The lowest row for which the optimal plan ``z_plan`` is feasible too: those rows tie exactly.

        A plan feasible for another sequence costs that sequence at most the minimum, so it ties;
        with a strictly convex cost this is how ties arise (an input the plan leaves at exactly 0 V
        although it is served, e.g. at start-up). Ties between different plans within ``TIE_REL``
        are left to the solver's gap (``TIE_REL`` too).
        """
        at_zero = np.abs(z_plan - zfix) <= 1e-12 * max(float(np.abs(z_plan).max()), 1e-300)
        unserved = ~self._served(seqs[:row])
        ok = np.flatnonzero(~(unserved & ~at_zero).any(axis=1))
        return int(ok[0]) if ok.size else row

    def _solve(self, seqs, kwargs=None) -> int:
        """The solver's sequence as a row of ``seqs``, or -1 (no solution, or one not in ``S``)."""
        prob = self.prob
        try:
            prob.solve(solver=self.solver, **(kwargs or self.kwargs))
        except Exception:
            return -1
        if prob.status not in ("optimal", "optimal_inaccurate") or self.b.value is None:
            return -1
        if not self.topology.shares:
            return 0
        flags = np.round(self.b.value).astype(np.int8)
        seq = [self._index.get(tuple(row)) for row in flags.tolist()]
        if any(p is None for p in seq):
            return -1  # not one served motor per amplifier: no pattern
        match = np.flatnonzero((seqs == np.array(seq)).all(axis=1))
        return int(match[0]) if match.size else -1
