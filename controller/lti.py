"""The industrial LTI baseline (paper section 4.1, docs/controllers.md).

Per joint, on the motor error ``e = theta_m* - y``::

    C(s) = kp (s + wi)/s * (s/wz + 1)/(s/wp + 1) * notch(s) * lowpass(s)

each section discretised on its own with Tustin (the notch pre-warped at its
centre), because one high-order realisation is ill-conditioned. The command
is ``u* + C e``. On shared amplifiers every loop runs every sample; each
amplifier takes turns among its motors by the topology's default successor
(pattern 0 first), and a served motor gets its amplifier's size times its
command, ``m (u* + C e)`` for ``m`` motors on it (the amplifier is its for
``1/m`` of the time), the others exactly 0 V.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .base import Command, Measurement
from .reference import ReferenceTable
from .topology import Topology

__all__ = ["LtiTuning", "LtiController", "tustin", "controller_sections"]


@dataclass(frozen=True)
class LtiTuning:
    """The baseline's tuning (docs/controllers.md) (frequencies in Hz, gains in V per motor rad)."""

    kp: tuple[float, ...] = (1.26, 0.81)  # one per motor
    integrator_hz: float = 2.5
    lead_zero_hz: float = 3.0
    lead_pole_hz: float = 75.0
    notch_hz: float | tuple[float, ...] = 48.5  # one for every motor, or one per motor (its transmission's mode)
    notch_zeta_zero: float = 0.05
    notch_zeta_pole: float = 0.3
    lowpass_hz: float = 150.0
    lowpass_zeta: float = 0.7
    gain_scale: float = 1.0  # e.g. (K/0.18) compensations or deliberate detuning


def tustin(b: np.ndarray, a: np.ndarray, T: float, prewarp_rad_s: float | None = None):
    """Bilinear transform of ``b(s)/a(s)`` (highest power first), optionally pre-warped.

    Returns ``(bz, az)`` normalised so that ``az[0] == 1``.
    """
    b = np.atleast_1d(np.asarray(b, dtype=float))
    a = np.atleast_1d(np.asarray(a, dtype=float))
    n = max(len(a), len(b)) - 1
    c = 2.0 / T if prewarp_rad_s is None else prewarp_rad_s / math.tan(prewarp_rad_s * T / 2.0)

    def sub(poly):
        poly = np.concatenate([np.zeros(n + 1 - len(poly)), poly])
        out = np.zeros(n + 1)
        for i, coef in enumerate(poly):  # coef of s^(n-i) -> c^p (z-1)^p (z+1)^(n-p)
            p = n - i
            term = np.array([1.0])
            for _ in range(p):
                term = np.polymul(term, [1.0, -1.0])
            for _ in range(n - p):
                term = np.polymul(term, [1.0, 1.0])
            out += float(coef) * c**p * term
        return out

    bz, az = sub(b), sub(a)
    return bz / az[0], az / az[0]


def controller_sections(
    tuning: LtiTuning, kp: float, T: float, notch_hz: float | None = None
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The discrete sections (``bz``, ``az``) of one joint's controller at step ``T`` (``notch_hz``: this joint's
    notch, default the tuning's single one)."""
    w = 2 * math.pi
    wi, wz, wp = w * tuning.integrator_hz, w * tuning.lead_zero_hz, w * tuning.lead_pole_hz
    wn, wl = w * (tuning.notch_hz if notch_hz is None else notch_hz), w * tuning.lowpass_hz
    k = kp * tuning.gain_scale
    return [
        tustin([k, k * wi], [1.0, 0.0], T),
        tustin([1.0 / wz, 1.0], [1.0 / wp, 1.0], T),
        tustin(
            [1.0, 2 * tuning.notch_zeta_zero * wn, wn**2],
            [1.0, 2 * tuning.notch_zeta_pole * wn, wn**2],
            T,
            prewarp_rad_s=wn,
        ),
        tustin([wl**2], [1.0, 2 * tuning.lowpass_zeta * wl, wl**2], T),
    ]


class _Cascade:
    """Second-order sections in transposed direct form II, allocation-free per sample."""

    def __init__(self, sections):
        # every section as (b0, b1, b2), (1, a1, a2): first-order ones padded with a trailing zero
        self.bl = [list(bz) + [0.0] * (3 - len(bz)) for bz, _ in sections]
        self.al = [list(az) + [0.0] * (3 - len(az)) for _, az in sections]
        self.z = [[0.0, 0.0] for _ in sections]

    def reset(self) -> None:
        for z in self.z:
            z[0] = z[1] = 0.0

    def __call__(self, e: float) -> float:
        x = e
        for b, a, z in zip(self.bl, self.al, self.z, strict=True):
            y = b[0] * x + z[0]
            z[0] = b[1] * x - a[1] * y + z[1]
            z[1] = b[2] * x - a[2] * y
            x = y
        return x


class LtiController:
    """One SISO loop per motor on its motor angle, plus feed-forward ``u*``.

    Parameters
    ----------
    ref : ReferenceTable
        The reference at the controller's own rate (``ref.dt == 1 / rate_hz``).
    tuning : LtiTuning
    topology : Topology
        Who is served; periodic switching by the default successor (the module docstring). Default: one
        amplifier per motor.
    u_limits : (float, float)
        Amplifier limits the command is clipped to.
    impl : {"c", "python"}
        ``c``: the controller's C library (``controller/csrc/lti.c``, what an exported controller runs);
        ``python``: the reference it is tested against, bit for bit.
    """

    def __init__(
        self,
        ref: ReferenceTable,
        tuning: LtiTuning | None = None,
        topology: Topology | None = None,
        u_limits: tuple[float, float] = (-10.0, 10.0),
        impl: str = "c",
    ) -> None:
        if impl not in ("c", "python"):
            raise ValueError(f"impl: expected c or python, got {impl!r}")
        self.ref = ref
        self.rate_hz = 1.0 / ref.dt
        self.tuning = tuning or LtiTuning()
        self.topology = topology or Topology.from_sharing(False, len(self.tuning.kp))
        if self.topology.K != len(self.tuning.kp):
            raise ValueError(f"kp: {len(self.tuning.kp)} gains for {self.topology.K} motors")
        self.u_limits = u_limits
        self._gain = [float(g) for g in self.topology.share_sizes]
        self.impl = impl
        notch = self.tuning.notch_hz
        notches = list(notch) if isinstance(notch, (tuple, list)) else [notch] * len(self.tuning.kp)
        if len(notches) != len(self.tuning.kp):
            raise ValueError(f"notch_hz: {len(notches)} values for {len(self.tuning.kp)} motors")
        self.loops = [_Cascade(controller_sections(self.tuning, kp, ref.dt, f))
                      for kp, f in zip(self.tuning.kp, notches, strict=True)]  # fmt: skip
        self._theta_m = ref.theta_m.tolist()
        self._u_star = ref.u_star.tolist()
        self._last = len(self._theta_m) - 1
        self.pattern = self.topology.first_pattern  # the last applied: pattern 0 comes first
        if impl == "c":
            self._c_init()

    def _c_init(self) -> None:
        import ctypes

        from .clib import library

        lib = self._lib = library()
        n, k = len(self.loops), len(self.loops[0].bl)
        b = np.array([loop.bl for loop in self.loops], dtype=float).ravel()
        a = np.array([loop.al for loop in self.loops], dtype=float).ravel()
        self._work = ctypes.create_string_buffer(lib.lti_size(n, k))  # the workspace, for the controller's life
        dp = ctypes.POINTER(ctypes.c_double)
        self._topo = self.topology.to_c()
        args = (b.ctypes.data_as(dp), a.ctypes.data_as(dp), *self.u_limits, ctypes.byref(self._topo))
        if lib.lti_init(self._work, n, k, *args):
            raise ValueError(f"the C LTI takes 1-64 motors and sections, got {n} and {k}")
        arr = ctypes.c_double * n
        self._tm, self._us, self._y, self._u = arr(), arr(), arr(), arr()
        self._pattern = ctypes.c_int()
        self._pattern_ref = ctypes.byref(self._pattern)

    def reset(self) -> None:
        for loop in self.loops:
            loop.reset()
        self.pattern = self.topology.first_pattern  # the last applied: pattern 0 comes first
        if self.impl == "c":
            self._lib.lti_reset(self._work)

    def step(self, j: int, meas: Measurement) -> Command:
        t0 = time.perf_counter()
        if self.impl == "c":
            return self._c_step(j, meas, t0)
        r = min(j, self._last)
        tm, us = self._theta_m[r], self._u_star[r]
        y = meas.y
        lo, hi = self.u_limits
        v = [us[m] + self.loops[m](tm[m] - float(y[m])) for m in range(len(self.loops))]
        p = self.pattern = self.topology.successor(self.pattern)
        served = self.topology.patterns[p]
        u = np.array([min(max(g * vm, lo), hi) if s else 0.0 for vm, g, s in zip(v, self._gain, served, strict=True)])
        return Command(u=u, pattern=p, info={"solve_time_s": time.perf_counter() - t0})

    def _c_step(self, j: int, meas: Measurement, t0: float) -> Command:
        r = min(j, self._last)
        tm, us, y = self._theta_m[r], self._u_star[r], meas.y
        for i in range(len(tm)):
            self._tm[i], self._us[i], self._y[i] = tm[i], us[i], float(y[i])
        self._lib.lti_step(self._work, self._tm, self._us, self._y, self._u, self._pattern_ref)
        u = np.array(self._u[:])
        return Command(u=u, pattern=int(self._pattern.value), info={"solve_time_s": time.perf_counter() - t0})
