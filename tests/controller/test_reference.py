"""Reference trajectories: the exact x*, u* of docs/model.md."""

import math

import numpy as np
import pytest

from controller.model import ScaraModel, ScaraParams
from controller.reference import Pose, Trajectory, build_reference, polar_to_joint, s9

DT = 2e-4


@pytest.fixture(scope="module")
def paper_ref():
    return build_reference(Trajectory.extend_retract(math.radians(70), 0.0), ScaraParams(), DT, 15001)


def test_s9_is_c4_at_both_ends():
    for order in range(1, 5):
        poly = np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70]).deriv(order)
        assert abs(poly(0.0)) < 1e-12 and abs(poly(1.0)) < 1e-9
    assert s9(np.array([0.0, 0.5, 1.0, 2.0])).tolist() == [0.0, 0.5, 1.0, 1.0]


def test_reference_satisfies_the_dynamics(paper_ref):
    """dx* - f(x*) - B u* vanishes (friction-free) along the whole trajectory."""
    ref = paper_ref
    m = ScaraModel(ScaraParams(), "none")
    f = m.deriv(ref.x_star, ref.u_star)
    dx = np.concatenate([ref.dtheta, ref.dtheta_m, ref.ddtheta, ref.ddtheta_m], axis=1)
    scale = np.abs(dx).max(axis=0)
    assert np.all(np.abs(dx - f).max(axis=0) <= 1e-8 * scale + 1e-12)


def test_paper_timing_and_poses(paper_ref):
    ref = paper_ref
    alpha = 0.5 * (ref.theta[:, 0] - ref.theta[:, 1])
    phi = 0.5 * (ref.theta[:, 0] + ref.theta[:, 1])
    i = np.round(np.array([0.0, 0.9, 1.4, 2.3, 2.8]) / DT).astype(int)
    assert alpha[i] == pytest.approx([math.radians(70), 0, 0, math.radians(70), math.radians(70)], abs=1e-12)
    assert np.allclose(phi, math.pi)
    R = np.hypot(ref.x_load, ref.y_load)
    assert R[i[1]] == pytest.approx(0.85) and R[0] == pytest.approx(0.455, abs=1e-3)
    # at rest in the windows: zero rates, transmission torque zero, u* zero
    w = (ref.t >= 0.9) & (ref.t <= 1.4)
    assert np.abs(ref.dtheta_m[w]).max() < 1e-5 and np.abs(ref.u_star[w]).max() < 1e-5


def test_peak_feedforward_about_0_8_volt(paper_ref):
    assert 0.6 < np.abs(paper_ref.u_star).max() < 1.0


def test_torque_derivative_is_analytic():
    traj = Trajectory.extend_retract(math.radians(70), 0.0)
    m = ScaraModel(ScaraParams(), "none")
    t = np.linspace(0.05, 0.85, 50)
    h = 1e-6
    th, w, a, j = traj.joint(t)
    tau, dtau = m.inverse_dynamics(th, w, a, j)
    taup, _ = m.inverse_dynamics(*traj.joint(t + h))
    taum, _ = m.inverse_dynamics(*traj.joint(t - h))
    assert np.allclose(dtau, (taup - taum) / (2 * h), rtol=1e-6, atol=1e-8)


def test_joint_derivatives_match_finite_differences():
    traj = Trajectory([Pose(0.0, 1.0, 2.0), Pose(0.3, 1.5, 1.2), Pose(0.5, 0.5, 1.0)])
    t = np.linspace(0.01, 0.49, 40)
    h = 1e-6
    th, w, a, j = traj.joint(t)
    thp, wp, ap, _ = traj.joint(t + h)
    thm, wm, am, _ = traj.joint(t - h)
    assert np.allclose(w, (thp - thm) / (2 * h), atol=1e-6)
    assert np.allclose(a, (wp - wm) / (2 * h), atol=1e-4)
    assert np.allclose(j, (ap - am) / (2 * h), rtol=1e-5, atol=1e-2)


def test_polar_waypoints_equal_joint_waypoints():
    p = ScaraParams()
    th1, th2 = polar_to_joint(0.85, math.pi, p)
    assert (th1, th2) == pytest.approx((math.pi, math.pi))
    th1, th2 = polar_to_joint(0.455, math.pi, p)
    assert 0.5 * (th1 - th2) == pytest.approx(math.radians(70), abs=1e-3)
    with pytest.raises(ValueError, match="out of reach"):
        polar_to_joint(1.2, 0.0, p)


def test_initial_state_at_rest():
    ref = build_reference(Trajectory.extend_retract(math.radians(70), 0.0), ScaraParams(), DT, 10)
    m = ScaraModel(ScaraParams(), "none")
    assert np.allclose(ref.x_star[0], m.rest_state(math.pi + math.radians(70), math.pi - math.radians(70)))


def test_open_loop_feedforward_tracks_on_the_fmu(fmu_path):
    """u* fed open-loop to the friction-free C plant follows x*: plant and reference agree."""
    from cosim.fmu.plant import FmuPlant

    ref = build_reference(Trajectory.extend_retract(math.radians(70), 0.0), ScaraParams(), DT, 1501)
    p = FmuPlant(fmu_path)
    names = ("theta1", "theta2", "theta_m1", "theta_m2")
    p.instantiate(parameters={"friction_model": "none"}, start=dict(zip(names, ref.x_star[0, :4], strict=True)))
    err = 0.0
    for i in range(1500):
        p.set_inputs(0.5 * (ref.u_star[i] + ref.u_star[i + 1]))  # ZOH of the step mean: no half-step lag
        p.do_step(i * DT, DT)
        err = max(err, float(np.abs(p.read()[:2] - ref.theta[i + 1]).max()))
    p.terminate()
    assert err < 2e-6  # rad over 0.3 s of the extension, no feedback at all


def test_first_order_recursion_is_scipys_lfilter_bit_for_bit():
    """The reference's transmission-deflection filter replaced scipy.signal.lfilter (an import of ~1 s)."""
    from scipy.signal import lfilter

    from controller.reference import _first_order

    x = np.random.default_rng(0).normal(size=5000)
    for b0, b1, phi, z0 in ((0.3, 0.2, 0.97, 0.1), (1e-6, 2e-6, 0.999999, -3.0)):
        want = lfilter([b0, b1], [1.0, -phi], x, zi=[z0])[0]
        assert np.array_equal(_first_order(b0, b1, phi, x, z0), want)


def test_no_subnormal_numbers_in_the_reference(paper_ref):
    """The decaying deflection transient used to reach 1e-317: every solver then ran ~100 times slower."""
    tiny = np.finfo(float).tiny
    for name, v in paper_ref.__dict__.items():
        if isinstance(v, np.ndarray):
            assert np.all((v == 0.0) | (np.abs(v) >= tiny)), name
    assert np.any(paper_ref.u_star[-100:] == 0.0)  # the standstill at the end is exactly zero now
