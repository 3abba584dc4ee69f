"""filterpy's UKF equations in the controller's C library (``estimator.ukf.impl: compiled``, ``csrc/ukf.c``).

The same steps as ``filterpy.kalman.UnscentedKalmanFilter`` 2.0 with
``MerweScaledSigmaPoints`` and scipy's upper Cholesky factor, in the same
order: sigma points ``x +- rows of chol((lambda + n) P)``, propagation,
unscented transform plus ``Q``, sigma points redrawn from the prior, the
measurement transform, the gain ``Pxz S^-1`` and ``P - K S K'``. Checked
against filterpy to 1e-9 on recorded data (tests). The workspace is
allocated once; a step allocates nothing.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .clib import library

__all__ = ["CompiledUKF", "MerwePoints", "interval_pair"]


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


def _c(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def interval_pair(x: np.ndarray, P: np.ndarray, z, q: float) -> None:
    """Both motors' codes as intervals, in place on ``x`` and ``P`` (C-contiguous float64): moment matching of
    the prior truncated to each code, one after the other; then each measured angle is kept inside its code."""
    z = _c(z)
    library().ukf_interval_pair(x.ctypes.data, P.ctypes.data, x.shape[0], z.ctypes.data, float(q))


class CompiledUKF:
    """The C library's UKF steps one by one, on ``x`` and ``P`` held here (the estimator's sample runs them in C,
    :mod:`controller.cest`); for checking the kernels against recorded answers."""

    def __init__(self, points, Q: np.ndarray, R: np.ndarray) -> None:
        n = points.n
        self.lib = library()
        self.Wm, self.Wc = _c(points.Wm), _c(points.Wc)
        lam = points.alpha**2 * (n + points.kappa) - n
        self.scale = lam + n
        self.Q, self.R = _c(Q), _c(R)
        size = self.lib.ukf_size(n)
        if size == 0:
            raise ValueError(f"UKF: state dimension {n} out of range")
        self._work = ctypes.create_string_buffer(size + 8)
        self.work = (ctypes.addressof(self._work) + 7) & ~7
        self.lib.ukf_init(self.work, n, self.Wm.ctypes.data, self.Wc.ctypes.data, float(self.scale), self.R.ctypes.data)
        self.x = np.zeros(n)
        self.P = np.eye(n)

    def _state(self) -> tuple[int, int]:
        self.x = _c(self.x)
        self.P = _c(self.P)
        return self.x.ctypes.data, self.P.ctypes.data

    @staticmethod
    def _check(status: int) -> None:
        if status != 0:
            raise np.linalg.LinAlgError("UKF: the covariance is not positive definite")

    def predict(self, p, xs0, xs1, u, h, n_sub) -> None:
        x, P = self._state()
        xs0, xs1, u = _c(xs0), _c(xs1), _c(u)
        self._check(
            self.lib.ukf_predict(
                self.work,
                x,
                P,
                self.Q.ctypes.data,
                ctypes.byref(p),
                xs0.ctypes.data,
                xs1.ctypes.data,
                u.ctypes.data,
                float(h),
                int(n_sub),
            )  # fmt: skip
        )

    def prime(self) -> None:
        """Sigma points of the current ``(x, P)``, for an update without a predict before it."""
        self._check(self.lib.ukf_prime(self.work, *self._state()))

    def update(self, z) -> None:
        z = _c(z)
        self._check(self.lib.ukf_update(self.work, *self._state(), z.ctypes.data))

    def interval(self, z, q) -> None:
        """Both motors' codes as intervals (:func:`interval_pair`) instead of point measurements."""
        self._state()
        interval_pair(self.x, self.P, z, q)

    def encoder_steps(self, Q, p, xs, thm, u, h, ys, q=0.0, interval=False) -> None:
        """One predict and update per latched sample (``xs``: the reference before and at each sample)."""
        x, P = self._state()
        Q, xs, thm, u, ys = _c(Q), _c(xs), _c(thm), _c(u), _c(ys)
        self._check(
            self.lib.ukf_encoder_steps(
                self.work,
                x,
                P,
                Q.ctypes.data,
                ctypes.byref(p),
                xs.ctypes.data,
                thm.ctypes.data,
                u.ctypes.data,
                float(h),
                ys.ctypes.data,
                ys.shape[0],
                float(q),
                int(bool(interval)),
            )  # fmt: skip
        )
