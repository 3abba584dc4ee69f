"""Exact MIQP over all ``2^N`` switching sequences by branch and bound, compiled.

A node fixes ``sigma_0..sigma_{d-1}``; the undecided steps may use both
inputs and the box is dropped, which can only lower the cost: the node's
unconstrained optimum is a lower bound for every sequence below it. Depth
first, the better child first; the incumbent starts from the previous plan
shifted by one sample (a warm start). Leaves are solved exactly by the
active-set box QP. Ties (within ``TIE_ABS``) go to the sequence that comes
first in ``switching_set(N, N)``'s order (the larger binary code).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .qp import TIE_ABS, _chol_solve, box_qp, gather, workspace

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
    for a in range(na):
        lba[a] = lb[ia[a]]
        uba[a] = ub[ia[a]]
    st, _ = box_qp(Ha[:na, :na], ga[:na], lba[:na], uba[:na], za[:na], widx, L, wv)
    if st != 0:
        return np.inf
    cost = cs
    for a in range(na):
        hz = 0.0
        for b in range(na):
            hz += Ha[a, b] * za[b]
        cost += za[a] * hz + 2.0 * ga[a] * za[a]
    for i in range(2 * N):
        z_full[i] = zfix[i]
    for a in range(na):
        z_full[ia[a]] = za[a]
    return cost


@njit(cache=True)
def solve_full_bb(H, f, const, lb, ub, zfix, N, hint_code, z_out):
    """Exact minimum over every sequence. Returns ``(code, cost, n_qp, n_nodes, status)``.

    ``code`` is the sequence as a binary number with ``sigma_k`` the most
    significant bit; its row in ``switching_set(N, N)`` is ``2^N - 1 - code``.
    """
    n = 2 * N
    Ha, ga, ia, ifx, L, widx, wv, za, lba, uba = workspace(n)
    z_try = np.empty(n)
    best = np.inf
    best_code = -1
    n_qp = 0
    n_nodes = 0
    if hint_code >= 0:
        best = _leaf(H, f, const, lb, ub, zfix, N, hint_code, Ha, ga, ia, ifx, L, widx, wv, za, lba, uba, z_out)
        n_qp += 1
        if best < np.inf:
            best_code = hint_code
    # explicit DFS stack of (prefix code, depth); the prefix occupies the top `depth` bits
    stack_code = np.empty(2 * N + 2, np.int64)
    stack_depth = np.empty(2 * N + 2, np.int64)
    stack_lb = np.empty(2 * N + 2)
    top = 0
    stack_code[0] = 0
    stack_depth[0] = 0
    stack_lb[0] = -np.inf
    top = 1
    while top > 0:
        top -= 1
        code, depth, node_lb = stack_code[top], stack_depth[top], stack_lb[top]
        if node_lb > best + TIE_ABS:
            continue
        if depth == N:
            if code == best_code:
                continue
            cost = _leaf(H, f, const, lb, ub, zfix, N, code, Ha, ga, ia, ifx, L, widx, wv, za, lba, uba, z_try)
            n_qp += 1
            if cost < best - TIE_ABS or (abs(cost - best) <= TIE_ABS and code > best_code):
                best = cost
                best_code = code
                for i in range(n):
                    z_out[i] = z_try[i]
            continue
        bit = 1 << (N - 1 - depth)
        c1 = code | bit
        c0 = code
        _, lb1, _ = _node(H, f, const, zfix, N, c1, depth + 1, Ha, ga, ia, ifx, L, widx, wv, za)
        _, lb0, _ = _node(H, f, const, zfix, N, c0, depth + 1, Ha, ga, ia, ifx, L, widx, wv, za)
        n_nodes += 2
        # push the worse child first so the better one is explored first
        if lb1 <= lb0:
            first_c, first_lb, second_c, second_lb = c0, lb0, c1, lb1
        else:
            first_c, first_lb, second_c, second_lb = c1, lb1, c0, lb0
        if first_lb <= best + TIE_ABS:
            stack_code[top] = first_c
            stack_depth[top] = depth + 1
            stack_lb[top] = first_lb
            top += 1
        if second_lb <= best + TIE_ABS:
            stack_code[top] = second_c
            stack_depth[top] = depth + 1
            stack_lb[top] = second_lb
            top += 1
    status = 0 if best_code >= 0 else 3
    return best_code, best, n_qp, n_nodes, status
