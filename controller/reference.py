"""Reference trajectories and their exact state and input (docs/model.md, The reference).

A trajectory is a list of timed joint poses joined by the C4 profile
``S9``; the paper's extend-retract motion is one such list. For it,
:func:`build_reference` computes ``x*(t)``, ``u*(t)`` satisfying
``dx* = f(x*) + B u*`` without friction:

1. ``tau* = M(D*) ddtheta* + h(theta*, dtheta*)`` (analytic, with its time derivative),
2. the deflection ``delta`` solves ``d ddelta/dt + k delta = tau*``, ``delta(0) = tau*(0)/k``
   (exact first-order-hold discretisation on a 20x finer grid than the plant step),
3. ``theta_m* = n (theta* + delta)`` and its derivatives,
4. ``u* = (Jm ddtheta_m* + tau*/n + bm dtheta_m*) / K``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .clib import library
from .model import ScaraModel, ScaraParams

__all__ = ["Pose", "Segment", "Trajectory", "ReferenceTable", "build_reference", "deflection", "s9", "polar_to_joint"]

# S9(tau) = 126 t^5 - 420 t^6 + 540 t^7 - 315 t^8 + 70 t^9: zero 1st-4th derivatives at both ends.
_S9 = np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])
_S9_DERIVS = [_S9.deriv(k) for k in range(4)]


def s9(tau: np.ndarray, order: int = 0) -> np.ndarray:
    """``d^order S9 / dtau^order``, clipped to the rest values outside [0, 1]."""
    tau = np.asarray(tau, dtype=float)
    inside = (tau > 0.0) & (tau < 1.0)
    out = np.where(inside, _S9_DERIVS[order](np.clip(tau, 0.0, 1.0)), 0.0)
    if order == 0:
        out = np.where(tau >= 1.0, 1.0, out)
    return out


def polar_to_joint(R: float, phi: float, params: ScaraParams) -> tuple[float, float]:
    """Joint angles for load radius ``R`` [m] and orientation ``phi`` [rad] (elbow with alpha >= 0)."""
    c = (R - params.E) / (2.0 * params.L)
    if not -1.0 <= c <= 1.0:
        raise ValueError(
            f"R = {R} m is out of reach: expected {params.E - 2 * params.L:.3f} <= R <= {params.E + 2 * params.L:.3f}"
        )
    alpha = math.acos(c)
    return phi + alpha, phi - alpha


@dataclass(frozen=True)
class Pose:
    """A timed joint pose [s, rad]."""

    t: float
    theta1: float
    theta2: float


@dataclass(frozen=True)
class Segment:
    t0: float
    t1: float
    start: tuple[float, float]
    end: tuple[float, float]


class Trajectory:
    """Joint-space poses joined by ``S9`` moves, held before the first and after the last."""

    def __init__(self, poses: list[Pose]) -> None:
        if not poses:
            raise ValueError("a trajectory needs at least one pose")
        for a, b in zip(poses, poses[1:], strict=False):
            if not b.t > a.t:
                raise ValueError(f"waypoint times must increase strictly: {a.t} then {b.t}")
        self.poses = list(poses)
        self.segments = [
            Segment(a.t, b.t, (a.theta1, a.theta2), (b.theta1, b.theta2))
            for a, b in zip(poses, poses[1:], strict=False)
            if (a.theta1, a.theta2) != (b.theta1, b.theta2)
        ]

    @classmethod
    def extend_retract(
        cls,
        alpha_retracted: float,
        alpha_extended: float,
        phi: float = math.pi,
        move_s: float = 0.9,
        dwell_s: float = 0.5,
    ) -> Trajectory:
        """The paper's motion: extend over ``[0, move]``, dwell, retract, dwell."""
        r = (phi + alpha_retracted, phi - alpha_retracted)
        e = (phi + alpha_extended, phi - alpha_extended)
        t = [0.0, move_s, move_s + dwell_s, 2 * move_s + dwell_s]
        return cls([Pose(t[0], *r), Pose(t[1], *e), Pose(t[2], *e), Pose(t[3], *r)])

    def joint(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``theta*`` and its first three time derivatives, each shape ``(len(t), 2)``."""
        t = np.asarray(t, dtype=float)
        first = self.poses[0]
        th = np.tile(np.array([first.theta1, first.theta2]), (t.size, 1))
        d = [np.zeros((t.size, 2)) for _ in range(3)]
        for seg in self.segments:
            T = seg.t1 - seg.t0
            delta = np.subtract(seg.end, seg.start)
            tau = (t - seg.t0) / T
            after = tau >= 1.0
            th[after] = seg.end
            inside = (tau > 0.0) & (tau < 1.0)
            ti = tau[inside]
            th[inside] = np.asarray(seg.start) + np.outer(s9(ti, 0), delta)
            for k in range(3):
                d[k][inside] = np.outer(s9(ti, k + 1), delta) / T ** (k + 1)
        return th, d[0], d[1], d[2]


@dataclass
class ReferenceTable:
    """The reference sampled on a uniform grid ``t = i dt`` (``i = 0..K-1``).

    Arrays are ``(K, 2)`` per joint or ``(K, 8)`` for ``x_star``; samples past
    the requested duration hold the last one (padding for prediction horizons).
    """

    dt: float
    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    tau: np.ndarray
    theta_m: np.ndarray
    dtheta_m: np.ndarray
    ddtheta_m: np.ndarray
    u_star: np.ndarray
    x_star: np.ndarray
    x_load: np.ndarray
    y_load: np.ndarray

    def every(self, stride: int) -> ReferenceTable:
        """The same reference at ``stride`` times the step (for the controller rate)."""
        fields = {k: v[::stride] for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
        return ReferenceTable(dt=self.dt * stride, **fields)


TINY = 1e-200


def _first_order(b0, b1, phi, x, z0):
    """``y[n] = b0 x[n] + b1 x[n-1] + phi y[n-1]`` from state ``z0``, in the operation order of
    ``scipy.signal.lfilter([b0, b1], [1, -phi], x, zi=[z0])`` (transposed direct form II, ``csrc/reference.c``),
    so the reference is bit-identical to the scipy version without importing ``scipy.signal`` (0.5-1 s)."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.empty_like(x)
    library().ref_first_order(float(b0), float(b1), float(phi), x.ctypes.data, x.shape[0], float(z0), y.ctypes.data)
    return y


def deflection(tau: np.ndarray, k: float, d: float, h: float) -> np.ndarray:
    """The transmission's deflection ``delta`` that carries the torque ``tau`` (sampled every ``h``): the exact
    solution of ``d delta' + k delta = tau`` for ``tau`` linear between samples, from ``delta(0) = tau(0) / k``."""
    a, b = -k / d, 1.0 / d
    phi = math.exp(a * h)
    g0 = (phi - 1.0) / a
    g1 = (phi - 1.0 - a * h) / (a * a * h)
    c1, c0 = b * g1, b * (g0 - g1)
    tau = np.ascontiguousarray(tau, dtype=np.float64)
    return _first_order(c1, c0, phi, tau, tau[0] / k - c1 * tau[0])


def build_reference(traj: Trajectory, params: ScaraParams, dt: float, n_samples: int, fine: int = 20) -> ReferenceTable:
    """Sample the exact ``x*``, ``u*`` of ``traj`` at ``t = i dt``, ``i < n_samples``.

    Parameters
    ----------
    traj : Trajectory
    params : ScaraParams
        Nominal model parameters (the reference is friction-free).
    dt : float
        Output step [s].
    n_samples : int
        Number of samples.
    fine : int
        Sub-steps per ``dt`` for the deflection ODE.
    """
    if params.d1 <= 0 or params.d2 <= 0:
        raise ValueError("the reference needs transmission damping d1, d2 > 0")
    model = ScaraModel(params, "none")
    h = dt / fine
    tf = np.arange((n_samples - 1) * fine + 1) * h
    th, w, a, jerk = traj.joint(tf)
    tau, dtau = model.inverse_dynamics(th, w, a, jerk)  # the plant's dynamics, in C
    k = np.array([params.k1, params.k2])
    d = np.array([params.d1, params.d2])
    delta = np.column_stack([deflection(tau[:, i], k[i], d[i], h) for i in range(2)])
    ddelta = (tau - k * delta) / d
    dddelta = (dtau - k * ddelta) / d
    sl = slice(None, None, fine)
    th, w, a, tau, delta, ddelta, dddelta = (v[sl] for v in (th, w, a, tau, delta, ddelta, dddelta))
    n = params.n
    theta_m = n * (th + delta)
    dtheta_m = n * (w + ddelta)
    ddtheta_m = n * (a + dddelta)
    Jm = np.array([params.Jm1, params.Jm2])
    bm = np.array([params.bm1, params.bm2])
    u_star = (Jm * ddtheta_m + tau / n + bm * dtheta_m) / params.K
    x_star = np.concatenate([th, theta_m, w, dtheta_m], axis=1)
    xl, yl = model.load_position(th[:, 0], th[:, 1])
    arrays = {"theta": th, "dtheta": w, "ddtheta": a, "tau": tau, "theta_m": theta_m, "dtheta_m": dtheta_m}
    arrays.update(ddtheta_m=ddtheta_m, u_star=u_star, x_star=x_star, x_load=xl, y_load=yl)
    for v in arrays.values():
        # the deflection transient decays geometrically at standstill and reaches subnormal numbers
        # (u* ~ 1e-317 V); arithmetic on those is ~100 times slower in every solver that reads the
        # reference (the MPC step went from 14 to 115 us). Below 1e-200 (of any unit) is exactly zero.
        v[np.abs(v) < TINY] = 0.0
    return ReferenceTable(dt=dt, t=np.arange(n_samples) * dt, **arrays)
