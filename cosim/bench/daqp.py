"""A peer for ``cosim bench``: DAQP's own branch and bound for mixed-integer QPs on the same instances.

Problem (28) for DAQP (``0.5 x'Hx + f'x``, ``blower <= A x <= bupper``) in
``x = [z (2N), sigma (N)]``: the simple bounds are the voltage box on ``z``
and ``0 <= sigma <= 1`` marked binary (sense 16); the sharing is big-M on
``z - zfix`` with the box as M; ``S`` is equalities on ``sigma`` (sense 5).
``sigma`` carries the cost ``eps (sigma - 1/2)^2``, equal for 0 and 1, so
that ``H`` is positive definite without changing the optimum. The matrices
are built before the clock starts; the time is that of ``daqp.solve``.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["daqp_installed", "DaqpMiqp"]


def daqp_installed() -> bool:
    try:
        import daqp  # noqa: F401
    except ImportError:
        return False
    return True


class DaqpMiqp:
    """DAQP's MIQP for one ``(N, Ns)``; :meth:`build` per instance, :meth:`solve` timed."""

    def __init__(self, N: int, Ns: int) -> None:
        self.N, self.Ns = N, Ns

    def build(self, H, f, lb, ub, zfix, last_sigma):
        N, n2 = self.N, 2 * self.N
        nx = n2 + N
        eps = 1e-9 * float(np.trace(H)) / n2
        Hx = np.zeros((nx, nx))
        Hx[:n2, :n2] = 2.0 * H  # DAQP's 0.5 x'Hx
        Hx[n2:, n2:] = 2.0 * eps * np.eye(N)
        fx = np.concatenate([2.0 * f, -eps * np.ones(N)])
        rows, lo, hi, sense = [], [], [], []
        for i in range(N):
            for j, served_when in ((2 * i, 1), (2 * i + 1, 0)):
                a = np.zeros(nx)
                a[j] = 1.0
                # served: z_j in [lb_j, ub_j]; unserved: z_j = zfix_j. With s = served (sigma or 1 - sigma):
                # z_j - zfix_j <= (ub_j - zfix_j) s   and   z_j - zfix_j >= (lb_j - zfix_j) s
                for bound, is_upper in ((ub[j], True), (lb[j], False)):
                    r = a.copy()
                    m = bound - zfix[j]
                    if served_when == 1:  # s = sigma_i
                        r[n2 + i] = -m
                        rhs = zfix[j]
                    else:  # s = 1 - sigma_i
                        r[n2 + i] = m
                        rhs = zfix[j] + m
                    rows.append(r)
                    lo.append(-1e30 if is_upper else rhs)
                    hi.append(rhs if is_upper else 1e30)
                    sense.append(0)
        for i in range(max(self.Ns - 1, 0), N - 1):  # alternation after the switch horizon
            r = np.zeros(nx)
            r[n2 + i] = r[n2 + i + 1] = 1.0
            rows.append(r)
            lo.append(1.0)
            hi.append(1.0)
            sense.append(5)
        A = np.array(rows)
        blo = np.concatenate([lb, np.zeros(N), lo])
        bhi = np.concatenate([ub, np.ones(N), hi])
        sen = np.concatenate([np.zeros(n2, np.int32), np.full(N, 16, np.int32), np.array(sense, np.int32)])
        if self.Ns == 0:
            blo[n2] = bhi[n2] = 1.0 - last_sigma
            sen[n2] = 5
        return Hx, fx, A, bhi, blo, sen

    def solve(self, Hx, fx, A, bhi, blo, sen):
        """``(sigma, seconds, exitflag)``."""
        import daqp

        t0 = time.perf_counter()
        x, _, exitflag, _ = daqp.solve(Hx, fx, A, bhi, blo, sen)
        dt = time.perf_counter() - t0
        return np.round(x[2 * self.N :]).astype(np.int8), dt, exitflag
