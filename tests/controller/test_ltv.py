import math

import numpy as np
import pytest
from scipy.linalg import expm

from controller.ltv import jacobian, zoh
from controller.model import ScaraModel, ScaraParams


@pytest.mark.parametrize("seed", range(4))
def test_jacobian_matches_finite_differences(seed):
    """The C Jacobian against central differences of the C right-hand side."""
    m = ScaraModel(ScaraParams(), "none")
    rng = np.random.default_rng(seed)
    x = m.rest_state(math.pi + 0.8, math.pi - 0.4) + rng.normal(0, [0.2, 0.2, 1, 1, 3, 3, 100, 100])
    x[2:4] = m.n * x[0:2] + rng.normal(0, 0.1, 2)
    u = rng.normal(size=2)
    A = jacobian(m, x)
    J = np.empty((8, 8))
    for i in range(8):
        h = 1e-6 * max(1.0, abs(x[i]))
        e = np.zeros(8)
        e[i] = h
        J[:, i] = (m.deriv(x + e, u) - m.deriv(x - e, u)) / (2 * h)
    assert np.allclose(A, J, rtol=1e-6, atol=1e-6 * np.abs(J).max())


def test_jacobian_batched():
    m = ScaraModel(ScaraParams(), "none")
    X = np.random.default_rng(1).normal(size=(5, 8))
    A = jacobian(m, X)
    assert A.shape == (5, 8, 8)
    for i in range(5):
        assert np.allclose(A[i], jacobian(m, X[i]))


def test_zoh_matches_integral_of_expm():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 4, 4))
    B = rng.normal(size=(4, 2))
    Ad, Bd = zoh(A, B, 1e-2)
    r = np.linspace(0, 1e-2, 2001)
    for i in range(3):
        assert np.allclose(Ad[i], expm(A[i] * 1e-2))
        integrand = np.array([expm(A[i] * t) @ B for t in r])
        assert np.allclose(Bd[i], np.trapezoid(integrand, r, axis=0), rtol=1e-6)
