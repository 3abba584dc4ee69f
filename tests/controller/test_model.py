"""The model as the product has it once (the C of fmu_plant/model/scara_dyn.c, through controller.model) against
the equations written again in the tests (tests/independent_model.py): parameters, mechanics, vectorisation."""

import math

import numpy as np
import pytest

from controller.model import ParameterError, ScaraModel, ScaraParams
from tests import independent_model as ind


def states(n, seed):
    m = ScaraModel(ScaraParams(), "none")
    rng = np.random.default_rng(seed)
    x = m.rest_state(math.pi + 0.7, math.pi - 0.3) + rng.normal(0, [0.4, 0.4, 5, 5, 2, 2, 50, 50], (n, 8))
    return x, rng.normal(0, 1, (n, 2)), rng.normal(0, 0.01, (n, 2))


def test_lumped_constants_match_the_model_page():
    m = ScaraModel(ScaraParams())
    assert (m.a1, m.a2, m.b, m.s) == pytest.approx((0.3855, 0.1485, 0.1710, 0.03285), abs=5e-6)
    assert m.j == pytest.approx(0.00618, abs=5e-6)
    assert (m.a1, m.a2, m.b, m.s, m.j) == pytest.approx(ind.inertia(ScaraParams()), rel=1e-15)


@pytest.mark.parametrize("friction", ["none", "sigmoid"])
def test_the_c_dynamics_equal_the_independent_model(friction):
    """Right-hand side (with a disturbance torque), mass matrix and energy at 200 random states: to round-off."""
    p = ScaraParams(M_L=0.27, F_c1=0.02)
    c, n = ScaraModel(p, friction), ind.ScaraModel(p, friction)
    x, u, d = states(200, 3)
    assert np.allclose(c.deriv(x, u, d), n.deriv(x, u, d), rtol=1e-12, atol=1e-12)
    assert np.allclose(c.mass_matrix(x), n.mass_matrix(x), rtol=1e-14, atol=0)
    assert np.allclose(c.energy(x), n.energy(x), rtol=1e-13, atol=0)
    xl, yl = c.load_position(x[:, 0], x[:, 1])
    assert np.allclose(np.stack([xl, yl]), np.stack(n.load_position(x[:, 0], x[:, 1])), rtol=0, atol=1e-15)


def test_the_c_jacobian_and_inverse_dynamics_equal_the_independent_ones():
    p = ScaraParams()
    c, n = ScaraModel(p, "none"), ind.ScaraModel(p, "none")
    x, u, _ = states(100, 4)
    A = c.jacobian(x)
    assert np.allclose(A, ind.jacobian(n, x), rtol=1e-11, atol=1e-11 * np.abs(A).max())
    th, w, a, j = x[:, 0:2], x[:, 4:6], u, 10 * u[::-1]
    tau, dtau = c.inverse_dynamics(th, w, a, j)
    tau_n, dtau_n = ind.arm_torque(n, th, w, a, j)
    assert np.allclose(tau, tau_n, rtol=1e-13, atol=1e-15) and np.allclose(dtau, dtau_n, rtol=1e-12, atol=1e-14)


def modal_frequencies(alpha):
    import scipy.linalg as sl

    m = ScaraModel(ScaraParams(), "none")
    p = m.params
    x = m.rest_state(math.pi + alpha, math.pi - alpha)
    M = np.zeros((4, 4))
    M[:2, :2] = m.mass_matrix(x)
    M[2, 2], M[3, 3] = p.Jm1, p.Jm2
    K = np.zeros((4, 4))
    for i, (k, n) in enumerate(((p.k1, p.n1), (p.k2, p.n2))):
        g = np.zeros(4)
        g[i], g[2 + i] = -1.0, 1.0 / n
        K += k * np.outer(g, g)
    w2 = sl.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0, None))[2:] / (2 * math.pi)


def test_flexible_modes_46_to_82_hz_along_the_stroke():
    f = np.array([modal_frequencies(a) for a in np.radians(np.linspace(0, 70, 15))])
    assert f.min() == pytest.approx(46, abs=0.5)
    assert f.max() == pytest.approx(82, abs=0.5)


def test_parameters_validated():
    with pytest.raises(ParameterError, match="Jm1"):
        ScaraParams(Jm1=0.0)
    with pytest.raises(ParameterError, match="unknown model parameter"):
        ScaraParams().replace(Jm3=1.0)
    with pytest.raises(ParameterError, match="u_m < u_M"):
        ScaraParams(u_m=1.0, u_M=-1.0)
    with pytest.raises(ParameterError, match="finite"):
        ScaraParams(k1=float("nan"))
    assert ScaraParams().replace(M_L=0.3).M_L == 0.3


def test_power_balance_checks_the_velocity_terms():
    """dE/dt along the C's f equals input power minus dissipation (the energy's derivative by complex step on the
    independent model): wrong velocity terms in either break it."""
    p = ScaraParams()
    c, n = ScaraModel(p, "none"), ind.ScaraModel(p, "none")
    x, u, _ = states(5, 0)
    for xi, ui in zip(x, u, strict=True):
        f = c.deriv(xi, ui)
        h = 1e-30  # complex step: dE/dt to machine precision
        dE = n.energy(xi + 1j * h * f).imag / h
        ddelta = xi[6:8] / c.n - xi[4:6]
        power = np.sum(c.K * ui * xi[6:8]) - np.sum(c.d * ddelta**2) - np.sum(c.bm * xi[6:8] ** 2)
        assert dE == pytest.approx(power, rel=1e-11)


def test_vectorised_equals_loop():
    m = ScaraModel(ScaraParams(), "sigmoid")
    X, U, _ = states(7, 1)
    batch = m.deriv(X, U)
    for i in range(7):
        assert np.array_equal(batch[i], m.deriv(X[i], U[i]))


def test_sigmoid_friction_opposes_motion():
    p = ScaraParams()
    x = ScaraModel(p).rest_state(math.pi, math.pi)
    x[6] = 10.0
    u = np.zeros(2)
    drag = ScaraModel(p, "sigmoid").deriv(x, u)[6] - ScaraModel(p, "none").deriv(x, u)[6]
    assert drag * p.Jm1 == pytest.approx(-p.F_c1 * math.tanh(10.0 / p.v_s), rel=1e-9)
