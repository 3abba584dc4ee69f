"""filterpy's UKF equations, compiled (``estimator.ukf.impl: compiled``).

The same steps as ``filterpy.kalman.UnscentedKalmanFilter`` 2.0 with
``MerweScaledSigmaPoints`` and scipy's upper Cholesky factor, in the same
order: sigma points ``x +- rows of chol((lambda + n) P)``, propagation,
unscented transform plus ``Q``, sigma points redrawn from the prior, the
measurement transform, the gain ``Pxz S^-1`` and ``P - K S K'``. Checked
against filterpy to 1e-9 on recorded data (tests). Buffers are allocated
once; a step allocates nothing in Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .ukf_model import propagate_batch

__all__ = ["CompiledUKF", "MerwePoints"]


class MerwePoints:
    """The weights of filterpy's ``MerweScaledSigmaPoints``, computed as it does (bit for bit, tested),
    so that the compiled path does not import filterpy (which imports ``scipy.stats``: about 1 s)."""

    def __init__(self, n: int, alpha: float, beta: float, kappa: float) -> None:
        self.n, self.alpha, self.beta, self.kappa = n, alpha, beta, kappa
        lambda_ = alpha**2 * (n + kappa) - n
        c = 0.5 / (n + lambda_)
        self.Wc = np.full(2 * n + 1, c)
        self.Wm = np.full(2 * n + 1, c)
        self.Wc[0] = lambda_ / (n + lambda_) + (1 - alpha**2 + beta)
        self.Wm[0] = lambda_ / (n + lambda_)


@njit(cache=True, inline="always")
def _sigma_points(x, P, scale, out):
    n = x.shape[0]
    L = np.linalg.cholesky(scale * P)  # lower; scipy's upper factor U = L.T, so U[k] = L[:, k]
    for i in range(n):
        out[0, i] = x[i]
    for k in range(n):
        for i in range(n):
            out[k + 1, i] = x[i] + L[i, k]
            out[n + k + 1, i] = x[i] - L[i, k]


@njit(cache=True, inline="always")
def _transform(sig, Wm, Wc, noise, mean, cov):
    m, n = sig.shape
    for i in range(n):
        s = 0.0
        for r in range(m):
            s += Wm[r] * sig[r, i]
        mean[i] = s
    for i in range(n):
        for j in range(n):
            s = 0.0
            for r in range(m):
                s += (sig[r, i] - mean[i]) * Wc[r] * (sig[r, j] - mean[j])
            cov[i, j] = s + noise[i, j]


@njit(cache=True, inline="always")
def _predict(x, P, Q, Wm, Wc, scale, p, xs0, xs1, u, h, n_sub, sig, sig_f):
    _sigma_points(x, P, scale, sig)
    propagate_batch(p, sig, xs0, xs1, u, h, n_sub, sig_f)
    _transform(sig_f, Wm, Wc, Q, x, P)
    _sigma_points(x, P, scale, sig_f)  # filterpy redraws the sigma points from the prior


@njit(cache=True, inline="always")
def _update(x, P, R, Wm, Wc, sig_f, z):
    m, n = sig_f.shape
    sig_h = np.empty((m, 2))
    for r in range(m):
        sig_h[r, 0] = sig_f[r, 2]
        sig_h[r, 1] = sig_f[r, 3]
    zp = np.empty(2)
    S = np.empty((2, 2))
    _transform(sig_h, Wm, Wc, R, zp, S)
    SI = np.linalg.inv(S)
    Pxz = np.zeros((n, 2))
    for r in range(m):
        for i in range(n):
            dx = sig_f[r, i] - x[i]
            for c in range(2):
                Pxz[i, c] += Wc[r] * dx * (sig_h[r, c] - zp[c])
    K = Pxz @ SI
    y0 = z[0] - zp[0]
    y1 = z[1] - zp[1]
    for i in range(n):
        x[i] += K[i, 0] * y0 + K[i, 1] * y1
    KSK = K @ (S @ K.T)
    for i in range(n):
        for j in range(n):
            P[i, j] -= KSK[i, j]


@njit(cache=True, inline="always")
def interval_update(x, P, i, lo, hi):
    """The motor angle ``x[i]`` is known to lie in ``[lo, hi]`` (its encoder code): moment matching.

    The measurement selects a state component, so the UKF's predicted measurement moments are
    ``x[i]`` and ``P[i, i]`` exactly. The prior's marginal truncated to the code has mean ``m`` and
    variance ``v``; the state follows linearly: ``x += P[:, i] (m - x[i]) / s2``,
    ``P -= P[:, i] P[i, :] (s2 - v) / s2^2``. The posterior ``x[i]`` is ``m``, inside the code.
    """
    n = x.shape[0]
    s2 = P[i, i]
    s = math.sqrt(s2)
    mu = x[i]
    a = (lo - mu) / s
    b = (hi - mu) / s
    Z = 0.5 * (math.erf(b / math.sqrt(2.0)) - math.erf(a / math.sqrt(2.0)))
    if Z < 1e-12 or not (s2 > 0.0):
        # the prior puts (almost) nothing in the code: a point update at its centre, variance q^2/12
        r = (hi - lo) ** 2 / 12.0
        g = 1.0 / (s2 + r)
        dm = 0.5 * (lo + hi) - mu
        col = P[:, i].copy()
        for k in range(n):
            x[k] += col[k] * g * dm
        for k in range(n):
            for l in range(n):
                P[k, l] -= col[k] * col[l] * g
        return
    pa = math.exp(-0.5 * a * a) / math.sqrt(2.0 * math.pi)
    pb = math.exp(-0.5 * b * b) / math.sqrt(2.0 * math.pi)
    ratio = (pa - pb) / Z
    m = mu + s * ratio
    va = a * pa if math.isfinite(a) else 0.0
    vb = b * pb if math.isfinite(b) else 0.0
    v = s2 * (1.0 + (va - vb) / Z - ratio * ratio)
    if v < 0.0:
        v = 0.0
    col = P[:, i].copy()
    for k in range(n):
        x[k] += col[k] * (m - mu) / s2
    x[i] = min(max(x[i], lo), hi)  # round-off only: the truncated mean is inside the code
    c = (s2 - v) / (s2 * s2)
    for k in range(n):
        for l in range(n):
            P[k, l] -= col[k] * col[l] * c


@njit(cache=True, inline="always")
def interval_pair(x, P, z, q):
    """Both motors' codes, one after the other; then each measured angle is kept inside its code
    (the second update moves the first angle through their correlation, and the encoder is right)."""
    interval_update(x, P, 2, z[0] - 0.5 * q, z[0] + 0.5 * q)
    interval_update(x, P, 3, z[1] - 0.5 * q, z[1] + 0.5 * q)
    for m in range(2):
        x[2 + m] = min(max(x[2 + m], z[m] - 0.5 * q), z[m] + 0.5 * q)


@njit(cache=True)
def _encoder_steps(x, P, Q, R, Wm, Wc, scale, p, xs, thm, u, h, ys, sig, sig_f, q, interval):
    """Predict one step and update, for each latched sample, as the filterpy loop does."""
    n = x.shape[0]
    z = np.empty(2)
    for m in range(ys.shape[0]):
        _predict(x, P, Q, Wm, Wc, scale, p, xs[m], xs[m + 1], u, h, 1, sig, sig_f)
        z[0] = ys[m, 0] - thm[m, 0]
        z[1] = ys[m, 1] - thm[m, 1]
        if interval:
            interval_pair(x, P, z, q)
        else:
            _update(x, P, R, Wm, Wc, sig_f, z)
        for i in range(n):  # 0.5 (P + P'), as the estimator does after every update
            for k in range(i + 1, n):
                s = 0.5 * (P[i, k] + P[k, i])
                P[i, k] = s
                P[k, i] = s


class CompiledUKF:
    """Drop-in for the parts of filterpy's UKF that :class:`~controller.ukf.UkfEstimator` uses."""

    def __init__(self, points, Q: np.ndarray, R: np.ndarray) -> None:
        n = points.n
        self.Wm, self.Wc = points.Wm.copy(), points.Wc.copy()
        lam = points.alpha**2 * (n + points.kappa) - n
        self.scale = lam + n
        self.Q, self.R = np.ascontiguousarray(Q), np.ascontiguousarray(R)
        self.x = np.zeros(n)
        self.P = np.eye(n)
        self.sig = np.empty((2 * n + 1, n))
        self.sigmas_f = np.empty((2 * n + 1, n))

    def predict(self, p, xs0, xs1, u, h, n_sub) -> None:
        self.x = np.ascontiguousarray(self.x, dtype=np.float64)
        self.P = np.ascontiguousarray(self.P, dtype=np.float64)
        _predict(
            self.x, self.P, self.Q, self.Wm, self.Wc, self.scale, p, xs0, xs1, u, h, n_sub, self.sig, self.sigmas_f
        )

    def prime(self) -> None:
        """Sigma points of the current ``(x, P)``, for an update without a predict before it."""
        _sigma_points(self.x, self.P, self.scale, self.sigmas_f)

    def update(self, z) -> None:
        _update(self.x, self.P, self.R, self.Wm, self.Wc, self.sigmas_f, np.asarray(z, dtype=np.float64))

    def interval(self, z, q) -> None:
        """Both motors' codes as intervals (:func:`interval_update`) instead of point measurements."""
        self.x = np.ascontiguousarray(self.x, dtype=np.float64)
        self.P = np.ascontiguousarray(self.P, dtype=np.float64)
        interval_pair(self.x, self.P, np.asarray(z, dtype=np.float64), q)

    def encoder_steps(self, Q, p, xs, thm, u, h, ys, q=0.0, interval=False) -> None:
        """One predict and update per latched sample (``xs``: the reference before and at each sample)."""
        self.x = np.ascontiguousarray(self.x, dtype=np.float64)
        self.P = np.ascontiguousarray(self.P, dtype=np.float64)
        c = np.ascontiguousarray
        _encoder_steps(
            self.x, self.P, c(Q), self.R, self.Wm, self.Wc, self.scale, p, c(xs), c(thm), u, h, c(ys), self.sig,
            self.sigmas_f, q, interval,
        )  # fmt: skip
