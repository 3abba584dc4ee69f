"""Exact MIQP over all ``2^N`` switching sequences by branch and bound, compiled.

A node fixes ``sigma_0..sigma_{d-1}``; the undecided steps may use both
inputs and the box is dropped, which can only lower the cost: the node's
unconstrained optimum is a lower bound for every sequence below it. A child
fixes one more input at 0 V, so its bound and state follow from the parent's
by a rank-one update (no factorisation per node). Depth
first, the better child first; the incumbent starts from the previous plan
shifted by one sample (a warm start). Leaves are solved exactly by the
active-set box QP. Ties (costs within ``TIE_REL`` of the minimum) go to the
sequence that comes first in ``switching_set(N, N)``'s order (the larger
binary code): leaves inside the tie band are kept, so the choice does not
depend on the order of the search.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .qp import TIE_REL, _chol_solve, boxed_cost, chol_factor, chol_substitute, gather, tie_band, workspace

__all__ = ["solve_full_bb"]


@njit(cache=True)
def _node(H, f, const, zfix, N, code, depth, Ha, ga, ia, ifx, L, widx, wv, za):
    """Reduced unconstrained problem of a node; returns ``(na, lower_bound, const_s)``."""
    na = 0
    nf = 0
    for i in range(N):
        if i < depth:
            s = (code >> (N - 1 - i)) & 1
            if s == 1:
                ia[na] = 2 * i
                ifx[nf] = 2 * i + 1
            else:
                ia[na] = 2 * i + 1
                ifx[nf] = 2 * i
            na += 1
            nf += 1
        else:
            ia[na] = 2 * i
            ia[na + 1] = 2 * i + 1
            na += 2
    c = gather(H, f, const, zfix, ia, na, ifx, nf, Ha, ga)
    for a in range(na):
        widx[a] = a
        wv[a] = -ga[a]
    if not _chol_solve(Ha, widx, na, wv, za, L):
        return na, np.inf, c
    lb = c
    for a in range(na):
        lb += ga[a] * za[a]
    return na, lb, c


@njit(cache=True)
def _leaf(H, f, const, lb, ub, zfix, N, code, Ha, ga, ia, ifx, L, widx, wv, za, lba, uba, z_full):
    na, bound, cs = _node(H, f, const, zfix, N, code, N, Ha, ga, ia, ifx, L, widx, wv, za)
    cost = boxed_cost(Ha, ga, cs, na, lb, ub, ia, lba, uba, za, widx, L, wv)
    if cost == np.inf:
        return np.inf
    for i in range(2 * N):
        z_full[i] = zfix[i]
    for a in range(na):
        z_full[ia[a]] = za[a]
    return cost


@njit(cache=True)
def _fix(Hi_p, z_p, J_p, Hi_c, z_c, j, v, n):
    """The child state: the parent's problem with input ``j`` fixed at ``v``; returns its bound.

    ``J = Jmin + (z - z*)' H (z - z*)``: fixing ``z_j = v`` and minimising over the rest gives
    ``z* + Hinv[:, j] (v - z*_j) / Hinv[j, j]`` and adds ``(v - z*_j)^2 / Hinv[j, j]`` to the minimum;
    the inverse of the remaining block is the rank-one downdate of ``Hinv``. O(n^2), no factorisation.
    """
    hjj = Hi_p[j, j]
    dv = v - z_p[j]
    for a in range(n):
        z_c[a] = z_p[a] + Hi_p[a, j] * dv / hjj
        for b in range(n):
            Hi_c[a, b] = Hi_p[a, b] - Hi_p[a, j] * Hi_p[j, b] / hjj
    for a in range(n):
        Hi_c[a, j] = 0.0
        Hi_c[j, a] = 0.0
    z_c[j] = v
    return J_p + dv * dv / hjj


@njit(cache=True)
def _inverse(H, L, w, out):
    """``out = H^-1`` by one Cholesky factorisation and ``n`` pairs of triangular solves."""
    n = H.shape[0]
    idx = np.arange(n)
    if not chol_factor(H, idx, n, L):
        return False
    e = np.zeros(n)
    for c in range(n):
        e[c] = 1.0
        chol_substitute(L, n, e, w)
        e[c] = 0.0
        for i in range(n):
            out[i, c] = w[i]
    return True


@njit(cache=True)
def _unserved(N, code, depth):
    """Index of the input that step ``depth - 1`` of prefix ``code`` leaves at 0 V."""
    i = depth - 1
    s = (code >> (N - 1 - i)) & 1
    return 2 * i + 1 if s == 1 else 2 * i


@njit(cache=True)
def solve_full_bb(H, f, const, lb, ub, zfix, N, hint_code, z_out):
    """Exact minimum over every sequence. Returns ``(code, cost, n_qp, n_nodes, status)``.

    ``code`` is the sequence as a binary number with ``sigma_k`` the most
    significant bit; its row in ``switching_set(N, N)`` is ``2^N - 1 - code``.
    Node bounds are updated incrementally from the parent (:func:`_fix`): the
    state of depth ``d`` (optimum, inverse Hessian of the free inputs, bound) is
    kept in slot ``d``, valid while the depth-first search is below that node.
    """
    n = 2 * N
    Ha, ga, ia, ifx, L, widx, wv, za, lba, uba = workspace(n)
    z_try = np.empty(n)
    leaf_cost = np.full(2**N, np.inf)
    best = np.inf
    held = -1  # the leaf whose plan is in z_out
    n_qp = 0
    n_nodes = 0
    if hint_code >= 0:
        cost = _leaf(H, f, const, lb, ub, zfix, N, hint_code, Ha, ga, ia, ifx, L, widx, wv, za, lba, uba, z_out)
        n_qp += 1
        leaf_cost[hint_code] = cost
        if cost < np.inf:
            best, held = cost, hint_code
    # root state: every input free, no box
    Hi = np.empty((N + 1, n, n))
    Zs = np.empty((N + 1, n))
    Js = np.empty(N + 1)
    if not _inverse(H, L, wv, Hi[0]):
        return -1, np.inf, n_qp, n_nodes, 3
    Jr = const
    for a in range(n):
        s = 0.0
        for b in range(n):
            s -= Hi[0, a, b] * f[b]
        Zs[0, a] = s
        Jr += f[a] * s
    Js[0] = Jr
    # explicit DFS stack of (prefix code, depth); the prefix occupies the top `depth` bits
    stack_code = np.empty(2 * N + 2, np.int64)
    stack_depth = np.empty(2 * N + 2, np.int64)
    stack_lb = np.empty(2 * N + 2)
    stack_code[0] = 0
    stack_depth[0] = 0
    stack_lb[0] = -np.inf
    top = 1
    while top > 0:
        top -= 1
        code, depth, node_lb = stack_code[top], stack_depth[top], stack_lb[top]
        if node_lb > tie_band(best):
            continue
        if depth == N:
            if code == hint_code:
                continue
            cost = _leaf(H, f, const, lb, ub, zfix, N, code, Ha, ga, ia, ifx, L, widx, wv, za, lba, uba, z_try)
            n_qp += 1
            leaf_cost[code] = cost
            if cost < best:
                best = cost
            if (
                held < 0
                or cost < leaf_cost[held] - TIE_REL * abs(leaf_cost[held])
                or (cost <= tie_band(leaf_cost[held]) and code > held)
            ):
                held = code
                for i in range(n):
                    z_out[i] = z_try[i]
            continue
        if depth > 0:  # this node's state from its parent's (slot depth - 1 is still the parent's)
            j = _unserved(N, code, depth)
            Js[depth] = _fix(Hi[depth - 1], Zs[depth - 1], Js[depth - 1], Hi[depth], Zs[depth], j, zfix[j], n)
        # the children fix step `depth`: sigma = 1 leaves input 2 depth + 1 at 0 V, sigma = 0 input 2 depth
        bit = 1 << (N - 1 - depth)
        c1 = code | bit
        c0 = code
        Hd, Zd, Jd = Hi[depth], Zs[depth], Js[depth]
        j1, j0 = 2 * depth + 1, 2 * depth
        d1, d0 = zfix[j1] - Zd[j1], zfix[j0] - Zd[j0]
        lb1 = Jd + d1 * d1 / Hd[j1, j1]
        lb0 = Jd + d0 * d0 / Hd[j0, j0]
        n_nodes += 2
        # push the worse child first so the better one is explored first
        if lb1 <= lb0:
            first_c, first_lb, second_c, second_lb = c0, lb0, c1, lb1
        else:
            first_c, first_lb, second_c, second_lb = c1, lb1, c0, lb0
        if first_lb <= tie_band(best):
            stack_code[top] = first_c
            stack_depth[top] = depth + 1
            stack_lb[top] = first_lb
            top += 1
        if second_lb <= tie_band(best):
            stack_code[top] = second_c
            stack_depth[top] = depth + 1
            stack_lb[top] = second_lb
            top += 1
    if best == np.inf:
        return -1, best, n_qp, n_nodes, 3
    band = tie_band(best)
    best_code = -1
    for code in range(2**N - 1, -1, -1):  # the largest code in the band: the first row of S
        if leaf_cost[code] <= band:
            best_code = code
            break
    if best_code != held:  # rare: re-solve the chosen leaf for its plan
        leaf_cost[best_code] = _leaf(
            H, f, const, lb, ub, zfix, N, best_code, Ha, ga, ia, ifx, L, widx, wv, za, lba, uba, z_out
        )
        n_qp += 1
    return best_code, leaf_cost[best_code], n_qp, n_nodes, 0
