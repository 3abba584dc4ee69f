"""Offset-free velocity-form LTV MPC for shared amplifiers (paper section 3).

At each sample ``k`` the controller takes the state estimate ``x_k`` (true
state or UKF), forms ``x~_k = x_k - x*_k``, the velocity-form features
``[x~_k - x~_{k-1}, x~_{k-1}, u~_{k-1}, y~_k]`` (or ``x~_k`` for the
standard form), solves the MIQP over the switching set ``S(N, Ns)`` of its
service topology with the configured backend, and applies the first input
and its pattern (receding horizon, eq. 29) with every unserved input
exactly 0 V. At standstill an optional dither rides on the served motors'
commands (``dither_V``), outside the MPC's own bookkeeping.

A solver failure never crashes a run: the step falls back to the previous
plan shifted by one sample, or else to the feed-forward on the first
sequence of ``S`` (feasible by construction); the status is recorded.
"""

from __future__ import annotations

import time

import numpy as np

from .backends import Solution, make_backend
from .base import Command, Measurement
from .model import ScaraParams
from .mpc_data import MpcData, MpcOptions
from .reference import ReferenceTable
from .status import SolverStatus

__all__ = ["MpcController", "FullStateEstimator"]


class FullStateEstimator:
    """The paper's first experiments: the true plant state at each controller tick."""

    def reset(self) -> None:
        pass

    def update(self, j: int, meas: Measurement, u_prev: np.ndarray) -> np.ndarray:
        if meas.x_true is None:
            raise RuntimeError("full_state estimator needs the true state (a full-state scenario)")
        return meas.x_true

    def info(self) -> dict:
        return {}


class MpcController:
    """The MPC of problem (28).

    Parameters
    ----------
    ref : ReferenceTable
        Reference at the controller rate, padded by at least ``N`` samples.
    params : ScaraParams
        Nominal model (prediction, voltage limits).
    opts : MpcOptions
    n_samples : int
        Controller samples in the run.
    estimator : object
        ``update(j, meas, u_prev) -> x_hat`` and ``info() -> dict``.
    data : MpcData, optional
        Precomputed data for exactly these arguments (e.g. from a cache); built here otherwise.
    compiled : bool, optional
        Run the whole sample in the C library (:mod:`controller.cmpc`; the default with ``backend: fast``), or
        the bookkeeping here in numpy around the backend's solve (the reference it is tested against).
    """

    def __init__(
        self,
        ref: ReferenceTable,
        params: ScaraParams,
        opts: MpcOptions,
        n_samples: int,
        estimator=None,
        data=None,
        compiled: bool | None = None,
    ) -> None:
        self.opts = opts
        self.rate_hz = 1.0 / ref.dt
        if compiled is None:
            compiled = opts.backend == "fast"
        if compiled and opts.backend != "fast":
            raise ValueError(f"compiled: only backend fast runs in the C library, not {opts.backend!r}")
        t0 = time.perf_counter()
        self.data = data if data is not None else MpcData(ref, params, opts, n_samples)
        still_now = np.all(ref.dtheta == 0.0, axis=1) & np.all(ref.ddtheta == 0.0, axis=1)  # no rate, no acceleration
        self.still = self._still_samples(still_now, opts.N, n_samples)
        self.quiet = self._quiet_samples(still_now, self.still, opts.quiet_after_s, ref.dt)
        self.dither = None if opts.dither_V is None else np.array(opts.dither_V)
        self.compiled = self.backend = None
        if compiled:  # the whole sample in the C library, as the exported FMU runs it (the library loads here)
            from .cmpc import CompiledMpc

            self.compiled = CompiledMpc(self.data, self.quiet, self.still)
        else:  # the numpy bookkeeping around a backend's solve
            self.backend = make_backend(self.data)
        self.precompute_s = time.perf_counter() - t0
        self.estimator = estimator or FullStateEstimator()
        self.n_samples = n_samples
        self.topology = opts.topology
        self._sets = None  # built at first use: the C builds its own (and the full set is n_pat^N rows)
        self.reset()

    @property
    def sets(self) -> list[np.ndarray]:
        """Per last applied pattern, the switching set ``S(N, Ns)`` as rows of pattern indices."""
        if self._sets is None:
            self._sets = self.topology.switching_sets(self.opts.N, self.opts.Ns)
        return self._sets

    @staticmethod
    def _still_samples(still_now: np.ndarray, N: int, n_samples: int) -> np.ndarray:
        """Samples at which the reference is still (``still_now``) from there over the horizon."""
        ahead = np.zeros(n_samples, bool)
        for k in range(n_samples):
            ahead[k] = bool(still_now[k : min(k + N + 1, len(still_now))].all())
        return ahead

    @staticmethod
    def _quiet_samples(still_now: np.ndarray, ahead: np.ndarray, quiet_after_s: float | None, dt: float) -> np.ndarray:
        """Samples at which the controller goes quiet (``quiet_after_s``): the reference has been still
        for that long and stays still over the whole horizon (``ahead``), so nothing is to be gained by moving."""
        quiet = np.zeros(len(ahead), bool)
        if quiet_after_s is None:
            return quiet
        need = int(round(quiet_after_s / dt))
        run = 0
        for k in range(len(ahead)):
            run = run + 1 if still_now[k] else 0
            quiet[k] = run > need and ahead[k]
        return quiet

    @property
    def plan(self) -> np.ndarray | None:
        """The input deviations over the horizon planned at the last sample (``None`` before any or at rest)."""
        return self.compiled.plan()[0] if self.compiled is not None else self._plan

    @plan.setter
    def plan(self, z) -> None:
        self._plan = z

    def reset(self) -> None:
        if self.compiled is not None:
            self.compiled.reset()
        K = self.topology.K
        self.xt_prev = None
        self.ut_prev = np.zeros(K)
        self.u_prev = np.zeros(K)
        self.last_pattern = self.topology.first_pattern  # so that Ns = 0 starts with pattern 0
        self.plan = None
        self.plan_seq = None
        self.dither_sign = np.ones(K)
        self.estimator.reset()

    def step(self, j: int, meas: Measurement) -> Command:
        t0 = time.perf_counter()
        if self.compiled is not None:
            return self._compiled_step(j, meas, t0)
        d = self.data
        k = min(j, self.n_samples - 1)
        x = self.estimator.update(j, meas, self.u_prev)
        xt = x - d.x_star[k]
        if self.xt_prev is None:
            self.xt_prev = xt  # k = 0: x~_{-1} = x~_0, u~_{-1} = 0
        e_k = d.C @ xt
        if self.opts.form == "velocity":
            v = np.concatenate([xt - self.xt_prev, self.xt_prev, self.ut_prev, e_k])
        else:
            v = xt
        if self.quiet[k]:
            return self._quiet_step(k, xt, t0)
        c, f, const = d.linear_term(k, v, self.ut_prev, e_k)
        # the branch and bound searches the full set itself: its n_pat^N rows are never built for it
        seqs = None if (self.opts.full and self.opts.backend == "fast") else self.sets[self.last_pattern]
        K = self.topology.K
        try:
            sol = self.backend.solve(k, f, const, c, self.ut_prev, seqs, self.last_pattern)
        except Exception:  # a backend bug or solver crash must not end the run
            sol = Solution(np.zeros(K * d.N), -1, np.inf, 0, SolverStatus.FAILED)
        solver_status = sol.status
        if sol.status != SolverStatus.OPTIMAL:
            sol = self._fallback(k, seqs)
        if sol.seq_index < 0:
            seq = self.plan_seq
        else:
            seq = seqs[sol.seq_index] if seqs is not None else self.topology.sequence(sol.seq_index, d.N)
        u = d.u_star[k] + sol.z[:K]
        pattern = int(seq[0])
        u[self.topology.unserved_masks[pattern]] = 0.0  # every unserved motor at exactly 0 V
        u = np.clip(u, d.params.u_m, d.params.u_M)
        self.plan, self.plan_seq = sol.z, seq
        self.xt_prev = xt
        self.ut_prev = u - d.u_star[k]
        u = self._dithered(k, pattern, u)
        self.u_prev = u
        self.last_pattern = pattern
        info = {
            "solve_time_s": time.perf_counter() - t0,
            "cost": sol.cost,
            "status": int(sol.status),
            "solver_status": int(solver_status),
            "n_qp": sol.n_qp,
            "fallback": sol.status != SolverStatus.OPTIMAL,
            "seq": sol.seq_index,
        }
        info.update(self.estimator.info())
        return Command(u=u, pattern=pattern, info=info)

    def _compiled_step(self, j: int, meas: Measurement, t0: float) -> Command:
        x = self.estimator.update(j, meas, self.u_prev)
        u, ci = self.compiled.step(j, x)
        self.u_prev = u
        info = {
            "solve_time_s": time.perf_counter() - t0,
            "cost": ci.cost,
            "status": ci.status,
            "solver_status": ci.solver_status,
            "n_qp": ci.n_qp,
            "fallback": ci.status != SolverStatus.OPTIMAL,
            "seq": ci.seq_index,
        }
        info.update(self.estimator.info())
        return Command(u=u, pattern=int(ci.pattern), info=info)

    def _quiet_step(self, k: int, xt: np.ndarray, t0: float) -> Command:
        """Standstill: the feed-forward alone (``u*``, 0 V at rest), so a loop at rest inside an encoder
        code does not hunt; the estimator keeps running on the commands applied."""
        d = self.data
        u = np.clip(d.u_star[k].copy(), d.params.u_m, d.params.u_M)
        pattern = self.topology.successor(self.last_pattern)  # the service goes on by the default successor
        u[self.topology.unserved_masks[pattern]] = 0.0
        self.last_pattern = pattern
        self.plan, self.plan_seq = None, None
        self.xt_prev = xt
        self.ut_prev = u - d.u_star[k]
        u = self._dithered(k, pattern, u)
        self.u_prev = u
        info = {
            "solve_time_s": time.perf_counter() - t0,
            "cost": np.nan,
            "status": int(SolverStatus.OPTIMAL),
            "solver_status": int(SolverStatus.OPTIMAL),
            "n_qp": 0,
            "fallback": False,
            "seq": -1,
        }
        info.update(self.estimator.info())
        return Command(u=u, pattern=pattern, info=info)

    def _dithered(self, k: int, pattern: int, u: np.ndarray) -> np.ndarray:
        """The standstill dither (``dither_V``) on sample ``k``'s command, after the MPC's own bookkeeping:
        while the reference is still, each served motor gets +-a, the sign turning each time it is served, to
        keep a motor out of stiction. The MPC answers it a sample late and builds it up into a chatter on one
        motor (docs: The controllers, the standstill dither); kept as an experiment."""
        if self.dither is None or not self.still[k]:
            return u
        u = u.copy()
        d = self.data
        for m in np.flatnonzero(~self.topology.unserved_masks[pattern]):
            if self.dither[m] > 0.0:
                u[m] = min(max(u[m] + self.dither_sign[m] * self.dither[m], d.params.u_m), d.params.u_M)
                self.dither_sign[m] = -self.dither_sign[m]
        return u

    def _fallback(self, k: int, seqs: np.ndarray) -> Solution:
        d = self.data
        K = self.topology.K
        if self.plan is not None and self.plan_seq is not None:
            z = np.concatenate([self.plan[K:], self.plan[-K:]])
            seq = np.concatenate([self.plan_seq[1:], [self.topology.successor(self.plan_seq[-1])]])
            self.plan_seq = seq.astype(np.int32)
            return Solution(np.clip(z, d.lb[k], d.ub[k]), -1, np.nan, 0, SolverStatus.FALLBACK_SHIFTED)
        self.plan_seq = seqs[0] if seqs is not None else np.zeros(d.N, np.int32)  # the first row of S
        z = np.clip(np.zeros(K * d.N), d.lb[k], d.ub[k])  # feed-forward only: always feasible
        return Solution(z, 0, np.nan, 0, SolverStatus.FALLBACK_CANDIDATE)
