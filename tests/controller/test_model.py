"""The nominal numpy model: parameters, mechanics, vectorisation."""

import math

import numpy as np
import pytest

from controller.model import ParameterError, ScaraModel, ScaraParams


def test_lumped_constants_match_model_md():
    a1, a2, b, s, j = ScaraParams().inertia
    assert (a1, a2, b, s) == pytest.approx((0.3855, 0.1485, 0.1710, 0.03285), abs=5e-6)
    assert j == pytest.approx(0.00618, abs=5e-6)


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


def test_power_balance_checks_coriolis_terms():
    """dE/dt along f equals input power minus dissipation: wrong h breaks it."""
    m = ScaraModel(ScaraParams(), "none")
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = m.rest_state(math.pi + 0.7, math.pi - 0.3) + rng.normal(0, [0.1, 0.1, 5, 5, 2, 2, 50, 50])
        u = rng.normal(0, 1, 2)
        f = m.deriv(x, u)
        h = 1e-30  # complex step: dE/dt to machine precision
        dE = m.energy(x + 1j * h * f).imag / h
        ddelta = x[6:8] / m.n - x[4:6]
        power = np.sum(m.K * u * x[6:8]) - np.sum(m.d * ddelta**2) - np.sum(m.bm * x[6:8] ** 2)
        assert dE == pytest.approx(power, rel=1e-11)


def test_vectorised_equals_loop():
    m = ScaraModel(ScaraParams(), "sigmoid")
    rng = np.random.default_rng(1)
    X = rng.normal(0, 1, (7, 8))
    U = rng.normal(0, 1, (7, 2))
    batch = m.deriv(X, U)
    for i in range(7):
        assert np.array_equal(batch[i], m.deriv(X[i], U[i]))


def test_sigmoid_friction_opposes_motion():
    m = ScaraModel(ScaraParams(), "sigmoid")
    x = m.rest_state(math.pi, math.pi)
    x[6] = 10.0
    assert m.friction_torque(x)[0] == pytest.approx(m.params.F_c1, rel=1e-6)
    assert ScaraModel(ScaraParams(), "none").friction_torque(x)[0] == 0.0
