"""Prediction matrices: the corrected velocity form for LTV systems (docs/controllers.md, Velocity form)
and the standard (not offset-free) LTV prediction.

Velocity form, for ``p = 0..N-1``, ``dA = A_{k+p} - A_{k+p-1}``,
``dB = B_{k+p} - B_{k+p-1}``, ``E_p`` the selector of ``u^v_{k+p}`` in ``U^v``::

    T_{p+1} = A_{k+p} T_p + dA sum_{j<p} T_j                                T_0 = I
    S_{p+1} = A_{k+p} S_p + B_{k+p} E_p + dA sum_{j<p} S_j + dB sum_{j<p} E_j   S_0 = 0
    M_{p+1} = A_{k+p} M_p + dA (I + sum_{j<p} M_j)                          M_0 = 0
    L_{p+1} = A_{k+p} L_p + dA sum_{j<p} L_j + dB                           L_0 = 0
    Tbar_{p+1} = Tbar_p + C T_{p+1}  (same for S, M, L);  Nbar = I

so that the stacked errors ``[y~_{k+1}; ...; y~_{k+N}]`` are
``Tbar x^v_k + Sbar U^v + Mbar x~_{k-1} + Lbar u~_{k-1} + Nbar y~_k`` exactly,
for any LTV system with a constant unknown additive disturbance.

All functions accept an array ``k`` of sample indices and then return one
more leading dimension: the whole trajectory is precomputed in one call.
"""

from __future__ import annotations

import numpy as np

__all__ = ["velocity_form", "standard_form"]


def _check(A, B, C, k, N):
    A, B, C = np.asarray(A, float), np.asarray(B, float), np.asarray(C, float)
    k = np.asarray(k)
    if A.ndim != 3 or B.ndim != 3 or C.ndim != 2:
        raise ValueError("expected A (K, n, n), B (K, n, m), C (p, n)")
    if np.any(k < 1) or np.any(k + N - 1 >= A.shape[0]):
        raise ValueError(f"need 1 <= k and k + N - 1 < len(A) = {A.shape[0]}; got k in [{k.min()}, {k.max()}]")
    return A, B, C, k


def velocity_form(A, B, C, k, N: int):
    """Velocity-form prediction matrices at sample(s) ``k``.

    Parameters
    ----------
    A : array, shape (K, n, n)
        ZOH state matrices ``A[k]`` of controller sample ``k``.
    B : array, shape (K, n, m)
    C : array, shape (p, n)
    k : int or array of int
        Current sample(s); needs ``1 <= k`` and ``k + N - 1 < K``.
    N : int
        Prediction horizon.

    Returns
    -------
    Tbar, Sbar, Mbar, Lbar, Nbar : arrays
        Shapes ``(N p, n)``, ``(N p, N m)``, ``(N p, n)``, ``(N p, m)``, ``(N p, p)``,
        each with a leading ``len(k)`` dimension when ``k`` is an array.
    """
    A, B, C, k = _check(A, B, C, k, N)
    scalar = k.ndim == 0
    k = np.atleast_1d(k)
    nb = k.size
    n, m, p = A.shape[1], B.shape[2], C.shape[0]
    eye = np.broadcast_to(np.eye(n), (nb, n, n))
    T = eye.copy()
    S = np.zeros((nb, n, N * m))
    Mm = np.zeros((nb, n, n))
    L = np.zeros((nb, n, m))
    sumT = np.zeros_like(T)  # sums over j < p
    sumS = np.zeros_like(S)
    sumM = np.zeros_like(Mm)
    sumL = np.zeros_like(L)
    sumE = np.zeros((N * m, N * m))[:m]  # sum_{j<p} E_j, shape (m, N m)
    Tb = np.zeros((nb, N * p, n))
    Sb = np.zeros((nb, N * p, N * m))
    Mb = np.zeros((nb, N * p, n))
    Lb = np.zeros((nb, N * p, m))
    accT = np.zeros((nb, p, n))
    accS = np.zeros((nb, p, N * m))
    accM = np.zeros((nb, p, n))
    accL = np.zeros((nb, p, m))
    for q in range(N):
        Ak, Ap = A[k + q], A[k + q - 1]
        Bk, Bp = B[k + q], B[k + q - 1]
        dA, dB = Ak - Ap, Bk - Bp
        Ep = np.zeros((m, N * m))
        Ep[:, q * m : (q + 1) * m] = np.eye(m)
        T_new = Ak @ T + dA @ sumT
        S_new = Ak @ S + Bk @ Ep + dA @ sumS + dB @ sumE
        M_new = Ak @ Mm + dA @ (eye + sumM)
        L_new = Ak @ L + dA @ sumL + dB
        sumT, sumS, sumM, sumL = sumT + T, sumS + S, sumM + Mm, sumL + L
        sumE = sumE + Ep
        T, S, Mm, L = T_new, S_new, M_new, L_new
        accT, accS, accM, accL = accT + C @ T, accS + C @ S, accM + C @ Mm, accL + C @ L
        rows = slice(q * p, (q + 1) * p)
        Tb[:, rows], Sb[:, rows], Mb[:, rows], Lb[:, rows] = accT, accS, accM, accL
    Nb = np.broadcast_to(np.tile(np.eye(p), (N, 1)), (nb, N * p, p)).copy()
    out = (Tb, Sb, Mb, Lb, Nb)
    return tuple(o[0] for o in out) if scalar else out


def standard_form(A, B, C, k, N: int):
    """Plain LTV prediction ``[y~_{k+1}; ...; y~_{k+N}] = Phi x~_k + Gamma U~`` (no offset-free action).

    Returns ``Phi`` ``(N p, n)`` and ``Gamma`` ``(N p, N m)`` (leading ``len(k)`` when ``k`` is an array).
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    C = np.asarray(C, float)
    k = np.asarray(k)
    if np.any(k < 0) or np.any(k + N - 1 >= A.shape[0]):
        raise ValueError(f"need 0 <= k and k + N - 1 < len(A) = {A.shape[0]}")
    scalar = k.ndim == 0
    k = np.atleast_1d(k)
    nb, n, m, p = k.size, A.shape[1], B.shape[2], C.shape[0]
    X = np.broadcast_to(np.eye(n), (nb, n, n)).copy()  # x~_{k+q} = X x~_k + W U~
    W = np.zeros((nb, n, N * m))
    Phi = np.zeros((nb, N * p, n))
    Gam = np.zeros((nb, N * p, N * m))
    for q in range(N):
        Ak, Bk = A[k + q], B[k + q]
        W = Ak @ W
        W[:, :, q * m : (q + 1) * m] += Bk
        X = Ak @ X
        rows = slice(q * p, (q + 1) * p)
        Phi[:, rows] = C @ X
        Gam[:, rows] = C @ W
    return (Phi[0], Gam[0]) if scalar else (Phi, Gam)
