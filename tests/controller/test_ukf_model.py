"""The UKF's process model with held motors (``UkfModel.held``, the IMM's modes): a held motor starts each
sub-step at rest, stays stuck while stiction holds it and breaks away when it cannot; checked against a numpy
rewrite of the Karnopp law."""

import math

import numpy as np

from controller.model import ScaraParams
from controller.ukf_model import process_model, propagate
from tests.controller.test_ukf import _karnopp_numpy

H, N_SUB = 2e-4, 5


def test_held_motors_equal_the_numpy_rewrite_over_every_mode():
    """Each of the four modes (bit i holds motor i) over states moving, at rest, pushed below and past stiction:
    to 1e-12 of the rewrite. Held and below stiction the motor does not move at all, whatever its point's rate;
    past it the motor breaks away from rest in the push's direction; mode 0 is the plain Karnopp model."""
    params = ScaraParams()
    rng = np.random.default_rng(7)
    x0 = np.array([math.pi + 1.2, math.pi - 1.2, 0, 0, 0, 0, 0, 0])
    x0[2:4] = x0[:2] * params.n
    seen = {"held and stuck": 0, "held and breaking away": 0}
    zeros = np.zeros(8)
    for _ in range(150):
        x = x0.copy()
        x[6:8] = rng.normal(size=2) * rng.choice([1e-3, 0.05, 1.0])
        x[2:4] += rng.normal(size=2) * 1e-4
        u = rng.normal(size=2) * rng.choice([0.005, 0.05])
        d = rng.normal(size=2) * 1e-3
        z = np.concatenate([x, d])
        for held in range(4):
            p = process_model(params, "karnopp")
            p.held = held
            out = np.empty(10)
            propagate(p, z, zeros, zeros, u, H, N_SUB, out)
            mask = np.array([held & 1, held & 2], bool)
            ref = _karnopp_numpy(params, x, u, d, H, N_SUB, mask)
            assert np.max(np.abs(out[:8] - ref)) < 1e-12
            if held:
                i = 0 if held & 1 else 1
                key = "held and stuck" if out[2 + i] == x[2 + i] and out[6 + i] == 0.0 else "held and breaking away"
                seen[key] += 1
    assert min(seen.values()) > 40, seen
    # mode 0 is the model without held motors, bit for bit
    p, q = process_model(params, "karnopp"), process_model(params, "karnopp")
    q.held = 0
    a, b = np.empty(10), np.empty(10)
    z = np.concatenate([x0 + 1e-4, [1e-3, -1e-3]])
    propagate(p, z, zeros, zeros, np.array([0.02, -0.03]), H, N_SUB, a)
    propagate(q, z, zeros, zeros, np.array([0.02, -0.03]), H, N_SUB, b)
    assert np.array_equal(a, b)


def test_a_held_motor_below_stiction_does_not_move_and_one_past_it_breaks_away():
    params = ScaraParams()
    x0 = np.array([math.pi + 1.2, math.pi - 1.2, 0, 0, 0, 0, 0, 0])
    x0[2:4] = x0[:2] * params.n
    z = np.concatenate([x0, [0.0, 0.0]])
    z[6] = 0.5  # the point's own rate: a free motor would slide on
    p = process_model(params, "karnopp")
    p.held = 1
    out = np.empty(10)
    zeros = np.zeros(8)
    hold = 0.9 * params.stiction_ratio * params.F_c1 / params.K1
    propagate(p, z, zeros, zeros, np.array([hold, 0.0]), H, N_SUB, out)
    assert out[2] == x0[2] and out[6] == 0.0
    propagate(p, z, zeros, zeros, np.array([-1.3 * hold / 0.9, 0.0]), H, N_SUB, out)
    assert out[6] < 0.0 and out[2] < x0[2]  # from rest, in the push's direction (not the point's +0.5 rad/s)
