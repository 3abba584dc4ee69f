"""Exact small dense QPs for the single-amplifier MPC, compiled with numba.

For a fixed switching sequence the MIQP is a QP in the active inputs only,
with box bounds (docs/controllers.md, One amplifier)::

    min_z  z' H z + 2 g' z + c     s.t.  lb <= z <= ub

solved by a primal active-set method (finite, exact up to round-off). The
enumeration over a set of sequences prunes by the unconstrained optimum of
each candidate, a lower bound on its cost, so it stays exact.

Status codes are those of :class:`controller.status.SolverStatus`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["box_qp", "solve_sequences", "reduce_sequence", "TIE_ABS"]

TIE_REL = 1e-9  # exact costs within this relative distance of the minimum are ties
TIE_ABS = 1e-300  # only so that a zero minimum still has a tie band


@njit(cache=True)
def tie_band(best):
    """Costs up to this value tie with the minimum ``best``; the lowest sequence index among them wins."""
    return best + TIE_REL * abs(best) + TIE_ABS


@njit(cache=True)
def chol_factor(H, idx, nf, L):
    """Lower Cholesky factor of ``H[idx, idx]`` (first ``nf`` entries of ``idx``) into ``L``; False if not PD."""
    for i in range(nf):
        for j in range(i + 1):
            s = H[idx[i], idx[j]]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                L[i, i] = np.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    return True


@njit(cache=True)
def _chol_solve(H, idx, nf, rhs, out, L):
    """Solve H[idx, idx] x = rhs (first nf entries of idx) by Cholesky; returns False if not PD."""
    if not chol_factor(H, idx, nf, L):
        return False
    chol_substitute(L, nf, rhs, out)
    return True


@njit(cache=True)
def chol_substitute(L, nf, rhs, out):
    """``out = (L L')^-1 rhs``: forward then backward substitution with the factor of :func:`chol_factor`."""
    for i in range(nf):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(nf - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, nf):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@njit(cache=True)
def box_qp(H, g, lb, ub, z, work_idx, work_L, work_v, max_iter=200):
    """Minimise ``z'Hz + 2g'z`` on ``lb <= z <= ub`` (primal active set, feasible start).

    ``z`` holds the solution on return. Returns ``(status, iterations)``:
    0 optimal, 4 iteration limit, 3 failure (``H`` not positive definite).
    """
    n = H.shape[0]
    # state: 0 free, -1 at lower bound, +1 at upper bound
    state = np.zeros(n, np.int64)
    # feasible start: the unconstrained optimum, clipped
    for i in range(n):
        work_idx[i] = i
        work_v[i] = -g[i]
    if not _chol_solve(H, work_idx, n, work_v, z, work_L):
        return 3, 0
    for i in range(n):
        if z[i] <= lb[i]:
            z[i] = lb[i]
            state[i] = -1
        elif z[i] >= ub[i]:
            z[i] = ub[i]
            state[i] = 1
    it = 0
    rhs = np.empty(n)
    zf = np.empty(n)
    while it < max_iter:
        it += 1
        nf = 0
        for i in range(n):
            if state[i] == 0:
                work_idx[nf] = i
                nf += 1
        # equality-constrained optimum on the free set
        for a in range(nf):
            i = work_idx[a]
            s = -g[i]
            for j in range(n):
                if state[j] != 0:
                    s -= H[i, j] * z[j]
            rhs[a] = s
        if nf > 0:
            if not _chol_solve(H, work_idx, nf, rhs, zf, work_L):
                return 3, it
        # step towards it, stopping at the first bound that blocks
        alpha = 1.0
        block = -1
        block_side = 0
        for a in range(nf):
            i = work_idx[a]
            p = zf[a] - z[i]
            if p < 0.0 and zf[a] < lb[i]:
                t = (lb[i] - z[i]) / p
                if t < alpha:
                    alpha, block, block_side = t, i, -1
            elif p > 0.0 and zf[a] > ub[i]:
                t = (ub[i] - z[i]) / p
                if t < alpha:
                    alpha, block, block_side = t, i, 1
        for a in range(nf):
            i = work_idx[a]
            z[i] += alpha * (zf[a] - z[i])
        if block >= 0:
            # pin the blocking variable exactly on its bound (no drift from round-off)
            z[block] = lb[block] if block_side < 0 else ub[block]
            state[block] = block_side
            continue
        # at the free-set optimum: release the bound with the most negative multiplier
        worst = 0.0
        release = -1
        for i in range(n):
            if state[i] == 0:
                continue
            grad = g[i]
            for j in range(n):
                grad += H[i, j] * z[j]
            # at a lower bound optimality needs grad >= 0, at an upper bound grad <= 0
            viol = -grad if state[i] == -1 else grad
            if viol > 1e-14 * (1.0 + abs(grad)) and viol > worst:
                worst, release = viol, i
        if release < 0:
            return 0, it
        state[release] = 0
    return 4, it


@njit(cache=True)
def workspace(n):
    """Scratch arrays of the kernels: Ha, ga, free and fixed indices, Cholesky factor, solver work, z, bounds."""
    return (
        np.empty((n, n)),
        np.empty(n),
        np.empty(n, np.int64),
        np.empty(n, np.int64),
        np.empty((n, n)),
        np.empty(n, np.int64),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
    )


@njit(cache=True)
def gather(H, f, const, zfix, idx_a, na, idx_f, nfx, Ha, ga):
    """Fill ``Ha``, ``ga`` for the free inputs ``idx_a`` with ``idx_f`` fixed at ``zfix``; return the constant."""
    c = const
    for a in range(nfx):
        i = idx_f[a]
        c += 2.0 * f[i] * zfix[i]
        for b in range(nfx):
            c += zfix[i] * H[i, idx_f[b]] * zfix[idx_f[b]]
    for a in range(na):
        i = idx_a[a]
        s = f[i]
        for b in range(nfx):
            s += H[i, idx_f[b]] * zfix[idx_f[b]]
        ga[a] = s
        for b in range(na):
            Ha[a, b] = H[i, idx_a[b]]
    return c


@njit(cache=True)
def reduce_sequence(H, f, const, zfix, seq, sharing, Ha, ga, idx_a, idx_f):
    """Reduced problem of one sequence: active inputs free, the others fixed at ``zfix``.

    Fills ``Ha`` (na x na), ``ga`` and the index arrays; returns ``(na, const_s)``.
    """
    N = seq.shape[0]
    na = 0
    nfx = 0
    for i in range(N):
        if not sharing:
            idx_a[na] = 2 * i
            idx_a[na + 1] = 2 * i + 1
            na += 2
        elif seq[i] == 1:
            idx_a[na] = 2 * i
            idx_f[nfx] = 2 * i + 1
            na += 1
            nfx += 1
        else:
            idx_a[na] = 2 * i + 1
            idx_f[nfx] = 2 * i
            na += 1
            nfx += 1
    c = gather(H, f, const, zfix, idx_a, na, idx_f, nfx, Ha, ga)
    return na, c


@njit(cache=True)
def _na(seq, sharing):
    return seq.shape[0] if sharing else 2 * seq.shape[0]


@njit(cache=True)
def _store(zfix, idx_a, na, za, z_out):
    for i in range(z_out.shape[0]):
        z_out[i] = zfix[i]
    for a in range(na):
        z_out[idx_a[a]] = za[a]


@njit(cache=True)
def _solve_one(H, f, const, lb, ub, zfix, seq, sharing, Ha, ga, idx_a, idx_f, L, work_idx, work_v, za, lba, uba):
    """Exact cost of one sequence; its active inputs are left in ``za`` (indices in ``idx_a``)."""
    na, cs = reduce_sequence(H, f, const, zfix, seq, sharing, Ha, ga, idx_a, idx_f)
    return boxed_cost(Ha, ga, cs, na, lb, ub, idx_a, lba, uba, za, work_idx, L, work_v)


@njit(cache=True)
def boxed_cost(Ha, ga, cs, na, lb, ub, idx_a, lba, uba, za, work_idx, L, work_v):
    """Exact cost of a reduced problem (``na`` free inputs ``idx_a``) under the box; plan in ``za``."""
    for a in range(na):
        lba[a] = lb[idx_a[a]]
        uba[a] = ub[idx_a[a]]
    st, _it = box_qp(Ha[:na, :na], ga[:na], lba[:na], uba[:na], za[:na], work_idx, L, work_v)
    if st != 0:
        return np.inf
    cost = cs
    for a in range(na):
        hz = 0.0
        for b in range(na):
            hz += Ha[a, b] * za[b]
        cost += za[a] * hz + 2.0 * ga[a] * za[a]
    return cost


@njit(cache=True)
def solve_sequences(H, f, const, lb, ub, zfix, seqs, sharing, z_out):
    """Exact minimum of ``z'Hz + 2f'z + const`` over the sequences ``seqs`` (rows, in S's order).

    ``z`` is the full input-deviation vector (``2N``: ``u~1, u~2`` per step);
    an unserved input is fixed at ``zfix`` (``-u*``: 0 V in total), the served
    ones are boxed by ``lb``, ``ub``. Candidates are visited by increasing
    lower bound and pruned once the bound exceeds the tie band of the best
    cost; among the costs tied with the minimum (``tie_band``) the earliest
    row wins. Without sharing every input is active
    and only the first row matters.

    Returns ``(best_index, best_cost, n_qp, status)``; ``z_out`` holds the optimum.
    """
    n_seq, N = seqs.shape
    n = H.shape[0]
    Ha, ga, idx_a, idx_f, L, work_idx, work_v, za, lba, uba = workspace(n)
    lower = np.empty(n_seq)
    # pass 1: unconstrained optimum of each candidate = a lower bound on its cost
    for s in range(n_seq):
        na, cs = reduce_sequence(H, f, const, zfix, seqs[s], sharing, Ha, ga, idx_a, idx_f)
        for a in range(na):
            work_idx[a] = a
            work_v[a] = -ga[a]
        if not _chol_solve(Ha, work_idx, na, work_v, za, L):
            lower[s] = np.inf
            continue
        v = cs
        for a in range(na):
            v += ga[a] * za[a]
        lower[s] = v
    order = np.argsort(lower, kind="mergesort")
    best = np.inf
    costs = np.full(n_seq, np.inf)
    held = -1  # the candidate whose plan is in z_out
    n_qp = 0
    for r in range(n_seq):
        s = order[r]
        if lower[s] > tie_band(best):
            break  # every later candidate is bounded below by more than the tie band of the best
        cost = _solve_one(
            H, f, const, lb, ub, zfix, seqs[s], sharing, Ha, ga, idx_a, idx_f, L, work_idx, work_v, za, lba, uba
        )
        n_qp += 1
        costs[s] = cost
        if cost < best:
            best = cost
        if held < 0 or cost < costs[held] - TIE_REL * abs(costs[held]) or (cost <= tie_band(costs[held]) and s < held):
            held = s
            _store(zfix, idx_a, _na(seqs[s], sharing), za, z_out)
    if best == np.inf:
        return -1, best, n_qp, 3
    # the lowest index among the costs tied with the minimum: the rule every solver path follows
    band = tie_band(best)
    best_idx = -1
    for s in range(n_seq):
        if costs[s] <= band:
            best_idx = s
            break
    if best_idx != held:  # rare: re-solve the chosen one for its plan
        costs[best_idx] = _solve_one(
            H, f, const, lb, ub, zfix, seqs[best_idx], sharing, Ha, ga, idx_a, idx_f, L, work_idx, work_v, za, lba, uba
        )
        n_qp += 1
        _store(zfix, idx_a, _na(seqs[best_idx], sharing), za, z_out)
    best, status = costs[best_idx], 0
    return best_idx, best, n_qp, status
