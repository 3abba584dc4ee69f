"""Tracking errors and spec verdicts (paper eqs. 5-7, docs/model.md, Errors and specs).

Errors come from the plant's TRUE arm angles, never from estimates, with the
geometry (``L``, ``E``) of the scenario's nominal model.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "flat_metrics",
    "load_errors",
    "SpecResult",
    "evaluate_specs",
    "count_switches",
    "amplifier_figures",
    "sample_rows",
    "motor_moving_fraction",
    "at_bound_fraction",
]


def load_errors(theta1, theta2, theta1_ref, theta2_ref, L: float, E: float) -> dict[str, np.ndarray]:
    """Load positions (the model's kinematics, :func:`controller.model.load_position`) and the line and absolute
    errors.

    Returns a dict with ``x_load, y_load, x_load_ref, y_load_ref, e_line, e_abs`` [m].
    """
    from controller.model import load_position

    x, y = load_position(theta1, theta2, L, E)
    xr, yr = load_position(theta1_ref, theta2_ref, L, E)
    return {"x_load": x, "y_load": y, "x_load_ref": xr, "y_load_ref": yr, **_plane_errors(x, y, xr, yr)}


def _plane_errors(x, y, xr, yr) -> dict[str, np.ndarray]:
    """The line error (signed distance from the reference's radial line) and the absolute error in the plane."""
    return {"e_line": (y * xr - x * yr) / np.sqrt(xr**2 + yr**2), "e_abs": np.hypot(xr - x, yr - y)}


def pose_errors4(x: np.ndarray, x_ref: np.ndarray, L: float, E: float) -> dict[str, np.ndarray]:
    """The four-axis machine's load: its position (the hand's angle included), the line and absolute errors in
    the plane as :func:`load_errors`, the height error ``e_z`` [m] and the hand's angle error ``e_hand`` [rad]."""
    from controller.model import load_pose4

    p, r = load_pose4(x, L, E), load_pose4(x_ref, L, E)
    xr, yr = r[:, 0], r[:, 1]
    out = {"x_load": p[:, 0], "y_load": p[:, 1], "x_load_ref": xr, "y_load_ref": yr}
    out.update(_plane_errors(p[:, 0], p[:, 1], xr, yr))
    out["z_load"], out["z_load_ref"], out["e_z"] = p[:, 2], r[:, 2], p[:, 2] - r[:, 2]
    out["hand_angle"], out["hand_angle_ref"], out["e_hand"] = p[:, 3], r[:, 3], p[:, 3] - r[:, 3]
    return out


@dataclass
class SpecResult:
    name: str
    signal: str
    value: float | None
    limit: float
    passed: bool | None
    skipped: bool
    window: list[float] | None
    at_t: float | None  # time of the worst sample

    @property
    def unit(self) -> str:
        return SIGNAL_UNITS[self.signal]

    def as_dict(self) -> dict:
        return {**asdict(self), "unit": self.unit}


SIGNAL_UNITS = {"e_line": "m", "e_abs": "m", "e_z": "m", "e_hand": "rad"}  # what a spec may bound, and in what


def _in_window(t: np.ndarray, a: float, b: float) -> np.ndarray:
    return (t >= a - 1e-12) & (t <= b + 1e-12)


def evaluate_specs(specs, t: np.ndarray, signals: dict[str, np.ndarray], t_end: float) -> list[SpecResult]:
    """Evaluate each spec over its window of the recorded run.

    A spec whose window lies outside ``[0, t_end]`` (the run ended before it,
    or was aborted) is ``skipped``: neither passed nor failed. A window that
    the run covers only in part is evaluated on the part it covers only if
    the run completed (``t_end`` equals the planned duration); callers pass the
    time actually recorded.
    """
    out = []
    for spec in specs:
        sig = signals[spec.signal]
        if spec.span is None:
            mask = np.ones(t.shape, dtype=bool)
            window = None
        else:
            a, b = spec.span
            window = [float(a), float(b)]
            mask = _in_window(t, a, b)
            if b > t_end + 1e-12:
                mask[:] = False
        if not mask.any():
            out.append(SpecResult(spec.name, spec.signal, None, spec.limit, None, True, window, None))
            continue
        vals = np.abs(sig[mask]) if spec.abs_max is not None else sig[mask]
        i = int(np.argmax(vals))
        value = float(vals[i])
        out.append(
            SpecResult(
                spec.name, spec.signal, value, spec.limit, bool(value <= spec.limit), False, window, float(t[mask][i])
            )
        )
    return out


def numbered(ts, prefix: str) -> list[str]:
    """The columns ``prefix1 .. prefixK`` of a time series, in motor order (``u`` gives ``u1 .. uK``)."""
    out, m = [], 1
    while f"{prefix}{m}" in ts:  # a DataFrame's columns or a mapping's keys
        out.append(f"{prefix}{m}")
        m += 1
    return out


def sample_rows(ts, t) -> np.ndarray:
    """The time series' rows (plant steps) at the times ``t`` [s], such as the controller's samples."""
    tt = np.asarray(ts["t"], dtype=float)
    dt = float(tt[1] - tt[0]) if len(tt) > 1 else 1.0
    return np.clip(np.rint(np.asarray(t, dtype=float) / dt).astype(int), 0, len(tt) - 1)


def input_columns(ts) -> list[str]:
    """The commands' columns ``u1 .. uK``."""
    return numbered(ts, "u")


def count_switches(pattern: np.ndarray) -> int:
    """Changes of the service pattern between consecutive controller samples."""
    s = np.asarray(pattern, dtype=float)
    s = s[np.isfinite(s)]
    return int(np.count_nonzero(np.diff(s) != 0)) if s.size > 1 else 0


def amplifier_figures(ts, topology, ratio: int, rate_hz: float) -> dict[str, list[float | None]]:
    """Per amplifier (in the order of ``controller.amplifiers``): how often it hands over to another motor
    (``switch_rate_hz``: changes of its served motor between controller samples, per second of the run), and its
    output, the command of the motor it serves (``u_peak_v``, ``u_rms_v`` over the plant samples): what a
    shared amplifier must be rated for. A run that declared no service pattern has no switch rate."""
    u = ts[input_columns(ts)].to_numpy() if len(ts) else np.zeros((0, topology.K))
    out: dict[str, list] = {"switch_rate_hz": [], "u_peak_v": [], "u_rms_v": []}
    pattern = ts["pattern"].to_numpy(dtype=float)[::ratio] if len(ts) else np.zeros(0)
    known = pattern[np.isfinite(pattern)].astype(int)
    duration = len(pattern) / rate_hz if len(pattern) else 0.0
    for a, motors in enumerate(topology.amplifiers):
        output = u[:, [m - 1 for m in motors]].sum(axis=1)  # one motor at a time; the others at exactly 0 V
        out["u_peak_v"].append(float(np.abs(output).max()) if len(output) else None)
        out["u_rms_v"].append(float(np.sqrt(np.mean(output**2))) if len(output) else None)
        if len(known) != len(pattern) or not duration:
            out["switch_rate_hz"].append(None)
            continue
        served = np.array([topology.serving(int(p))[a] for p in range(topology.n_pat)])[known]
        out["switch_rate_hz"].append(float(np.count_nonzero(np.diff(served))) / duration)
    return out


def motor_moving_fraction(ts, specs, resolution: float) -> dict[str, list[float]]:
    """Per windowed spec, per motor: the fraction of the window's plant samples at which the TRUE motor
    angle changed by more than 1 % of an encoder code since the previous sample (a hunting loop moves,
    a settled one does not). A window the run did not reach is left out."""
    out = {}
    t = ts["t"].to_numpy()
    th = ts[numbered(ts, "theta_m")].to_numpy()
    for s in specs:
        if s.span is None:
            continue
        idx = np.flatnonzero(_in_window(t, *s.span))
        idx = idx[idx > 0]
        if not idx.size:
            continue
        moved = np.abs(th[idx] - th[idx - 1]) > 0.01 * resolution
        out[s.name] = [float(v) for v in moved.mean(axis=0)]
    return out


def at_bound_fraction(ts, ratio: int, params) -> float | None:
    """Fraction of controller samples with an input at the controller's voltage limit (u_m or u_M)."""
    if not len(ts) or params is None:
        return None
    u = ts[input_columns(ts)].to_numpy()[::ratio]
    tol = 1e-9 * max(abs(params.u_m), abs(params.u_M))
    hit = (u >= params.u_M - tol) | (u <= params.u_m + tol)
    return float(hit.any(axis=1).mean())


def flat_metrics(metrics: dict) -> dict[str, float | int | None]:
    """A summary's metrics as one level of names: a per-spec, per-motor figure (``motor_moving_fraction``) as
    ``motor_moving_fraction.<spec>.m<motor>``, the names the sweep table's columns have."""
    out: dict = {}
    for k, v in (metrics or {}).items():
        if isinstance(v, dict):
            tag = "a" if k == "amplifiers" else "m"  # per amplifier, else per motor
            for name, vals in v.items():
                for i, x in enumerate(vals, 1):
                    out[f"{k}.{name}.{tag}{i}"] = x
        else:
            out[k] = v
    return out
