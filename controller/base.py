"""The controller protocol and the data that crosses it (docs/reference/api.md, The controller protocol)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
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
    y : ndarray, shape (K,)
        Quantised motor angles [rad], one per motor.
    x_true : ndarray or None
        The plant's true state, only in full-state scenarios.
    samples_t, samples_y : ndarray, shape (r,) and (r, K), or None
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


class Command:
    """What the controller applies until its next sample.

    Parameters
    ----------
    u : ndarray, shape (K,)
        The commands [V]; every motor the pattern leaves unserved at exactly 0 V.
    pattern : int or None
        The service pattern applied (:class:`controller.topology.Topology`: which motor each amplifier
        serves; 0 when there is one pattern). ``None``: not declared (the master then checks that no
        amplifier drives two motors).
    info : dict
        Per-step figures (``solve_time_s``, ``cost``, ``status``...).
    sigma : int, optional
        Deprecated: the paper's two-motor notation (1: motor 1 served, 0: motor 2), read as ``pattern = 1 -
        sigma``. Give ``pattern``.
    """

    __slots__ = ("u", "pattern", "info")

    def __init__(self, u, pattern: int | None = None, info: dict[str, Any] | None = None, sigma: int | None = None):
        if sigma is not None:
            warnings.warn("Command(sigma=...) is deprecated: give pattern (pattern = 1 - sigma for two motors on "
                          "one amplifier)", DeprecationWarning, stacklevel=2)  # fmt: skip
            if pattern is None:
                pattern = 1 - int(sigma)
        self.u = u
        self.pattern = pattern
        self.info = {} if info is None else info

    @property
    def sigma(self) -> int | None:
        """Deprecated: ``1 - pattern`` (the paper's notation for two motors on one amplifier)."""
        warnings.warn("Command.sigma is deprecated: read Command.pattern", DeprecationWarning, stacklevel=2)
        return None if self.pattern is None else 1 - int(self.pattern)

    def __repr__(self) -> str:
        return f"Command(u={self.u!r}, pattern={self.pattern!r}, info={self.info!r})"


@runtime_checkable
class Controller(Protocol):
    rate_hz: float

    def reset(self) -> None: ...

    def step(self, j: int, meas: Measurement) -> Command: ...
