"""The four-axis reference: its x*, u* satisfy the machine's equations, checked on the independent Lagrangian
model (tests/independent_model4.py) and by running the product's own model open loop on u*."""

import math

import numpy as np
import pytest

from controller.model4 import Scara4Model
from controller.reference import Trajectory
from controller.reference4 import AxisProfile, Trajectory4, build_reference4
from fmu_plant.model.scara4 import Scara4Params
from tests.independent_model4 import Scara4Lagrange

# every axis moving at once, and each alone: the arm's extend-retract, a lift stroke and a hand turn
TRAJ = Trajectory4(
    Trajectory.extend_retract(math.radians(70), 0.0, move_s=0.5, dwell_s=0.1),
    AxisProfile(((0.0, 0.02), (0.2, 0.0), (0.6, 0.0), (0.75, 0.02))),
    AxisProfile(((0.05, 0.0), (0.45, math.pi / 2), (0.7, math.pi / 2), (1.05, -0.3))),
)


@pytest.fixture(scope="module", params=[0.0, 0.3], ids=["no-payload", "payload-0.3kg"])
def case(request):
    p = Scara4Params(M_L=request.param)
    return p, build_reference4(TRAJ, p, 1e-5, 120001)


def test_the_reference_satisfies_the_independent_model(case):
    """dx*/dt = f(x*, u*) of the Lagrangian model, at samples over every kind of motion (start-up, lift alone,
    arm and hand together, standstill, the end): the reference's own rates and a central difference of them."""
    p, ref = case
    model = Scara4Lagrange(p)
    h = ref.dt
    idx = np.linspace(2, len(ref.t) - 3, 41).astype(int)
    rate = (ref.x_star[idx + 1] - ref.x_star[idx - 1]) / (2 * h)
    f = np.array([model.deriv(ref.x_star[i], ref.u_star[i]) for i in idx])
    peak = np.abs(f).max(axis=0)  # each state's peak rate over the motion
    assert np.all(peak[[2, 3, 10, 11]] > 0.1)  # the lift and the hand did move
    assert np.max(np.abs(f - rate) / peak) < 1e-4  # a missing term (gravity, the hand on the arm) is 1e-2 or more


def test_the_reference_moves_every_axis_and_holds_the_weight(case):
    p, ref = case
    assert np.ptp(ref.theta[:, 2]) == pytest.approx(0.02)
    assert np.ptp(ref.theta[:, 3]) == pytest.approx(math.pi / 2 + 0.3)
    # at rest at the end, the lift's motor carries the weight alone and the others are idle
    u3 = p.screw * (p.m_c + p.m1 + p.m_e + p.m2 + p.m_w + p.m3 + p.M_L) * p.g / p.n3 / p.K3
    assert ref.u_star[-1, 2] == pytest.approx(u3, rel=1e-12)
    np.testing.assert_allclose(ref.u_star[-1, [0, 1, 3]], 0.0, atol=1e-12)


def test_u_star_drives_the_model_along_x_star():
    """The product's model, open loop on u* (each step's mean, the exact input of a linear-in-time u*), stays on
    x* to a microradian over the whole motion, though the open-loop machine drifts off anything else."""
    p = Scara4Params()
    ref = build_reference4(TRAJ, p, 2e-5, 60001)
    model = Scara4Model(p)
    x = ref.x_star[0].copy()
    worst = np.zeros(16)
    for i in range(60000):
        x = model.rk4(x, 0.5 * (ref.u_star[i] + ref.u_star[i + 1]), ref.dt)
        worst = np.maximum(worst, np.abs(x - ref.x_star[i + 1]))
    assert np.all(worst[:4] < 1e-6) and np.all(worst[4:8] < 1e-4)  # joints [rad, m]; motors [rad]


def test_the_model_linearises_as_the_independent_model():
    """The prediction model's Jacobian and input matrix against central differences of the Lagrangian model,
    at a moving state with the hand turned and the lift loaded."""
    p = Scara4Params(M_L=0.3)
    ref = build_reference4(TRAJ, p, 1e-4, 5001)
    x, u = ref.x_star[2500], ref.u_star[2500]
    mine = Scara4Model(p)
    A, B = mine.jacobian(x, u), mine.input_matrix(x)
    other = Scara4Lagrange(p)
    h = 1e-6 * (1 + np.abs(x))
    A2 = np.column_stack([(other.deriv(x + h[j] * e, u) - other.deriv(x - h[j] * e, u)) / (2 * h[j])
                          for j, e in enumerate(np.eye(16))])  # fmt: skip
    B2 = np.column_stack([other.deriv(x, u + e) - other.deriv(x, u) for e in np.eye(4)])
    np.testing.assert_allclose(A, A2, rtol=1e-5, atol=1e-6 * np.abs(A2).max())
    np.testing.assert_allclose(B, B2, rtol=1e-7, atol=1e-9 * np.abs(B2).max())
    assert abs(B[15, 3]) > 0 and abs(B[8, 3]) > 0  # motor 4 pushes the arm back through the housing
