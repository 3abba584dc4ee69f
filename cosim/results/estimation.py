"""What the estimator gets wrong, and when: its error against the motors' stick-slip, from a run's results.

A co-simulation knows the truth, so each estimate's error is there at every controller sample. The MPC
drives its *estimate* onto the reference, so in a standstill window the load's true error is, to first order,
the error the estimate alone puts on the load: ``|p(theta_hat) - p(theta)|``, ``p`` the load's position from
the arm angles. Where the two agree, the estimator explains the miss; where the true error is larger, the
control does not reach what it sees.

Each motor's mode comes from its true velocity: **stuck** at exactly zero (the plant's stiction holds it),
else **sliding**. The events are the changes of mode (*stick*, *breakaway*) and the sign changes of the
velocity while it slides (*reversal*).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .metrics import sample_rows

__all__ = ["MotorEvents", "WindowDiagnosis", "motor_events", "diagnose_window", "estimate_load_error"]


@dataclass
class MotorEvents:
    """One motor's modes at the samples (``stuck``) and its events: times [s] of each kind."""

    stuck: np.ndarray
    stick: np.ndarray
    breakaway: np.ndarray
    reversal: np.ndarray

    def last_before(self, t: float) -> tuple[str, float] | None:
        """The last event at or before ``t``: its kind and time."""
        best = None
        for kind in ("stick", "breakaway", "reversal"):
            ts = getattr(self, kind)
            ts = ts[ts <= t]
            if len(ts) and (best is None or ts[-1] > best[1]):
                best = (kind, float(ts[-1]))
        return best


def motor_events(t: np.ndarray, velocity: np.ndarray) -> MotorEvents:
    """The modes and events of one motor from its true velocity at the samples ``t``."""
    t, v = np.asarray(t, dtype=float), np.asarray(velocity, dtype=float)
    stuck = v == 0.0
    change = np.flatnonzero(stuck[1:] != stuck[:-1]) + 1
    stick = t[change[stuck[change]]]
    breakaway = t[change[~stuck[change]]]
    s = np.sign(v)
    sliding = ~stuck[1:] & ~stuck[:-1]
    reversal = t[np.flatnonzero(sliding & (s[1:] * s[:-1] < 0)) + 1]
    return MotorEvents(stuck, stick, breakaway, reversal)


def estimate_load_error(theta_hat: np.ndarray, theta: np.ndarray, L: float, E: float) -> np.ndarray:
    """``|p(theta_hat) - p(theta)|`` [m]: the load error the arm angles' estimate error alone makes (rows of
    ``(theta1, theta2)``)."""
    from controller.model import load_position

    xh, yh = load_position(theta_hat[:, 0], theta_hat[:, 1], L, E)
    x, y = load_position(theta[:, 0], theta[:, 1], L, E)
    return np.hypot(xh - x, yh - y)


@dataclass
class WindowDiagnosis:
    """One standstill window of one run: the true worst error, what the estimate explains, and the motors.

    ``e_abs_max`` and ``e_est_at_worst`` [m]: the true load error at its worst sample and the estimate's load
    error there; ``e_est_max`` the estimate's worst over the window; ``t_worst`` [s]; per motor ``stuck``
    (fraction of the window held by stiction), ``mode_at_worst`` and ``last_event`` (kind and time [s] of its
    last event before the worst sample); ``by_mode``: the estimate's mean load error [m] in the window while
    both motors are stuck, one is, neither is (absent where the window has no such sample); ``breakaways``,
    ``u_rms`` and ``arm_rate_rms`` per motor: how often it broke loose, how hard it was pushed, how much the
    arm rang. A run without estimates (the LTI, full state) has NaN for the estimate's figures."""

    name: str
    window: tuple[float, float]
    e_abs_max: float
    t_worst: float
    e_est_at_worst: float
    e_est_max: float
    stuck: list[float]
    mode_at_worst: list[str]
    last_event: list[tuple[str, float] | None]
    by_mode: dict[str, float] = field(default_factory=dict)
    breakaways: list[int] = field(default_factory=list)  # per motor, in the window
    u_rms: list[float] = field(default_factory=list)  # per motor, its command's RMS in the window [V]
    arm_rate_rms: list[float] = field(default_factory=list)  # per joint, the arm's true rate RMS [rad/s]: ringing


def diagnose_window(run, name: str, window: tuple[float, float]) -> WindowDiagnosis:
    """:class:`WindowDiagnosis` of ``run`` (a :class:`cosim.Run`) over ``window`` [s], named ``name``."""
    ts, ctrl = run.timeseries, run.controller
    if "t" not in ctrl.columns or len(ctrl) == 0:
        raise ValueError(f"{run.name}: the run has no controller table")
    params = run.scenario.get("plant", {}).get("parameters", {})
    from controller.model import ScaraParams

    L, E = params.get("L", ScaraParams().L), params.get("E", ScaraParams().E)
    tc = ctrl["t"].to_numpy()
    rows = sample_rows(ts, tc)
    theta = ts[["theta1", "theta2"]].to_numpy()[rows]
    if "xhat_0" in ctrl.columns:
        e_est = estimate_load_error(ctrl[["xhat_0", "xhat_1"]].to_numpy(), theta, L, E)
    else:
        e_est = np.full(len(tc), np.nan)
    e_abs = ts["e_abs"].to_numpy()[rows]
    events = [motor_events(tc, ts[f"dtheta_m{m + 1}"].to_numpy()[rows]) for m in range(2)]
    inside = (tc >= window[0]) & (tc <= window[1])
    k = np.flatnonzero(inside)[np.argmax(e_abs[inside])]
    n_stuck = sum(ev.stuck.astype(int) for ev in events)
    by_mode = {}
    for label, count in (("both stuck", 2), ("one stuck", 1), ("both sliding", 0)):
        sel = inside & (n_stuck == count)
        if sel.any() and not np.isnan(e_est).all():
            by_mode[label] = float(e_est[sel].mean())
    fine = ts["t"].between(*window).to_numpy()  # the plant's samples: commands and ringing at their own rate
    u = ts[["u1", "u2"]].to_numpy()[fine]
    rate = ts[["dtheta1", "dtheta2"]].to_numpy()[fine]
    breakaways = [int(np.sum((ev.breakaway >= window[0]) & (ev.breakaway <= window[1]))) for ev in events]
    return WindowDiagnosis(
        name, (float(window[0]), float(window[1])), float(e_abs[k]), float(tc[k]), float(e_est[k]),
        float(np.max(e_est[inside])), [float(ev.stuck[inside].mean()) for ev in events],
        ["stuck" if ev.stuck[k] else "sliding" for ev in events], [ev.last_before(tc[k]) for ev in events], by_mode,
        breakaways, np.sqrt(np.mean(u**2, axis=0)).tolist(), np.sqrt(np.mean(rate**2, axis=0)).tolist(),
    )  # fmt: skip
