"""The controller protocol and the data that crosses it (docs/reference/api.md, The controller protocol)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Measurement", "Command", "Controller"]


@dataclass
class Measurement:
    """What the controller sees at its sample ``j``.

    Attributes
    ----------
    t : float
        Time [s], ``j / rate_hz``.
    y : ndarray, shape (2,)
        Quantised motor angles [rad].
    x_true : ndarray, shape (8,) or None
        The plant's true state, only in full-state scenarios.
    samples_t, samples_y : ndarray, shape (r,) and (r, 2), or None
        A drive's encoder interface: every encoder sample latched since the
        previous controller call (the plant ticks ``(j-1) r + 1 .. j r``, ``r``
        plant ticks per controller tick; at ``j = 0`` the one sample at
        ``t = 0``), the last equal to ``(t, y)``. Controllers may ignore them.
    """

    t: float
    y: np.ndarray
    x_true: np.ndarray | None = None
    samples_t: np.ndarray | None = None
    samples_y: np.ndarray | None = None


@dataclass
class Command:
    """What the controller applies until its next sample.

    ``sigma`` is 1 when the amplifier serves motor 1 (so ``u[1] == 0``), 0
    when it serves motor 2, and None when the motors do not share one.
    ``info`` holds per-step figures (``solve_time_s``, ``cost``, ``status``...).
    """

    u: np.ndarray
    sigma: int | None = None
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Controller(Protocol):
    rate_hz: float

    def reset(self) -> None: ...

    def step(self, j: int, meas: Measurement) -> Command: ...
