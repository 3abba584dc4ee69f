"""The breakaway experiment's drive: a slow torque ramp per motor at standstill, stopped at the first code.

A motor held by stiction does not move while ``|K u - tau/n| <= F_s``; at rest the transmission is relaxed
(``tau = 0``), so the command at which the encoder first moves tells ``F_s = K u``. Per motor, in turn:

1. a **coarse** ramp, geometric (``u = u0 exp(t / tau)``, the same relative rate at every level) up to
   ``u_max``, finds the level ``u_c`` to within the detection delay (some 20 % at most);
2. two **fine** ramps, one per direction, linear from ``0.6 u_c`` to ``1.2 u_c`` at ``u_c / fine_s`` per
   second: the breakaway to about a percent.

A ramp stops (0 V) at the first sample whose code differs from the code at the ramp's start, and the
motor settles for ``settle_s`` before the next. Only the ramped motor is served; the others get 0 V, as an
amplifier shared with them allows. The plan is fixed in time, so that the analysis reads the phases back
from the recorded commands alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import Command, Measurement

__all__ = ["Phase", "plan", "BreakawayRamp", "U0_V", "COARSE_TAU_S", "FINE_FROM", "FINE_TO", "LEAD_S"]

U0_V = 2.0e-3  # [V] the coarse ramp's start: a tenth of the nominal motors' stiction (3.6e-3 N m / 0.18 N m/V)
COARSE_TAU_S = 0.1  # [s] the coarse ramp's time constant: +1 % per ms
FINE_FROM, FINE_TO = 0.6, 1.2  # the fine ramps' span, in units of the coarse level
LEAD_S = 0.1  # [s] at rest before the first ramp


@dataclass(frozen=True)
class Phase:
    """One ramp: motor index, ``coarse`` or ``fine``, direction (+1 or -1), its plant steps ``[i0, i1)``."""

    motor: int
    kind: str
    sign: int
    i0: int
    i1: int


def plan(motors: list[int], u_max: float, fine_s: float, settle_s: float, dt: float) -> tuple[list[Phase], int]:
    """The ramps in order and the experiment's length in plant steps (``dt``)."""
    coarse = math.ceil(COARSE_TAU_S * math.log(u_max / U0_V) / dt) + 1
    fine = math.ceil((FINE_TO - FINE_FROM) * fine_s / dt) + 1
    settle = math.ceil(settle_s / dt)
    i = math.ceil(LEAD_S / dt)
    phases = []
    for m in motors:
        for kind, sign, n in (("coarse", 1, coarse), ("fine", 1, fine), ("fine", -1, fine)):
            phases.append(Phase(m, kind, sign, i, i + n))
            i += n + settle
    return phases, i


class BreakawayRamp:
    """The drive of :func:`plan`'s ramps at the plant rate, for ``n_motors`` motors.

    Parameters
    ----------
    phases : list of Phase
        From :func:`plan`.
    n_motors : int
        Commands per sample.
    q : sequence of float
        Each motor's encoder code [rad]: a reading that moved by half of it is a new code.
    u_max, fine_s : float
        As in :func:`plan`.
    rate_hz : float
        The plant rate: sample ``j`` is plant step ``j``.
    """

    def __init__(self, phases: list[Phase], n_motors: int, q, u_max: float, fine_s: float, rate_hz: float) -> None:
        self.phases, self.n, self.q = phases, int(n_motors), np.asarray(q, dtype=float).reshape(-1)
        self.u_max, self.fine_s, self.rate_hz = float(u_max), float(fine_s), float(rate_hz)
        self.reset()

    def reset(self) -> None:
        self._k = 0  # the current or next phase
        self._y0 = None  # the reading at the phase's start
        self._done = False  # the current phase's motor moved
        self._level = {}  # motor: the coarse level [V]

    def _command(self, ph: Phase, j: int) -> float:
        t = (j - ph.i0) / self.rate_hz
        if ph.kind == "coarse":
            return min(U0_V * math.exp(t / COARSE_TAU_S), self.u_max)
        uc = self._level.get(ph.motor)
        if uc is None:  # the coarse ramp never broke it loose: nothing to refine
            return 0.0
        return min(uc * (FINE_FROM + t / self.fine_s), FINE_TO * uc)

    def step(self, j: int, meas: Measurement) -> Command:
        u = np.zeros(self.n)
        while self._k < len(self.phases) and j >= self.phases[self._k].i1:
            self._k, self._y0, self._done = self._k + 1, None, False
        if self._k < len(self.phases) and j >= self.phases[self._k].i0:
            ph = self.phases[self._k]
            y = float(meas.y[ph.motor])
            if self._y0 is None:
                self._y0 = y
            if not self._done and abs(y - self._y0) >= 0.5 * self.q[ph.motor]:
                self._done = True
                if ph.kind == "coarse":  # the last command applied before the code moved
                    self._level[ph.motor] = self._command(ph, j - 1)
            if not self._done:
                u[ph.motor] = ph.sign * self._command(ph, j)
        return Command(u=u, pattern=None, info={})
