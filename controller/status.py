"""One status enum for every solver and backend (acados style)."""

from __future__ import annotations

from enum import IntEnum

__all__ = ["SolverStatus"]


class SolverStatus(IntEnum):
    OPTIMAL = 0
    FALLBACK_SHIFTED = 1  # solver failed: previous plan shifted by one sample
    FALLBACK_CANDIDATE = 2  # solver failed, no plan: best feasible candidate
    FAILED = 3
    MAX_ITER = 4
    INFEASIBLE = 5
