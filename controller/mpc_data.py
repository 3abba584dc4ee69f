"""MPC options and everything that depends only on the reference (precomputed once).

For a switching sequence the problem is a dense QP in the stacked input
deviations ``z = [u~_k; ...; u~_{k+N-1}]`` (``K N`` for ``K`` motors)::

    Y = Sz z + c,  c = G_k v   (velocity: v = [x^v_k, x~_{k-1}, u~_{k-1}, y~_k]; standard: v = x~_k)
    U^v = D z - E u~_{k-1}
    J = Y' Qbar Y + U^v' Rbar U^v + e_k' Q e_k = z' H_k z + 2 f' z + const

``H_k = Sz' Qbar Sz + D' Rbar D`` is precomputed per sample; online only
``c``, ``f = Sz' Qbar c - D' Rbar E u~_{k-1}`` and the constant change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import ScaraParams
from .reference import ReferenceTable
from .topology import Topology

__all__ = ["MpcOptions", "MpcData", "C_MOTOR", "output_matrix"]

C_MOTOR = np.zeros((2, 8))
C_MOTOR[0, 2] = C_MOTOR[1, 3] = 1.0  # the cost is on the MOTOR position error (docs/controllers.md)


def output_matrix(params, arm: bool) -> np.ndarray:
    """The cost's outputs: the motor angles, and with ``arm`` also each joint in motor units (``n_i theta_i``;
    the lift's ``n3 z / p``), so that their weights compare with ``Q``. The states are the ``K`` joints, the
    ``K`` motors and their rates (two-axis arm: ``K = 2``; four-axis machine: ``K = 4``)."""
    from .model4 import four_axis

    K = len(params.n)
    side = np.ones(K)
    if four_axis(params):
        side[2] = 1.0 / params.screw  # the lift's joint is the screw's angle z / p
    C = np.zeros((2 * K if arm else K, 4 * K))
    for i in range(K):
        C[i, K + i] = 1.0
        if arm:
            C[K + i, i] = params.n[i] * side[i]
    return C


BACKENDS = ("fast", "cvxpy", "cvxpy_enum")


@dataclass(frozen=True)
class MpcOptions:
    """Validated when built: a bad option fails here, not in the first step."""

    N: int = 10
    Ns: int = 3
    form: str = "velocity"
    backend: str = "fast"
    solver: str | None = None
    Q: tuple[float, float] = (100.0, 80.0)
    P: tuple[float, float] = (100.0, 80.0)
    R: tuple[float, float] = (7.0e-5, 8.0e-5)
    Q_arm: tuple[float, float] = (0.0, 0.0)  # on n_i (theta_i - theta_i*), stage and terminal: damps the arms
    topology: Topology = Topology.from_sharing(True)  # who is served: the switching sets are its S(N, Ns)
    quiet_after_s: float | None = None  # standstill handling: see MpcController
    dither_V: tuple[float, ...] | None = None  # standstill dither, per motor [V]: see MpcController

    def __post_init__(self):
        if not (isinstance(self.N, int) and 1 <= self.N <= 30):
            raise ValueError(f"N: expected an integer in 1..30, got {self.N!r}")
        if not (isinstance(self.Ns, int) and 0 <= self.Ns <= self.N):
            raise ValueError(f"Ns: expected an integer in 0..N = {self.N}, got {self.Ns!r}")
        if self.form not in ("velocity", "standard"):
            raise ValueError(f"form: expected velocity or standard, got {self.form!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend: expected one of {BACKENDS}, got {self.backend!r}")
        if self.quiet_after_s is not None and not self.quiet_after_s > 0:
            raise ValueError(f"quiet_after_s: expected a positive time or none, got {self.quiet_after_s!r}")
        if not isinstance(self.topology, Topology):
            raise ValueError(f"topology: expected a controller.topology.Topology, got {self.topology!r}")
        K = self.topology.K
        if self.dither_V is not None:
            if isinstance(self.dither_V, (int, float)):
                object.__setattr__(self, "dither_V", (float(self.dither_V),) * K)
            d = self.dither_V
            if len(d) != K or not all(np.isfinite(x) and x >= 0 for x in d):
                raise ValueError(f"dither_V: expected {K} amplitudes >= 0 [V] (one per motor) "
                                 f"or one for all, got {d!r}")
            object.__setattr__(self, "dither_V", tuple(float(x) for x in d))
        for name in ("Q", "P", "R"):
            v = getattr(self, name)
            if len(v) != K or not all(x > 0 for x in v):
                raise ValueError(f"{name}: expected {K} positive weights (one per motor), got {v!r}")
        if len(self.Q_arm) != K or not all(x >= 0 for x in self.Q_arm):
            raise ValueError(f"Q_arm: expected {K} weights >= 0, got {self.Q_arm!r}")

    @property
    def full(self) -> bool:
        """Whether the switching set is every sequence with patterns to choose (the branch and bound)."""
        return self.Ns == self.N and self.topology.shares


class MpcData:
    """Prediction and QP data for every controller sample of a run.

    Parameters
    ----------
    ref : ReferenceTable
        The reference at the controller rate, padded past the run by at least ``N`` samples.
    params : ScaraParams
        Nominal model.
    opts : MpcOptions
    n_samples : int
        Controller samples of the run (``k = 0 .. n_samples - 1``).
    """

    def __init__(self, ref: ReferenceTable, params: ScaraParams, opts: MpcOptions, n_samples: int) -> None:
        # imported here: a run whose data come from the precompute cache never needs them (scipy.linalg: 0.3 s)
        from scipy.linalg import block_diag

        from .ltv import ltv_along, prediction_model
        from .prediction import standard_form, velocity_form

        N = opts.N
        if len(ref.t) < n_samples + N:
            raise ValueError(f"reference too short: {len(ref.t)} samples for {n_samples} + N = {N}")
        self.opts, self.params, self.Ts, self.N = opts, params, ref.dt, N
        model = prediction_model(params)
        Ad, Bd = ltv_along(model, ref.x_star, ref.dt, ref.u_star)
        self.Ad, self.Bd = Ad, Bd
        ks = np.arange(n_samples)
        K = opts.topology.K
        n2 = K * N
        self.D = np.eye(n2) - np.eye(n2, k=-K)
        self.E = np.zeros((n2, K))
        self.E[:K] = np.eye(K)
        arm = any(w > 0 for w in opts.Q_arm)
        C = self.C = output_matrix(params, arm)
        Qs, Ps = (list(opts.Q) + list(opts.Q_arm), list(opts.P) + list(opts.Q_arm)) if arm else (opts.Q, opts.P)
        self.Qbar = block_diag(*([np.diag(Qs)] * (N - 1) + [np.diag(Ps)]))
        self.Rbar = block_diag(*([np.diag(opts.R)] * N))
        self.Q0 = np.diag(Qs)
        self.R0 = np.diag(opts.R)
        if opts.form == "velocity":
            # A_{-1} := A_0 at k = 0 (with x~_{-1} = x~_0, u~_{-1} = 0): prepend one copy
            A_ext = np.concatenate([Ad[:1], Ad])
            B_ext = np.concatenate([Bd[:1], Bd])
            Tb, Sb, Mb, Lb, Nb = velocity_form(A_ext, B_ext, C, ks + 1, N)
            Sz = Sb @ self.D
            self.G = np.concatenate([Tb, Mb, Lb - Sb @ self.E, Nb], axis=2)
        else:
            Phi, Sz = standard_form(Ad, Bd, C, ks, N)
            self.G = Phi
        # Sz itself is not kept: the loop needs only SzQ and H (a quarter of the data, 41 MB on the four-axis
        # pick and place)
        self.SzQ = np.ascontiguousarray(np.swapaxes(Sz, 1, 2) @ self.Qbar)
        self.H = self.SzQ @ Sz + self.D.T @ self.Rbar @ self.D
        self.H = 0.5 * (self.H + np.swapaxes(self.H, 1, 2))
        self.DRE = self.D.T @ self.Rbar @ self.E
        u_star = ref.u_star
        idx = ks[:, None] + np.arange(N)[None, :]
        self.u_star_stack = np.ascontiguousarray(u_star[idx].reshape(n_samples, n2))
        self.lb = params.u_m - self.u_star_stack
        self.ub = params.u_M - self.u_star_stack
        self.x_star = ref.x_star
        self.u_star = u_star

    def arrays(self) -> dict[str, np.ndarray]:
        """Every precomputed array, by name (what a cache stores; :meth:`from_arrays` restores)."""
        return {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}

    @classmethod
    def from_arrays(cls, params: ScaraParams, opts: MpcOptions, Ts: float, arrays: dict[str, np.ndarray]) -> MpcData:
        """The data of :meth:`arrays`, without recomputing it."""
        self = cls.__new__(cls)
        self.opts, self.params, self.Ts, self.N = opts, params, Ts, opts.N
        for k, v in arrays.items():
            setattr(self, k, v)
        return self

    def linear_term(self, k: int, v: np.ndarray, u_prev: np.ndarray, e_k: np.ndarray):
        """``(c, f, const)`` at sample ``k`` for feature vector ``v`` (see the module docstring)."""
        c = self.G[k] @ v
        f = self.SzQ[k] @ c - self.DRE @ u_prev
        const = float(c @ self.Qbar @ c + u_prev @ self.R0 @ u_prev + e_k @ self.Q0 @ e_k)
        return c, f, const
