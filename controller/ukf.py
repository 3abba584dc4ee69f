"""Unscented Kalman filter on filterpy with disturbance states (paper 4.2, docs/controllers.md).

State ``z = [x - x*_k, d]`` (8 plant-state deviations from the reference and
two random-walk disturbance torques on the motors), optionally followed by
the two friction levels' and the payload's deviations from the model.
Process model: the nominal dynamics with sigmoid or Karnopp friction, RK4
with 0.2 ms sub-steps between the 1 kHz updates (or one per latched encoder
sample), the applied input held. Measurement: the two quantised motor
angles (relative to the reference), as points of variance ``r_scale q^2 /
12`` or as the intervals of their codes. ``friction: karnopp_imm`` runs four
such filters in the C library, each motor held by stiction or free, as an
interacting multiple model (``csrc/imm.h``).

filterpy calls its process model once per sigma point in a Python loop
(16-28 ms per step with this model in numpy). Here the sigma points are
propagated together by one compiled call (``compute_process_sigmas`` is
overridden), and filterpy's own predict/update equations do the rest
(``impl: filterpy``). ``impl: compiled`` runs the same equations in compiled
code (:mod:`controller.ukf_fast`), checked against this one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import Measurement
from .model import ScaraParams
from .model4 import four_axis
from .reference import ReferenceTable
from .ukf_model import FRICTION_MODES, NZ, process_model, propagate, propagate_batch
from .ukf_model4 import NZ4, Ukf4Model, process_model4, propagate4_batch

__all__ = ["UkfOptions", "UkfEstimator", "noise_matrices", "noise_matrices4"]


@dataclass(frozen=True)
class UkfOptions:
    """Tuning; validated when built."""

    alpha: float = 0.5
    beta: float = 2.0
    kappa: float = 0.0
    impl: str = "compiled"
    disturbance_std: float = 5.0e-4  # N m / sqrt(s): random walk of the disturbance torques
    process_std: float = 0.3  # rad/s^2 per sqrt(Hz): white acceleration noise on the motors (arms: / n)
    r_scale: float = 1.0  # measurement variance in units of q^2 / 12
    arm_process_std: float | None = None  # rad/s^2 per sqrt(Hz) on the arms; None: process_std / n
    resolution_rad: float | tuple[float, ...] = 2 * math.pi / 4096  # one for every encoder, or one per motor
    n_sub: int = 5  # RK4 sub-steps per controller sample
    update_rate: str = "controller"  # or "encoder": predict and update at every latched encoder sample
    measurement: str = "point"  # or "interval": a code says the angle is inside it (truncated Gaussian)
    friction: str = "sigmoid"  # or "karnopp": the plant's stick-slip friction in the process model, or
    # "karnopp_imm": an IMM of filters with each motor held or free (csrc/imm.h), with per encoder sample the
    # probability that a free motor sticks and that a held one breaks away
    stick_prob: float = 0.001
    release_prob: float = 0.05
    estimate_friction: bool = False  # two more states: each motor's Coulomb level F_c, as a random walk
    friction_walk_std: float = 1.0e-3  # N m / sqrt(s): how fast the friction levels may drift
    friction_init_std: float = 1.0e-2  # N m: the prior's spread around the model's F_c
    estimate_payload: bool = False  # one more state: the payload mass M_L (the inertias follow), a random walk
    payload_walk_std: float = 0.05  # kg / sqrt(s)
    payload_init_std: float = 0.1  # kg: the prior's spread around the model's M_L

    def __post_init__(self):
        if not 0 < self.alpha <= 1.5:
            raise ValueError(f"alpha: expected 0 < alpha <= 1.5, got {self.alpha}")
        if self.impl not in ("compiled", "filterpy"):
            raise ValueError(f"impl: expected compiled or filterpy, got {self.impl!r}")
        if self.measurement not in ("point", "interval"):
            raise ValueError(f"measurement: expected point or interval, got {self.measurement!r}")
        if self.measurement == "interval" and self.r_scale != 1.0:
            # the interval update reads the code's width, not a measurement variance: say so, not ignore it
            raise ValueError(f"r_scale: applies to measurement: point only (interval ignores it), got {self.r_scale}")
        if self.friction not in FRICTION_MODES:
            raise ValueError(f"friction: expected one of {tuple(FRICTION_MODES)}, got {self.friction!r}")
        if self.update_rate not in ("controller", "encoder"):
            raise ValueError(f"update_rate: expected controller or encoder, got {self.update_rate!r}")
        if self.friction == "karnopp_imm":
            need = {"impl": "compiled", "update_rate": "encoder", "measurement": "interval"}
            for key, value in need.items():
                if (got := getattr(self, key)) != value:
                    raise ValueError(f"{key}: friction: karnopp_imm runs with {key}: {value}, got {got!r}")
        for key in ("stick_prob", "release_prob"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                raise ValueError(f"{key}: expected a probability, 0 <= p <= 1, got {getattr(self, key)}")
        q = self.resolution_rad
        if not (self.disturbance_std > 0 and self.process_std > 0 and min(q if isinstance(q, tuple) else (q,)) > 0):
            raise ValueError("disturbance_std, process_std and resolution_rad must be > 0")
        if not (self.friction_walk_std > 0 and self.friction_init_std > 0):
            raise ValueError("friction_walk_std and friction_init_std must be > 0")
        if not (self.payload_walk_std > 0 and self.payload_init_std > 0):
            raise ValueError("payload_walk_std and payload_init_std must be > 0")

    @property
    def friction_index(self) -> int:
        """Where the two friction levels are in the state (-1: not estimated)."""
        return NZ if self.estimate_friction else -1

    @property
    def payload_index(self) -> int:
        """Where the payload is in the state (-1: not estimated)."""
        return NZ + 2 * self.estimate_friction if self.estimate_payload else -1

    @property
    def nz(self) -> int:
        """The filter's state dimension."""
        return NZ + 2 * self.estimate_friction + self.estimate_payload


def noise_matrices(opts: UkfOptions, params: ScaraParams, Ts: float):
    """``(Q, R, P0)`` of the filter (the two-axis arm's; :func:`noise_matrices4` for the four-axis machine).

    Process noise: white acceleration noise of density ``process_std`` on each
    motor and ``process_std / n`` on each arm, with the exact discrete
    position-rate covariance ``s^2 [[T^3/3, T^2/2], [T^2/2, T]]`` (the
    correlation keeps ``P`` well conditioned along the stiff transmissions),
    and a random walk of density ``disturbance_std`` on each disturbance torque (and of
    ``friction_walk_std`` on each friction level and ``payload_walk_std`` on the payload, when
    estimated, with priors of ``friction_init_std`` and ``payload_init_std``).
    """
    q = opts.resolution_rad
    n = params.n
    nz = opts.nz
    Q = np.zeros((nz, nz))
    T = Ts
    block = np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]])
    for i in range(2):
        arm = opts.arm_process_std if opts.arm_process_std is not None else opts.process_std / n[i]
        for pos, vel, dens in ((i, 4 + i, arm), (2 + i, 6 + i, opts.process_std)):
            Q[np.ix_([pos, vel], [pos, vel])] = dens**2 * block
    Q[8, 8] = Q[9, 9] = opts.disturbance_std**2 * T
    extra = []
    if opts.estimate_friction:
        i = opts.friction_index
        Q[i, i] = Q[i + 1, i + 1] = opts.friction_walk_std**2 * T
        extra += [opts.friction_init_std**2] * 2
    if opts.estimate_payload:
        i = opts.payload_index
        Q[i, i] = opts.payload_walk_std**2 * T
        extra += [opts.payload_init_std**2]
    R = np.eye(2) * opts.r_scale * q**2 / 12.0
    P0 = np.diag(
        [
            (q / n[0]) ** 2,
            (q / n[1]) ** 2,
            q**2 / 12,
            q**2 / 12,
            (0.01 / n[0]) ** 2,
            (0.01 / n[1]) ** 2,
            1e-4,
            1e-4,
            (0.5 * params.F_c1) ** 2,
            (0.5 * params.F_c2) ** 2,
        ]
        + extra
    )
    return Q, R, P0


def resolutions(opts: UkfOptions, K: int) -> np.ndarray:
    """Each encoder's resolution [rad]: ``resolution_rad`` is one for all or one per motor."""
    q = opts.resolution_rad
    return np.array(list(q) if isinstance(q, (tuple, list)) else [q] * K, dtype=float)


def noise_matrices4(opts: UkfOptions, params, Ts: float):
    """``(Q, R, P0)`` of the four-axis filter: the two-axis arm's construction on every axis (the lift's joint
    in metres: its densities and prior times ``p / n3`` of the motor's), four disturbance torques, and the
    payload's random walk and prior when estimated (``payload_walk_std``, ``payload_init_std``)."""
    K, nz = 4, NZ4 + opts.estimate_payload
    q = resolutions(opts, K)
    n = params.n
    side = np.array([1.0, 1.0, params.screw, 1.0])  # the joint per joint-side radian: the lift's is z = p theta
    Q = np.zeros((nz, nz))
    T = Ts
    block = np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]])
    for i in range(K):
        arm = (opts.arm_process_std if opts.arm_process_std is not None else opts.process_std / n[i]) * side[i]
        for pos, vel, dens in ((i, 2 * K + i, arm), (K + i, 3 * K + i, opts.process_std)):
            Q[np.ix_([pos, vel], [pos, vel])] = dens**2 * block
        Q[4 * K + i, 4 * K + i] = opts.disturbance_std**2 * T
    R = np.diag(opts.r_scale * q**2 / 12.0)
    F_c = np.array([params.F_c1, params.F_c2, params.F_c3, params.F_c4])
    extra = [opts.payload_init_std**2] if opts.estimate_payload else []
    P0 = np.diag(np.concatenate([(q / n * side) ** 2, q**2 / 12, (0.01 / n * side) ** 2, np.full(K, 1e-4),
                                 (0.5 * F_c) ** 2, extra]))  # fmt: skip
    if opts.estimate_payload:
        Q[NZ4, NZ4] = opts.payload_walk_std**2 * T
    return Q, R, P0


def _filterpy_ukf(batched: bool):
    """filterpy's UKF class (imported here: only ``impl: filterpy`` pays for importing filterpy)."""
    from filterpy.kalman import UnscentedKalmanFilter

    if not batched:
        return UnscentedKalmanFilter

    class BatchedUKF(UnscentedKalmanFilter):
        """filterpy's UKF with the sigma points propagated in one compiled call."""

        def compute_process_sigmas(self, dt, fx=None, **fx_args):
            sigmas = self.points_fn.sigma_points(self.x, self.P)
            out = np.empty_like(sigmas)
            a = fx_args
            prop = propagate4_batch if isinstance(a["p"], Ukf4Model) else propagate_batch
            prop(a["p"], sigmas, a["xs0"], a["xs1"], a["u"], a["h"], a["n_sub"], out)
            self.sigmas_f = out

    return BatchedUKF


def interval_update_numpy(x: np.ndarray, P: np.ndarray, z: np.ndarray, q, K: int = 2) -> float:
    """:func:`controller.ukf_fast.interval_update` for every motor's code (``K`` motors, their angles from
    state entry ``K`` on; ``q`` one resolution or one per motor), in numpy (the reference). Returns the codes'
    log-likelihood under the prior (each code's probability, floored at 1e-300, given the ones before)."""
    erf = math.erf
    qs = list(q) if np.ndim(q) else [q] * K
    ll = 0.0
    for m in range(K):
        q = qs[m]
        i, lo, hi = K + m, z[m] - 0.5 * q, z[m] + 0.5 * q
        s2 = P[i, i]
        s, mu = math.sqrt(s2), x[i]
        a, b = (lo - mu) / s, (hi - mu) / s
        Z = 0.5 * (erf(b / math.sqrt(2.0)) - erf(a / math.sqrt(2.0)))
        col = P[:, i].copy()
        ll += math.log(max(Z, 1e-300))
        if Z < 1e-12 or not s2 > 0.0:
            g = 1.0 / (s2 + (hi - lo) ** 2 / 12.0)
            x += col * g * (0.5 * (lo + hi) - mu)
            P -= np.outer(col, col) * g
            continue
        pa, pb = math.exp(-0.5 * a * a) / math.sqrt(2 * math.pi), math.exp(-0.5 * b * b) / math.sqrt(2 * math.pi)
        ratio = (pa - pb) / Z
        v = max(s2 * (1.0 + (a * pa - b * pb) / Z - ratio * ratio), 0.0)
        x += col * (mu + s * ratio - mu) / s2
        x[i] = min(max(x[i], lo), hi)
        P -= np.outer(col, col) * ((s2 - v) / (s2 * s2))
    for m in range(K):
        x[K + m] = min(max(x[K + m], z[m] - 0.5 * qs[m]), z[m] + 0.5 * qs[m])
    return ll


def _fx_single(z, dt, p, xs0, xs1, u, h, n_sub):
    """A per-point process model, as plain filterpy expects (the reference for tests)."""
    out = np.empty(len(z))
    propagate(p, z, xs0, xs1, u, h, n_sub, out)
    return out


def _hx(z):
    return z[2:4]


def _hx4(z):
    return z[4:8]


class UkfEstimator:
    """The MPC's state estimator: ``update(j, meas, u_prev) -> x_hat``.

    ``j = 0`` initialises at ``x*(0)``; afterwards each update predicts over
    one sample with the previously applied command and corrects with ``y_j``.
    """

    def __init__(
        self,
        ref: ReferenceTable,
        params: ScaraParams,
        opts: UkfOptions,
        batched: bool = True,
        ref_fine: ReferenceTable | None = None,
    ) -> None:
        self.ref, self.params, self.opts = ref, params, opts
        self.Ts = ref.dt
        self.K = len(params.n)
        self.four = four_axis(params)
        self.nx, self.nz = 4 * self.K, opts.nz
        # where the payload sits: after the four-axis filter's 20 states, or by the two-axis layout of the options
        self.payload_index = (NZ4 if opts.estimate_payload else -1) if self.four else opts.payload_index
        if self.four:
            unsupported = {"estimate_friction": opts.estimate_friction, "update_rate": opts.update_rate != "controller"}
            bad = [k for k, v in unsupported.items() if v]  # fmt: skip
            if bad:
                raise ValueError(f"{bad[0]}: the four-axis filter runs update_rate: controller and does not "
                                 "estimate friction")  # fmt: skip
            self.nz = NZ4 + opts.estimate_payload
            self.p = process_model4(params, opts.friction, self.payload_index)
            self.Q, self.R, self.P0 = noise_matrices4(opts, params, self.Ts)
        else:
            self.p = process_model(params, opts.friction, opts.friction_index, opts.payload_index)
            self.Q, self.R, self.P0 = noise_matrices(opts, params, self.Ts)
        self.batched = batched
        self.fine = ref_fine
        if opts.update_rate == "encoder":
            if ref_fine is None:
                raise ValueError("update_rate: encoder needs the reference at the encoder (plant) rate")
            self.Q_fine = noise_matrices(opts, params, ref_fine.dt)[0]
        self.reset()
        if opts.impl == "compiled":  # load the compiled kernels now, not in the first timed step
            self.update(0, self._ref_measurement(0), np.zeros(self.K))
            self.update(1, self._ref_measurement(1), np.zeros(self.K))
            self.reset()

    def _ref_measurement(self, j: int) -> Measurement:
        """The reference as a measurement (the warm-up), with latched samples when updating at the encoder rate."""
        if self.fine is None:
            return Measurement(j * self.Ts, self.ref.theta_m[j])
        r = int(round(self.Ts / self.fine.dt))
        ticks = np.arange(max((j - 1) * r + 1, 0), j * r + 1)
        return Measurement(j * self.Ts, self.ref.theta_m[j], None, ticks * self.fine.dt, self.fine.theta_m[ticks])

    def _compiled(self):
        """The whole sample in the C library (:mod:`controller.cest`), as the exported FMU runs it."""
        from .cest import CompiledEstimator
        from .ukf_fast import MerwePoints

        o, nz = self.opts, self.nz
        pts = MerwePoints(nz, o.alpha, o.beta, o.kappa)
        lam = o.alpha**2 * (nz + o.kappa) - nz  # filterpy's lambda; the sigma points spread by lambda + n
        return CompiledEstimator(
            Wm=pts.Wm, Wc=pts.Wc, scale=lam + nz, Q=self.Q,
            Q_fine=self.Q_fine if o.update_rate == "encoder" else None, R=self.R, P0=self.P0, p=self.p, ref=self.ref,
            ref_fine=self.fine, n_sub=o.n_sub, encoder_rate=o.update_rate == "encoder",
            interval=o.measurement == "interval", q=resolutions(o, 4) if self.four else o.resolution_rad,
            imm=(o.stick_prob, o.release_prob) if o.friction == "karnopp_imm" else None,
        )  # fmt: skip

    def reset(self) -> None:
        o = self.opts
        self.j = -1
        self._xhat = self.ref.x_star[0].copy()
        if o.impl == "compiled":  # one C workspace for the estimator's life; its reset restores x0, P0
            if getattr(self, "kf", None) is None:
                self.kf = self._compiled()
            self.kf.reset()
            return
        from filterpy.kalman import MerweScaledSigmaPoints

        if self.four and not self.batched:
            raise ValueError("the four-axis filter propagates its sigma points in one call (batched)")
        pts = MerweScaledSigmaPoints(self.nz, alpha=o.alpha, beta=o.beta, kappa=o.kappa)
        cls = _filterpy_ukf(self.batched)
        hx = _hx4 if self.four else _hx
        self.kf = cls(dim_x=self.nz, dim_z=self.K, dt=self.Ts, hx=hx, fx=_fx_single, points=pts)
        self.kf.Q, self.kf.R = self.Q.copy(), self.R.copy()
        self.kf.x = np.zeros(self.nz)
        self.kf.P = self.P0.copy()

    def update(self, j: int, meas: Measurement, u_prev: np.ndarray) -> np.ndarray:
        if self.opts.impl == "compiled":
            ys, tick0 = None, 0
            if self.opts.update_rate == "encoder" and meas.samples_y is not None:
                ys, tick0 = meas.samples_y, int(round(meas.samples_t[0] / self.fine.dt))
            self._xhat = self.kf.update(j, meas.y, u_prev, ys, tick0)
            self.j = j
            return self._xhat
        ref = self.ref
        last = len(ref.t) - 1
        if self.opts.update_rate == "encoder" and self.j >= 0 and meas.samples_y is not None:
            return self._update_encoder_rate(j, meas, u_prev)
        if self.j >= 0:
            k0, k1 = min(self.j, last), min(j, last)
            self.kf.predict(
                p=self.p,
                xs0=ref.x_star[k0],
                xs1=ref.x_star[k1],
                u=np.asarray(u_prev, float),
                h=self.Ts / self.opts.n_sub,
                n_sub=self.opts.n_sub,
            )
        else:  # first sample: correct the initial guess, from sigma points of (x0, P0)
            self.kf.sigmas_f = self.kf.points_fn.sigma_points(self.kf.x, self.kf.P)
        k = min(j, last)
        self._correct(np.asarray(meas.y, float) - ref.theta_m[k])
        P = self.kf.P
        self.kf.P = 0.5 * (P + P.T)  # symmetric by construction, kept so against round-off
        self.j = j
        self._xhat = ref.x_star[k] + self.kf.x[: self.nx]
        return self._xhat

    def _update_encoder_rate(self, j: int, meas: Measurement, u_prev: np.ndarray) -> np.ndarray:
        """Predict one plant step (one RK4 step, ``Q`` of that step) and update, for every latched sample."""
        fine = self.fine
        last = len(fine.t) - 1
        ticks = np.minimum(np.rint(np.asarray(meas.samples_t) / fine.dt).astype(np.int64), last)
        prev = np.concatenate([[max(ticks[0] - 1, 0)], ticks])
        u = np.asarray(u_prev, float)
        ys = np.asarray(meas.samples_y, float)
        kf = self.kf
        for m in range(len(ticks)):
            kf.Q = self.Q_fine
            kf.predict(p=self.p, xs0=fine.x_star[prev[m]], xs1=fine.x_star[prev[m + 1]], u=u, h=fine.dt, n_sub=1)
            self._correct(ys[m] - fine.theta_m[ticks[m]])
            kf.P = 0.5 * (kf.P + kf.P.T)
        self.j = j
        self._xhat = fine.x_star[ticks[-1]] + kf.x[:8]
        return self._xhat

    def _correct(self, z: np.ndarray) -> None:
        """The measurement update: filterpy's point update, or both codes as intervals."""
        kf = self.kf
        if self.opts.measurement == "interval":  # the C's equations in numpy, on filterpy's x and P
            interval_update_numpy(kf.x, kf.P, z, resolutions(self.opts, self.K), self.K)
        else:
            kf.update(z)

    @property
    def disturbance(self) -> np.ndarray:
        return self.kf.x[self.nx : self.nx + self.K].copy()

    def info(self) -> dict:
        info = {"xhat": self._xhat.copy(), "dist": self.kf.x[self.nx : self.nx + self.K].copy()}
        o = self.opts
        if o.estimate_friction:  # the estimated Coulomb levels themselves [N m]
            i = o.friction_index
            info["friction"] = np.maximum(np.array(self.p.F_c[:]) + self.kf.x[i : i + 2], 0.0)
        if o.estimate_payload:  # [kg]
            info["payload"] = max(self.params.M_L + self.kf.x[self.payload_index], 0.0)
        mu = getattr(self.kf, "mode_p", None)
        if mu is not None:  # the IMM: each motor's probability of being held (mode index bit m holds motor m)
            info["held"] = np.array([mu[1] + mu[3], mu[2] + mu[3]])
        return info
