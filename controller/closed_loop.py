"""The commissioning loop, simulated on the controller's process model (``csrc/ident.c``).

A drive runs the switched LTI (:class:`controller.lti.LtiController`) on its
quantised motor encoders while an excitation rides on the served motor's
command; the plant is the UKF's process model (:mod:`controller.ukf_model`,
Karnopp friction) with a candidate set of parameters. Identification fits
those parameters by comparing this loop with the one recorded on the plant,
so the LTI and the excitation here are the ones the experiment ran,
operation for operation (:class:`Excited` is the experiment's side).
"""

from __future__ import annotations

import ctypes

import numpy as np

from .base import Command, Measurement
from .clib import library
from .lti import LtiController
from .ukf_model import UkfModel

__all__ = ["Excited", "simulate_loop"]


class Excited:
    """``inner``'s command plus ``exc[j]`` on the motors its pattern serves, clipped to the amplifier.

    The LTI must run at the plant rate, so that controller sample ``j`` is plant step ``j`` as in
    :func:`simulate_loop`.
    """

    def __init__(self, inner: LtiController, exc: np.ndarray) -> None:
        self.inner, self.exc = inner, np.asarray(exc, dtype=float)
        self.rate_hz = inner.rate_hz
        self.lo, self.hi = inner.u_limits

    def reset(self) -> None:
        self.inner.reset()

    def step(self, j: int, meas: Measurement) -> Command:
        cmd = self.inner.step(j, meas)
        if j < len(self.exc):
            u = cmd.u.copy()
            served = self.inner.topology.patterns[cmd.pattern]
            for i in range(len(u)):
                if served[i]:
                    u[i] = min(max(u[i] + self.exc[j, i], self.lo), self.hi)
            cmd = Command(u=u, pattern=cmd.pattern, info=cmd.info)
        return cmd

    def close(self) -> None:
        close = getattr(self.inner, "close", None)
        if close:
            close()


def simulate_loop(
    p: UkfModel,
    lti: LtiController,
    x0: np.ndarray,
    n_steps: int,
    dt: float,
    n_sub: int,
    q: float,
    zero_offset: float,
    exc: np.ndarray | None,
    quantise: bool = False,
) -> tuple[np.ndarray, np.ndarray, int]:
    """The loop over ``n_steps`` plant steps of ``dt`` on the model ``p`` (:func:`controller.ukf_model.process_model`).

    Returns what the drive saw and commanded at each step, ``y`` and ``u`` (``n_steps`` x 2), and the steps
    done (fewer when the model's state diverged). ``quantise=False``: the encoders' expected value, the angle
    itself, which keeps the loop a smooth function of ``p`` (quantisation flips a count at a parameter value).
    """
    lib = library()
    if lti.impl != "c":
        raise ValueError("simulate_loop drives the LTI's C workspace: make it with impl='c'")
    if lti.topology.K != 2:
        raise ValueError("simulate_loop runs the two-motor process model")
    lti.reset()
    ref = lti.ref
    last = len(ref.theta_m) - 1
    rows = np.minimum(np.arange(n_steps), last)  # the LTI holds its last reference sample past the end
    tm = np.ascontiguousarray(ref.theta_m[rows], dtype=float)
    us = np.ascontiguousarray(ref.u_star[rows], dtype=float)
    e = None if exc is None else np.ascontiguousarray(_padded(exc, n_steps), dtype=float)
    x0 = np.ascontiguousarray(x0, dtype=float)
    y, u = np.empty((n_steps, 2)), np.empty((n_steps, 2))
    lo, hi = lti.u_limits
    done = lib.ident_simulate(
        lti._work, ctypes.byref(p), x0.ctypes.data, n_steps, float(dt), int(n_sub), tm.ctypes.data, us.ctypes.data,
        float(q), float(zero_offset), int(quantise), None if e is None else e.ctypes.data, float(lo), float(hi),
        y.ctypes.data, u.ctypes.data,
    )  # fmt: skip
    lti.reset()
    return y, u, int(done)


def _padded(exc: np.ndarray, n: int) -> np.ndarray:
    exc = np.asarray(exc, dtype=float)
    if len(exc) >= n:
        return exc[:n]
    return np.vstack([exc, np.zeros((n - len(exc), 2))])
