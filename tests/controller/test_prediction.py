"""The velocity-form LTV prediction is exact under a constant unknown disturbance."""

import numpy as np
import pytest

from controller.prediction import standard_form, velocity_form


def random_ltv(rng, K=40, n=5, m=2, p=2):
    A = np.array([np.eye(n) + 0.3 * rng.normal(size=(n, n)) / np.sqrt(n) for _ in range(K)])
    B = rng.normal(size=(K, n, m))
    C = rng.normal(size=(p, n))
    return A, B, C


@pytest.mark.parametrize("seed", range(5))
def test_velocity_form_exact_with_constant_disturbance(seed):
    rng = np.random.default_rng(seed)
    A, B, C = random_ltv(rng)
    K, n, m = A.shape[0], A.shape[1], B.shape[2]
    N = 8
    w = rng.normal(size=n)  # constant unknown disturbance, never given to the prediction
    u = rng.normal(size=(K, m))
    x = np.zeros((K + 1, n))
    x[0] = rng.normal(size=n)
    for t in range(K):
        x[t + 1] = A[t] @ x[t] + B[t] @ u[t] + w
    y = x @ C.T
    for k in (1, 5, 17, K - N):
        Tb, Sb, Mb, Lb, Nb = velocity_form(A, B, C, k, N)
        assert Tb.shape == (N * 2, n) and Sb.shape == (N * 2, N * m) and Nb.shape == (N * 2, 2)
        Uv = (u[k : k + N] - u[k - 1 : k + N - 1]).ravel()
        pred = Tb @ (x[k] - x[k - 1]) + Sb @ Uv + Mb @ x[k - 1] + Lb @ u[k - 1] + Nb @ y[k]
        true = y[k + 1 : k + N + 1].ravel()
        assert np.linalg.norm(pred - true) / np.linalg.norm(true) < 1e-10


def paper_literal_S(A, B, C, k, N):
    """Sbar from the paper's eq. 21 as printed: (p - 1) blocks of dB before B_{k+p}."""
    n, m = A.shape[1], B.shape[2]
    S = [np.zeros((n, N * m))]
    Sb = np.zeros((0, N * m))
    acc = np.zeros((C.shape[0], N * m))
    for q in range(N):
        dA, dB = A[k + q] - A[k + q - 1], B[k + q] - B[k + q - 1]
        blocks = np.zeros((n, N * m))
        for j in range(max(q - 1, 0)):
            blocks[:, j * m : (j + 1) * m] = dB
        blocks[:, q * m : (q + 1) * m] = B[k + q]
        S.append(A[k + q] @ S[-1] + dA @ sum(S[1:q], np.zeros((n, N * m))) + blocks)
        acc = acc + C @ S[-1]
        Sb = np.vstack([Sb, acc])
    return Sb


def test_the_papers_printed_recursion_is_not_exact_and_ours_is():
    rng = np.random.default_rng(9)
    A, B, C = random_ltv(rng, K=30)
    k, N = 4, 6
    _, Sb, *_ = velocity_form(A, B, C, k, N)
    Uv = rng.normal(size=N * 2)
    wrong = paper_literal_S(A, B, C, k, N) @ Uv
    assert np.linalg.norm(wrong - Sb @ Uv) > 1e-3 * np.linalg.norm(Sb @ Uv)
    # with constant B both agree: the typo only bites for time-varying input matrices
    Bc = np.broadcast_to(B[0], B.shape).copy()
    _, Sc, *_ = velocity_form(A, Bc, C, k, N)
    assert np.allclose(paper_literal_S(A, Bc, C, k, N), Sc)


def test_batched_equals_single():
    rng = np.random.default_rng(2)
    A, B, C = random_ltv(rng)
    ks = np.arange(1, 30)
    batch = velocity_form(A, B, C, ks, 6)
    for i, k in enumerate(ks):
        for a, b in zip(batch, velocity_form(A, B, C, int(k), 6), strict=True):
            assert np.array_equal(a[i], b)


def test_standard_form_exact_without_disturbance_and_biased_with_it():
    rng = np.random.default_rng(4)
    A, B, C = random_ltv(rng)
    K, n, m = A.shape[0], A.shape[1], B.shape[2]
    N, k = 6, 10
    u = rng.normal(size=(K, m))
    for w, exact in ((np.zeros(n), True), (rng.normal(size=n), False)):
        x = np.zeros((K + 1, n))
        x[0] = rng.normal(size=n)
        for t in range(K):
            x[t + 1] = A[t] @ x[t] + B[t] @ u[t] + w
        Phi, Gam = standard_form(A, B, C, k, N)
        pred = Phi @ x[k] + Gam @ u[k : k + N].ravel()
        true = (x[k + 1 : k + N + 1] @ C.T).ravel()
        assert (np.linalg.norm(pred - true) / np.linalg.norm(true) < 1e-10) == exact


def test_k_out_of_range_is_refused():
    A, B, C = random_ltv(np.random.default_rng(0), K=10)
    with pytest.raises(ValueError, match="1 <= k"):
        velocity_form(A, B, C, 0, 3)
    with pytest.raises(ValueError, match="k \\+ N - 1"):
        velocity_form(A, B, C, 8, 3)
