"""Scripted voltages, no feedback: what one runs first on a new plant (``controller: {kind: open_loop}``)."""

from __future__ import annotations

import time

import numpy as np

from .base import Command, Measurement

__all__ = ["OpenLoop", "held", "ramp"]


def held(points) -> tuple[np.ndarray, np.ndarray, str]:
    """From each point's time on, its value (before the first: the first value)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    return p[:, 0], p[:, 1], "hold"


def ramp(points) -> tuple[np.ndarray, np.ndarray, str]:
    """Linear between the points, held before the first and after the last."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    return p[:, 0], p[:, 1], "linear"


class OpenLoop:
    """``K`` inputs, each a profile ``(t, u, how)`` (:func:`held`, :func:`ramp`) or a constant.

    The command at sample ``j`` is every profile at ``t = j / rate_hz``, plus ``offset[j]`` if given (an
    ``(n, K)`` array, its last row held after its end: the reference's ``u*``). It declares no service pattern:
    the master checks that no amplifier drives two motors at once.
    """

    def __init__(self, rate_hz: float, profiles: list, offset: np.ndarray | None = None) -> None:
        self.rate_hz = float(rate_hz)
        self.profiles = [p if isinstance(p, tuple) else (np.array([0.0]), np.array([float(p)]), "hold")
                         for p in profiles]  # fmt: skip
        self.offset = None if offset is None else np.asarray(offset, dtype=float).reshape(-1, len(self.profiles))

    def reset(self) -> None:
        pass

    def _value(self, profile, t: float) -> float:
        ts, us, how = profile
        if how == "linear":
            return float(np.interp(t, ts, us))
        i = int(np.searchsorted(ts, t, side="right")) - 1
        return float(us[max(i, 0)])

    def step(self, j: int, meas: Measurement) -> Command:
        t0 = time.perf_counter()
        t = j / self.rate_hz
        u = np.array([self._value(p, t) for p in self.profiles])
        if self.offset is not None:
            u = u + self.offset[min(j, len(self.offset) - 1)]
        return Command(u=u, pattern=None, info={"solve_time_s": time.perf_counter() - t0})
