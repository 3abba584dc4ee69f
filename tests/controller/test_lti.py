"""The industrial LTI baseline: discretisation and switching law."""

import math

import numpy as np
import pytest
from scipy import signal

from controller.base import Measurement
from controller.lti import LtiController, LtiTuning, _Cascade, controller_sections, tustin
from controller.model import ScaraParams
from controller.reference import Trajectory, build_reference
from controller.topology import Topology

T = 2e-4


def analytic(tu: LtiTuning, kp: float, f_hz: np.ndarray) -> np.ndarray:
    s = 2j * np.pi * f_hz
    w = 2 * np.pi
    wn, wl = w * tu.notch_hz, w * tu.lowpass_hz
    return (
        kp
        * (s + w * tu.integrator_hz)
        / s
        * (s / (w * tu.lead_zero_hz) + 1)
        / (s / (w * tu.lead_pole_hz) + 1)
        * (s**2 + 2 * tu.notch_zeta_zero * wn * s + wn**2)
        / (s**2 + 2 * tu.notch_zeta_pole * wn * s + wn**2)
        * wl**2
        / (s**2 + 2 * tu.lowpass_zeta * wl * s + wl**2)
    )


def discrete(sections, f_hz):
    H = np.ones(len(f_hz), complex)
    for bz, az in sections:
        _, h = signal.freqz(bz, az, worN=2 * np.pi * f_hz * T)
        H *= h
    return H


def test_tustin_equals_scipy_bilinear():
    b, a = [3.0, 1.0, 7.0], [1.0, 40.0, 900.0]
    bz, az = tustin(b, a, T)
    sb, sa = signal.bilinear(b, a, fs=1 / T)
    assert np.allclose(bz, sb) and np.allclose(az, sa)


def test_notch_prewarped_exactly_at_its_centre():
    tu = LtiTuning()
    bz, az = controller_sections(tu, 1.0, T)[2]
    _, h = signal.freqz(bz, az, worN=[2 * np.pi * tu.notch_hz * T])
    assert abs(h[0]) == pytest.approx(tu.notch_zeta_zero / tu.notch_zeta_pole, rel=1e-9)


def test_discrete_controller_matches_continuous_below_crossover_decades():
    tu = LtiTuning()
    f = np.array([0.5, 5.0, 15.0, 30.0])
    ratio = np.abs(discrete(controller_sections(tu, 1.26, T), f)) / np.abs(analytic(tu, 1.26, f))
    assert np.allclose(ratio, 1.0, atol=2e-3)


def test_cascade_equals_lfilter_of_the_sections():
    sections = controller_sections(LtiTuning(), 0.81, T)
    rng = np.random.default_rng(3)
    e = rng.normal(size=400)
    ref = e.copy()
    for bz, az in sections:
        ref = signal.lfilter(bz, az, ref)
    c = _Cascade(sections)
    out = np.array([c(v) for v in e])
    assert np.allclose(out, ref, rtol=1e-12, atol=1e-12)


@pytest.fixture(scope="module")
def ref():
    return build_reference(Trajectory.extend_retract(math.radians(70), 0.0), ScaraParams(), T, 200)


def test_feedforward_only_when_on_the_reference(ref):
    c = LtiController(ref)
    for j in range(50):
        cmd = c.step(j, Measurement(j * T, ref.theta_m[j]))
        assert np.allclose(cmd.u, ref.u_star[j], atol=1e-12) and cmd.pattern == 0  # the one pattern: both served


def test_periodic_switching_doubles_the_served_command(ref):
    plain, shared = LtiController(ref), LtiController(ref, topology=Topology.from_sharing(True))
    rng = np.random.default_rng(0)
    for j in range(100):
        y = ref.theta_m[j] + rng.normal(0, 1e-3, 2)
        u = plain.step(j, Measurement(j * T, y)).u
        cmd = shared.step(j, Measurement(j * T, y))
        served = 0 if j % 2 == 0 else 1
        assert cmd.pattern == served  # pattern 0 (motor 1) first, then the default successor
        assert cmd.u[1 - served] == 0.0
        assert cmd.u[served] == pytest.approx(2 * u[served], rel=1e-12)


def test_command_clipped_to_the_amplifier(ref):
    c = LtiController(ref, u_limits=(-1.5, 1.5))
    cmd = c.step(0, Measurement(0.0, ref.theta_m[0] + 10.0))
    assert np.all(np.abs(cmd.u) <= 1.5)


@pytest.mark.parametrize("sharing", [True, False])
@pytest.mark.parametrize("limits", [(-10.0, 10.0), (-0.005, 0.005)])  # the second: the amplifier bound active
def test_the_c_library_equals_the_python_reference_bit_for_bit(ref, sharing, limits):
    """Start-up, a noisy move and the bound-active case; after a reset the same again."""
    topo = Topology.from_sharing(sharing)
    c = LtiController(ref, LtiTuning(), topology=topo, u_limits=limits, impl="c")
    py = LtiController(ref, LtiTuning(), topology=topo, u_limits=limits, impl="python")
    rng = np.random.default_rng(3)
    ys = ref.theta_m[:200] + rng.normal(0.0, 2e-3, (200, 2))
    for _ in range(2):
        at_bound = 0
        for j in range(200):
            a, b = c.step(j, Measurement(j * T, ys[j])), py.step(j, Measurement(j * T, ys[j]))
            assert a.pattern == b.pattern and np.array_equal(a.u, b.u), j
            at_bound += bool(np.any(np.abs(a.u) == limits[1]))
        assert (at_bound > 0) == (limits[1] < 1)
        c.reset()
        py.reset()


@pytest.mark.parametrize("amps", [[[1, 2, 3]], [[1, 2], [3]], [[1], [2], [3]]])
def test_the_c_library_takes_any_wiring(amps):
    """Three motors: each amplifier serves its motors in turn (the default successor, pattern 0 first), a served
    motor at its amplifier's size times its command, the others exactly 0 V; the Python reference the same."""
    import ctypes

    from controller.clib import library

    topo = Topology.of(amps, 3)
    lib = library()
    n, k = 3, 1
    b = np.array([[2.0, 0.0, 0.0]] * n).ravel()  # a pure gain of 2 per loop
    a = np.array([[1.0, 0.0, 0.0]] * n).ravel()
    work = ctypes.create_string_buffer(lib.lti_size(n, k))
    dp = ctypes.POINTER(ctypes.c_double)
    ct = topo.to_c()
    assert lib.lti_init(work, n, k, b.ctypes.data_as(dp), a.ctypes.data_as(dp), -10.0, 10.0, ctypes.byref(ct)) == 0
    arr = ctypes.c_double * n
    ref, ustar, y, u, pattern = arr(0.1, 0.2, 0.3), arr(0.01, 0.02, 0.03), arr(0.0, 0.0, 0.0), arr(), ctypes.c_int()
    schedule = topo.schedule(7)
    assert schedule[0] == 0 and all(schedule[j + 1] == topo.successor(schedule[j]) for j in range(6))
    for j in range(7):
        lib.lti_step(work, ref, ustar, y, u, ctypes.byref(pattern))
        assert pattern.value == schedule[j]
        served = topo.served(schedule[j])
        expect = [topo.share_sizes[i] * (ustar[i] + 2 * ref[i]) if served[i] else 0.0 for i in range(n)]
        assert list(u) == pytest.approx(expect, abs=0) and list(u).count(0.0) == n - served.sum()
    assert lib.lti_size(0, 1) == 0 and lib.lti_size(65, 1) == 0
