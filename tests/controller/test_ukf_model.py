"""The UKF's process model with held motors (``UkfModel.held``, the IMM's modes): a held motor starts each
sub-step at rest, stays stuck while stiction holds it and breaks away when it cannot; checked against a numpy
rewrite of the Karnopp law."""

import math

import numpy as np

from controller.model import ScaraParams
from controller.ukf_model import process_model, propagate
from tests import independent_model as ind

H, N_SUB = 2e-4, 5


def _numpy_held(params, x, u, d, held):
    """Karnopp sub-steps from docs/model.md (Friction) on the independent numpy model, the motors in ``held``
    (booleans) put at rest at the start of each sub-step."""
    m = ind.ScaraModel(params, "none")
    Fc, Jm = m.Fc + np.array([params.F_c1, params.F_c2]), m.Jm
    Fs = params.stiction_ratio * np.array([params.F_c1, params.F_c2])
    x = np.array(x, float)

    def net(x):
        return m.K * u - m.transmission_torque(x) / m.n - m.bm * x[6:8] + d

    def f(x, F, stuck):
        dx = m.deriv(x, u, d - F)
        dx[2:4][stuck] = 0.0
        dx[6:8][stuck] = 0.0
        return dx

    for _ in range(N_SUB):
        x[6:8][held] = 0.0
        Tn = net(x)
        stuck = (held | (np.abs(x[6:8]) <= Fc * H / Jm)) & (np.abs(Tn) <= Fs)
        x[6:8][stuck] = 0.0
        dirn = np.where(stuck, 0.0, np.where(x[6:8] != 0.0, np.sign(x[6:8]), np.sign(Tn)))
        F = Fc * dirn
        k1 = f(x, F, stuck)
        k2 = f(x + 0.5 * H * k1, F, stuck)
        k3 = f(x + 0.5 * H * k2, F, stuck)
        k4 = f(x + H * k3, F, stuck)
        x = x + H / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        for i in range(2):
            if not stuck[i] and dirn[i] != 0.0 and x[6 + i] * dirn[i] <= 0.0:
                xz = x.copy()
                xz[6 + i] = 0.0
                if abs(net(xz)[i]) <= Fs[i]:
                    x = xz
    return x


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
            ref = _numpy_held(params, x, u, d, mask)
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
