"""The four-axis UKF: its process model against the nominal model, the compiled filter against filterpy's
equations on the same process model, and the options it refuses."""

import dataclasses
import math

import numpy as np
import pytest

from controller.base import Measurement
from controller.model4 import Scara4Model
from controller.reference import Trajectory
from controller.reference4 import AxisProfile, Trajectory4, build_reference4
from controller.ukf import UkfEstimator, UkfOptions
from controller.ukf_model4 import NZ4, process_model4, propagate4_batch
from fmu_plant.model.scara4 import Scara4Params

Q = tuple(2 * math.pi / 2**b for b in (12, 12, 16, 16))


@pytest.fixture(scope="module")
def ref():
    traj = Trajectory4(
        Trajectory.extend_retract(math.radians(70), 0.0, move_s=0.3, dwell_s=0.1),
        AxisProfile(((0.0, 0.02), (0.15, 0.0))),
        AxisProfile(((0.05, 0.0), (0.3, 1.0))),
    )
    return build_reference4(traj, Scara4Params(), 1e-3, 900)


def test_stick_slip_holds_a_motor_at_rest_and_lets_a_driven_one_go(ref):
    """The Karnopp process model: at rest at the end of the move, a disturbance torque within stiction leaves the
    wrist's motor exactly where it was; one above it moves it, and the sigmoid model moves it either way."""
    p = Scara4Params()
    k = len(ref.t) - 5  # the final pose, at rest
    out = np.empty((3, NZ4))
    Z = np.zeros((3, NZ4))
    Z[1, 19] = 0.5 * p.stiction_ratio * p.F_c4  # within stiction
    Z[2, 19] = 3.0 * p.stiction_ratio * p.F_c4  # above it
    for friction, moved in (("karnopp", [False, False, True]), ("sigmoid", [False, True, True])):
        propagate4_batch(process_model4(p, friction), Z, ref.x_star[k], ref.x_star[k + 1], ref.u_star[k], 2e-4, 5,
                         out)  # fmt: skip
        assert [bool(abs(out[r, 7]) > 1e-12) for r in range(3)] == moved, friction
        if friction == "karnopp":
            assert out[1, 7] == 0.0 and out[1, 15] == 0.0  # exactly stuck: angle and rate


def test_the_process_model_is_the_nominal_model_without_friction(ref):
    """Friction off and no disturbance: the sigma points' propagation is the nominal model's RK4 from the
    reference plus the deviation, less the next reference; the disturbance states pass through."""
    p = dataclasses.replace(Scara4Params(), F_c1=0.0, F_c2=0.0, F_c3=0.0, F_c4=0.0, F_cz=0.0, eta_s=1.0)
    model, pm = Scara4Model(p), process_model4(p)
    rng = np.random.default_rng(4)
    Z = np.zeros((5, NZ4))
    Z[:, :16] = rng.normal(0.0, 1e-4, (5, 16))
    Z[:, 16:] = rng.normal(0.0, 1e-3, (5, 4))
    k = 200  # mid-move: every axis moving
    out = np.empty_like(Z)
    propagate4_batch(pm, Z, ref.x_star[k], ref.x_star[k + 1], ref.u_star[k], 2e-4, 5, out)
    for r in range(5):
        x = ref.x_star[k] + Z[r, :16]
        for _ in range(5):  # the disturbance is an additive motor torque: as a voltage, d / K
            x = model.rk4(x, ref.u_star[k] + Z[r, 16:] / p.K, 2e-4)
        np.testing.assert_allclose(out[r, :16], x - ref.x_star[k + 1], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(out[:, 16:], Z[:, 16:])


@pytest.mark.parametrize(("measurement", "friction"), [("point", "sigmoid"), ("interval", "sigmoid"),
                                                      ("point", "karnopp")])  # fmt: skip
def test_compiled_equals_filterpy(ref, measurement, friction):
    """300 samples of quantised, offset measurements through the move, the lift's stroke and the hand's turn, each
    from the same state: the compiled filter and filterpy's equations (both on the compiled process model)
    agree to round-off."""
    rng = np.random.default_rng(11)
    q = np.array(Q)
    opts = {"resolution_rad": Q, "measurement": measurement, "friction": friction}
    est = {impl: UkfEstimator(ref, Scara4Params(M_L=0.2), UkfOptions(impl=impl, **opts))
           for impl in ("compiled", "filterpy")}  # fmt: skip
    offset = rng.uniform(0, 1, 4) * q
    diff, dev = np.zeros(16), np.zeros(16)
    c, f = est["compiled"], est["filterpy"]
    for j in range(300):
        y = q * np.round((ref.theta_m[j] + offset + rng.normal(0, 1e-4, 4) * q / q.max()) / q)
        u = ref.u_star[max(j - 1, 0)]
        if j > 0:  # the same state before each step: a whole replay amplifies round-off through the codes
            c.kf.x, c.kf.P = f.kf.x.copy(), f.kf.P.copy()
        a, b = c.update(j, Measurement(j * 1e-3, y), u), f.update(j, Measurement(j * 1e-3, y), u)
        diff, dev = np.maximum(diff, np.abs(a - b)), np.maximum(dev, np.abs(b - ref.x_star[j]))
        np.testing.assert_allclose(c.disturbance, f.disturbance, rtol=1e-9, atol=1e-15)
    assert np.all(dev > 0) and np.all(diff <= 1e-9 * dev)  # each state, to 1e-9 of its estimate's excursion


@pytest.mark.parametrize("friction", ["sigmoid", "karnopp"])
def test_payload_state_acts_as_the_models_payload_moved(ref, friction):
    """The payload state moves every lumped inertia and the lifted mass as ``M_L`` does (``scara4_inertia``): a
    point with payload deviation ``dm`` propagates as the model built at ``M_L + dm`` without it, mid-move (every
    axis accelerating) and at rest under gravity; below zero payload the point is held at zero."""
    p = Scara4Params()
    rng = np.random.default_rng(7)
    for k in (200, len(ref.t) - 5):
        for dm in (-0.15, -0.05, 0.12, -0.4):
            z = np.zeros(NZ4 + 1)
            z[:16] = rng.normal(0.0, 1e-5, 16)
            z[16:20] = rng.normal(0.0, 1e-3, 4)
            z[NZ4] = dm
            out, want = np.empty((1, NZ4 + 1)), np.empty((1, NZ4))
            args = (ref.x_star[k], ref.x_star[k + 1], ref.u_star[k], 2e-4, 5)
            propagate4_batch(process_model4(p, friction, NZ4), z[None, :], *args, out)
            moved = dataclasses.replace(p, M_L=max(p.M_L + dm, 0.0))
            propagate4_batch(process_model4(moved, friction), z[None, :NZ4].copy(), *args, want)
            np.testing.assert_allclose(out[0, :NZ4], want[0], rtol=1e-11, atol=1e-14)
            assert out[0, NZ4] == dm  # the state itself passes through
            base = np.empty((1, NZ4))
            propagate4_batch(process_model4(p, friction), z[None, :NZ4].copy(), *args, base)
            assert np.max(np.abs(base[0] - want[0])) > 1e-9  # the payload does move the propagation


def test_the_payload_estimating_filter_equals_filterpy_and_finds_the_payload(ref):
    """With the payload as a state (the model told 0.2 kg, the measurements from the reference: no payload
    change seen), the compiled filter and filterpy's equations agree to round-off at every sample."""
    q = np.array(Q)
    opts = UkfOptions(resolution_rad=Q, estimate_payload=True, payload_init_std=0.1)
    est = {impl: UkfEstimator(ref, Scara4Params(M_L=0.2), dataclasses.replace(opts, impl=impl))
           for impl in ("compiled", "filterpy")}  # fmt: skip
    c, f = est["compiled"], est["filterpy"]
    assert c.nz == NZ4 + 1 and c.P0[NZ4, NZ4] == pytest.approx(0.01)
    rng = np.random.default_rng(3)
    offset = rng.uniform(0, 1, 4) * q
    for j in range(200):
        y = q * np.round((ref.theta_m[j] + offset) / q)
        u = ref.u_star[max(j - 1, 0)]
        if j > 0:
            c.kf.x, c.kf.P = f.kf.x.copy(), f.kf.P.copy()
        a, b = c.update(j, Measurement(j * 1e-3, y), u), f.update(j, Measurement(j * 1e-3, y), u)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-13)
        assert c.info()["payload"] == pytest.approx(f.info()["payload"], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("change", [{"estimate_friction": True}, {"update_rate": "encoder"}])
def test_options_of_the_two_axis_filter_are_refused(ref, change):
    with pytest.raises(ValueError, match="four-axis filter"):
        UkfEstimator(ref, Scara4Params(), UkfOptions(resolution_rad=Q, **change), ref_fine=ref)
