import math

import numpy as np
import pytest

from cosim.sensors import Encoder


def test_twelve_bit_resolution_and_rounding():
    enc = Encoder.from_bits(12)
    assert enc.q == 2 * math.pi / 4096
    assert enc.q == pytest.approx(1.534e-3, abs=1e-6)  # docs/model.md: 1.534 mrad
    x = np.array([0.49 * enc.q, 0.51 * enc.q])
    assert enc(x).tolist() == [0.0, enc.q]


def test_error_bounded_by_half_a_code_and_offset_moves_boundaries():
    enc = Encoder(1e-3)
    x = np.random.default_rng(0).uniform(-100, 100, (1000, 2))
    assert np.abs(enc(x) - x).max() <= 0.5e-3 + 1e-12
    shifted = Encoder(1e-3, zero_offset_rad=0.4e-3)
    assert Encoder(1e-3)(np.array([0.45e-3, 0]))[0] == 0.0
    assert shifted(np.array([0.45e-3, 0]))[0] == 0.4e-3
