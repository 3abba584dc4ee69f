"""Encoder quantisation of the motor angles (docs/model.md, Encoders and rates)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Encoder"]


class Encoder:
    """``y = q round((theta_m - z) / q) + z`` on every motor angle.

    Parameters
    ----------
    resolution_rad : float or sequence of float
        Code width ``q`` [rad]; ``2 pi / 2**bits`` for an encoder of ``bits``. A sequence: one per motor.
    zero_offset_rad : float or sequence of float
        Shifts the code boundaries, so that a sweep can average over where
        the set point falls inside a code. A sequence: one per motor.
    """

    def __init__(self, resolution_rad, zero_offset_rad=0.0) -> None:
        q = np.asarray(resolution_rad, dtype=float)
        if not np.all(q > 0):
            raise ValueError(f"resolution_rad must be > 0, got {resolution_rad}")
        # one value for all stays a float: the same arithmetic as ever, not an array broadcast
        self.q = float(q) if q.ndim == 0 else q
        z = np.asarray(zero_offset_rad, dtype=float)
        self.z = float(z) if z.ndim == 0 else z

    @classmethod
    def from_bits(cls, bits: int, zero_offset_rad: float = 0.0) -> Encoder:
        return cls(2.0 * math.pi / 2**bits, zero_offset_rad)

    def __call__(self, theta_m: np.ndarray) -> np.ndarray:
        """Quantised copy of ``theta_m`` (shape (K,) or (r, K)); a new array each call."""
        return self.q * np.round((theta_m - self.z) / self.q) + self.z
