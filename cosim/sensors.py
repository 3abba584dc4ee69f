"""Encoder quantisation of the motor angles (docs/model.md, Encoders and rates)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Encoder"]


class Encoder:
    """``y = q round((theta_m - z) / q) + z`` on both motor angles.

    Parameters
    ----------
    resolution_rad : float
        Code width ``q`` [rad]; ``2 pi / 2**bits`` for an encoder of ``bits``.
    zero_offset_rad : float
        Shifts the code boundaries, so that a sweep can average over where
        the set point falls inside a code.
    """

    def __init__(self, resolution_rad: float, zero_offset_rad: float = 0.0) -> None:
        if not resolution_rad > 0:
            raise ValueError(f"resolution_rad must be > 0, got {resolution_rad}")
        self.q = float(resolution_rad)
        self.z = float(zero_offset_rad)

    @classmethod
    def from_bits(cls, bits: int, zero_offset_rad: float = 0.0) -> Encoder:
        return cls(2.0 * math.pi / 2**bits, zero_offset_rad)

    def __call__(self, theta_m: np.ndarray) -> np.ndarray:
        """Quantised copy of ``theta_m`` (shape (2,)); a new array each call."""
        return self.q * np.round((theta_m - self.z) / self.q) + self.z
