"""The fit: the commissioning loop simulated on the controller's process model against what the plant recorded.

Why this loss. The experiments run in closed loop, so the fit simulates that closed loop
(:func:`controller.closed_loop.simulate_loop`: the same LTI, excitation and amplifier clip) rather than
replaying the recorded commands open loop, where a motor with friction integrates every error. The model's
encoders give their expected value, the angle itself: a quantised model loop is a piecewise-constant
function of the parameters (a count flips at some value), which stalls a gradient fit, while the recorded
counts differ from the expected value by at most half a code, a noise the loss averages. The residuals are
the motor angles in counts and the commands, moving-averaged over 2 ms (the raw command alternates between
the motors every step) and taken every 1 ms, each divided by its noise level so that neither dominates.

Intervals: the Gauss-Newton covariance ``s^2 (J'J)^-1`` at the optimum, widened by the residuals'
integrated autocorrelation time (consecutive residuals are not independent samples), then +-1.96 sigma.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from controller.closed_loop import simulate_loop
from controller.model import ScaraParams
from controller.ukf_model import process_model

__all__ = ["Experiment", "FitResult", "fit", "simulate", "averaged", "reference_scale", "default_bounds"]

_AVERAGE = 2.0e-3  # [s] moving average of the command residual
_EVERY = 1.0e-3  # [s] residuals taken this often
_SIGMA_U = 3.0e-3  # [V] command noise level: what the encoder's half code leaves after the average
_SIGMA_Y = 1.0  # [counts] angle noise level


@dataclass
class Experiment:
    """One experiment's data with what simulating its loop needs."""

    name: str
    dt: float
    y: np.ndarray  # recorded encoder angles [rad] (n, 2)
    u: np.ndarray  # recorded commands [V] (n, 2)
    lti: object  # the experiment's LtiController, on its reference
    x0: np.ndarray  # the start state x*(0)
    exc: np.ndarray  # the excitation (n, 2) [V]
    q: float  # encoder code [rad]
    zero_offset: float

    @property
    def n(self) -> int:
        return len(self.y)


@dataclass
class FitResult:
    """One fit: per parameter (``names``) the estimate, its standard deviation and 95 % interval, the nominal
    value; the correlation matrix (in ``names`` order); per experiment the RMS residual of the angles
    [counts] and the commands [V] at the estimate and at the nominal model; the simulations it took."""

    names: list[str]
    estimate: dict[str, float]
    sigma: dict[str, float]  # standard deviations
    interval: dict[str, tuple[float, float]]  # 95 %
    correlation: np.ndarray
    nominal: dict[str, float]
    residual_rms: dict[str, dict[str, float]]  # per experiment: y [counts], u [V], at the estimate and nominal
    evaluations: int
    seconds: float
    status: str
    autocorrelation_time: float
    history: list = field(default_factory=list)


def reference_scale(name: str, nominal: ScaraParams) -> float:
    """The unit each parameter is fitted in (its nominal value; the payload in 0.15 kg)."""
    v = getattr(nominal, name)
    return 0.15 if name == "M_L" or v == 0 else abs(v)


def default_bounds(name: str, nominal: ScaraParams) -> tuple[float, float]:
    if name == "M_L":
        return 0.0, 2.0
    if name == "stiction_ratio":
        return 1.0, 3.0
    v = getattr(nominal, name)
    return 0.1 * v, 10.0 * v


def simulate(p: np.ndarray, e: Experiment, sub_steps: int = 20) -> tuple[np.ndarray, np.ndarray, int]:
    """The experiment's loop on the model ``p`` (:func:`controller.ukf_model.process_model`): ``y``, ``u``, steps."""
    return simulate_loop(p, e.lti, e.x0, e.n, e.dt, sub_steps, e.q, e.zero_offset, e.exc, quantise=False)


def _residual(p: np.ndarray, e: Experiment, sub_steps: int) -> tuple[np.ndarray, np.ndarray]:
    y, u, done = simulate(p, e, sub_steps)
    if done < e.n:  # the model diverged: a large, finite residual steers the fit back
        y[done:], u[done:] = 1e3, 1e3
    every = max(1, round(_EVERY / e.dt))
    du = averaged(u - e.u, e.dt)
    return ((y - e.y) / e.q)[::every] / _SIGMA_Y, du[::every] / _SIGMA_U


def averaged(u: np.ndarray, dt: float) -> np.ndarray:
    """Each column of ``u`` (sampled every ``dt``) moving-averaged over 2 ms: a command as the loss sees it."""
    width = max(1, round(_AVERAGE / dt))
    k = np.ones(width) / width
    return np.column_stack([np.convolve(u[:, i], k, "same") for i in range(u.shape[1])])


def _params(names, x, scale, nominal: ScaraParams) -> ScaraParams:
    return nominal.replace(**{n: float(v * s) for n, v, s in zip(names, x, scale, strict=True)})


def fit(
    experiments: list[Experiment],
    names: list[str],
    nominal: ScaraParams,
    bounds: dict[str, tuple[float, float]] | None = None,
    sub_steps: int = 20,
    progress=None,
) -> FitResult:
    """Fit ``names`` of the process model (Karnopp friction) to the experiments, from ``nominal``.

    ``progress(evaluations, cost)`` is called after each simulation of every experiment.
    """
    from scipy.optimize import least_squares

    bounds = bounds or {}
    scale = np.array([reference_scale(n, nominal) for n in names])
    lo = np.array([bounds.get(n, default_bounds(n, nominal))[0] for n in names]) / scale
    hi = np.array([bounds.get(n, default_bounds(n, nominal))[1] for n in names]) / scale
    x0 = np.clip(np.array([getattr(nominal, n) for n in names]) / scale, lo, hi)
    x0 = np.where(x0 <= lo, lo + 1e-3 * (hi - lo), x0)  # strictly inside, as the trust region needs
    count = [0]
    history: list = []

    # the experiments' loops are independent C calls that release the GIL: one thread each, on the cores there
    # are (each experiment has its own LTI workspace; the result does not depend on the threads)
    pool = ThreadPoolExecutor(max_workers=max(1, min(len(experiments), _cores())))

    def residuals(x):
        p = process_model(_params(names, x, scale, nominal), friction="karnopp")
        parts = []
        for ry, ru in pool.map(lambda e: _residual(p, e, sub_steps), experiments):
            parts.extend((ry.ravel(), ru.ravel()))
        r = np.concatenate(parts)
        count[0] += 1
        cost = 0.5 * float(r @ r)
        history.append((count[0], cost))
        if progress is not None:
            progress(count[0], cost)
        return r

    t0 = time.perf_counter()
    try:
        sol = least_squares(residuals, x0, bounds=(lo, hi), diff_step=1e-3, x_scale="jac", xtol=1e-8, ftol=1e-8)
    finally:
        pool.shutdown()
    est = sol.x * scale
    J = sol.jac
    m, n = len(sol.fun), len(names)
    s2 = float(sol.fun @ sol.fun) / max(m - n, 1)
    p_est = process_model(_params(names, sol.x, scale, nominal), friction="karnopp")
    p_nom = process_model(nominal, friction="karnopp")
    at_estimate = [_residual(p_est, e, sub_steps) for e in experiments]  # the blocks of sol.fun
    tau = _autocorrelation_time(at_estimate)
    try:
        cov_x = s2 * tau * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov_x = np.full((n, n), np.inf)
    sd = np.sqrt(np.clip(np.diag(cov_x), 0, None)) * scale
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.sqrt(np.diag(cov_x))
        corr = cov_x / np.outer(d, d)
    rms = {}
    for e, estimate in zip(experiments, at_estimate, strict=True):
        rms[e.name] = {}
        for label, (ry, ru) in (("estimate", estimate), ("nominal", _residual(p_nom, e, sub_steps))):
            rms[e.name][label] = {
                "y_counts": float(np.sqrt(np.mean((ry * _SIGMA_Y) ** 2))),
                "u_V": float(np.sqrt(np.mean((ru * _SIGMA_U) ** 2))),
            }
    return FitResult(
        names=list(names),
        estimate={k: float(v) for k, v in zip(names, est, strict=True)},
        sigma={k: float(v) for k, v in zip(names, sd, strict=True)},
        interval={k: (float(v - 1.96 * s), float(v + 1.96 * s)) for k, v, s in zip(names, est, sd, strict=True)},
        correlation=corr,
        nominal={k: float(getattr(nominal, k)) for k in names},
        residual_rms=rms,
        evaluations=count[0],
        seconds=time.perf_counter() - t0,
        status=str(sol.message),
        autocorrelation_time=tau,
        history=history,
    )


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _autocorrelation_time(blocks: list[tuple[np.ndarray, np.ndarray]]) -> float:
    """Integrated autocorrelation time of the residuals (1 for white ones): per experiment's angle and command
    blocks and per motor, averaged by length."""
    taus, weights = [], []
    for pair in blocks:
        for block in pair:
            for c in range(block.shape[1]):
                taus.append(_tau(block[:, c]))
                weights.append(len(block))
    return float(np.average(taus, weights=weights)) if taus else 1.0


def _tau(x: np.ndarray, max_lag: int = 200) -> float:
    x = x - x.mean()
    v = float(x @ x)
    if v == 0.0:
        return 1.0
    tau = 1.0
    for k in range(1, min(max_lag, len(x) - 1)):
        rho = float(x[:-k] @ x[k:]) / v
        if rho < 0.05:
            break
        tau += 2.0 * rho
    return tau
