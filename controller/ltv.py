"""LTV prediction model along the reference (docs/controllers.md, Prediction model).

``A_k = df/dx (x*(k Ts))`` analytically, by the plant's own dynamics in C (friction omitted: ``x*``, ``u*`` are
friction-free and friction is part of the disturbance), and its ZOH
discretisation at ``Ts`` by one ``expm`` of the augmented matrix
``[[A, B], [0, 0]] Ts``. Everything depends only on the reference, so it is
computed once per scenario, before the loop.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from .model import ScaraModel

__all__ = ["jacobian", "zoh", "ltv_along", "prediction_model"]


def prediction_model(params):
    """The nominal friction-free model of a parameter set: the two-axis arm's or the four-axis machine's."""
    from .model4 import Scara4Model, four_axis

    if four_axis(params):
        return Scara4Model(params)
    return ScaraModel(params, "none")


def jacobian(model: ScaraModel, x: np.ndarray) -> np.ndarray:
    """``df/dx`` of the friction-free model at states ``x``, shape ``(..., 8, 8)`` (the plant's dynamics, in C)."""
    return model.jacobian(x)


def zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold ``(A^d, B^d)`` for a stack of ``A`` ``(K, n, n)`` and ``B`` constant ``(n, m)`` or one per
    ``A`` ``(K, n, m)``."""
    A = np.asarray(A, dtype=float)
    K, n = A.shape[0], A.shape[-1]
    m = B.shape[-1]
    aug = np.zeros((K, n + m, n + m))
    aug[:, :n, :n] = A * Ts
    aug[:, :n, n:] = B * Ts
    E = expm(aug)
    return E[:, :n, :n].copy(), E[:, :n, n:].copy()


def ltv_along(model, x_star: np.ndarray, Ts: float, u_star: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """ZOH LTV matrices ``(A^d_k, B^d_k)`` at every reference sample ``(x_star[k], u_star[k])`` (the four-axis
    machine's ``B`` depends on the state, and so its ``A`` on the input)."""
    if hasattr(model, "input_matrix"):
        return zoh(model.jacobian(x_star, u_star), model.input_matrix(x_star), Ts)
    return zoh(jacobian(model, x_star), model.B, Ts)
