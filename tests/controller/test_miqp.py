"""The CVXPY MIQP (``backend: cvxpy``) returns the enumeration's sequence on the recorded corpus.

The corpus (``tests/data/miqp_corpus.npz``, recorded by
``benchmarks/record_miqp_corpus.py``) holds start-up, move, standstill and
bound-active instances of both +-10 V and +-1.5 V closed loops for
Ns = 0, 1, 3, 10, each with the exact answer of two enumerations. CI checks
a stratified subset on SCIP; ``-m slow`` runs the whole corpus.
"""

from pathlib import Path

import numpy as np
import pytest

from controller.miqp import MIQP_SOLVERS, MiqpFormulation
from controller.qp import TIE_REL, solve_full, solve_sequences, tie_band
from controller.topology import Topology

TWO = Topology(((1, 2),), 2)  # the corpus' loops: two motors on one amplifier


def switching_set(N, Ns, last_sigma=0):
    """S(N, Ns) after the corpus' ``last_sigma`` (the paper's notation: 1 served motor 1, so pattern 1 - sigma)."""
    return TWO.switching_set(N, Ns, 1 - last_sigma)

CORPUS = Path(__file__).resolve().parents[1] / "data" / "miqp_corpus.npz"


def load():
    with np.load(CORPUS) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def corpus():
    return load()


def subset(c, per_group: int):
    """``per_group`` instances of every (label, Ns, scenario) group, spread over the group."""
    keys = [f"{lab}|{ns}|{src.split(':')[0]}" for lab, ns, src in zip(c["label"], c["Ns"], c["source"], strict=True)]
    out = []
    for key in sorted(set(keys)):
        idx = [i for i, k in enumerate(keys) if k == key]
        out += [idx[j] for j in np.linspace(0, len(idx) - 1, min(per_group, len(idx))).astype(int)]
    return sorted(set(out))


def check(c, idx, solver):
    forms = {}
    bad = []
    for i in idx:
        Ns = int(c["Ns"][i])
        if Ns not in forms:
            forms[Ns] = MiqpFormulation(10, Ns, TWO, solver)
        seqs = switching_set(10, Ns, int(c["last_sigma"][i]))
        z = np.empty(20)
        row, cost, _, st = forms[Ns].solve(
            c["H"][i], c["f"][i], float(c["const"][i]), c["lb"][i], c["ub"][i], c["zfix"][i], seqs,
            1 - int(c["last_sigma"][i]), z,
        )  # fmt: skip
        if st != 0 or row != c["row"][i] or abs(cost - c["cost"][i]) > 1e-9 * abs(c["cost"][i]) + 1e-300:
            bad.append(f"{c['source'][i]} ({c['label'][i]}): row {row} cost {cost:.6e}, expected row "
                       f"{c['row'][i]} cost {c['cost'][i]:.6e}")  # fmt: skip
    return bad


def test_corpus_covers_what_it_claims(corpus):
    labels = set(corpus["label"])
    assert {"startup", "move", "standstill", "bound"} <= labels
    assert set(corpus["Ns"]) == {0, 1, 3, 10}
    assert len(corpus["row"]) >= 300
    start = corpus["label"] == "startup"
    assert np.median(corpus["cost"][start]) < 1e-6  # the tiny start-up costs that broke the unscaled MIQP


def test_compiled_paths_reproduce_the_corpus(corpus):
    """The recorded answers (the numba kernels' enumeration, checked against CVXPY when recorded) are the C
    library's exact answer, by enumeration and by branch and bound, from every warm start."""
    for i in range(len(corpus["row"])):
        Ns, last = int(corpus["Ns"][i]), int(corpus["last_sigma"][i])
        args = (corpus["H"][i], corpus["f"][i], float(corpus["const"][i]), corpus["lb"][i], corpus["ub"][i])
        z = np.empty(20)
        row, cost, _, st = solve_sequences(*args, corpus["zfix"][i], switching_set(10, Ns, last), TWO, z)
        assert st == 0 and row == corpus["row"][i], corpus["source"][i]
        assert abs(cost - corpus["cost"][i]) <= 1e-12 * abs(corpus["cost"][i]) + 1e-300, corpus["source"][i]
        if Ns == 10:
            for hint in (-1, 5, row):
                row_bb, cost_bb, *_ = solve_full(*args, corpus["zfix"][i], 10, TWO, hint, z)
                assert row_bb == row and abs(cost_bb - cost) <= TIE_REL * abs(cost) + 1e-300


def test_miqp_on_scip_equals_the_enumeration_on_a_subset(corpus):
    idx = subset(corpus, 2)
    assert len(idx) >= 50
    assert check(corpus, idx, "SCIP") == []


@pytest.mark.slow
@pytest.mark.parametrize("solver", MIQP_SOLVERS)
def test_miqp_equals_the_enumeration_on_the_whole_corpus(corpus, solver):
    import cvxpy as cp

    if solver not in cp.installed_solvers():
        pytest.skip(f"{solver} not installed (pip install 'scara-cosim[miqp]')")
    assert check(corpus, range(len(corpus["row"])), solver) == []


@pytest.mark.parametrize("solver", ["GUROBI", "CPLEX"])
def test_commercial_solvers_where_installed(corpus, solver):
    import cvxpy as cp

    if solver not in cp.installed_solvers():
        pytest.skip(f"{solver} not installed (pip install 'scara-cosim[miqp]')")
    assert check(corpus, subset(corpus, 1), solver) == []


def test_ties_go_to_the_lowest_row():
    """A plan that is optimal for several sequences: every path picks the lowest of their rows.

    At step 0 both inputs want exactly 0 V (as at a start-up sample), so the first step's pattern is free: the
    rows that differ only there tie exactly. The MIQP may return either; its tie rule gives the lower.
    """
    rng = np.random.default_rng(7)
    H = np.eye(20)
    z0 = rng.uniform(-1.0, 1.0, 20)
    z0[:2] = 0.0
    f, const = -z0, float(z0 @ z0)  # J = ||z - z0||^2
    lb, ub, zfix = -2 * np.ones(20), 2 * np.ones(20), np.zeros(20)
    z = np.empty(20)
    for Ns in (2, 3, 10):  # Ns >= 2: the first step's pattern can change alone
        seqs = switching_set(10, Ns, 0)
        row, cost, _, st = solve_sequences(H, f, const, lb, ub, zfix, seqs, TWO, z)
        assert st == 0 and seqs[row][0] == 0  # pattern 0 (motor 1 served) comes first in S's order
        tied = np.flatnonzero(
            [solve_sequences(H, f, const, lb, ub, zfix, seqs[r : r + 1], TWO, z)[1] <= tie_band(cost) for r in
             range(len(seqs))]
        )  # fmt: skip
        assert len(tied) >= 2 and tied[0] == row
        m = MiqpFormulation(10, Ns, TWO, "SCIP")
        r2, c2, _, st2 = m.solve(H, f, const, lb, ub, zfix, seqs, 1, z)
        assert (st2, r2) == (0, row) and c2 == pytest.approx(cost, rel=1e-12)
    row_bb, cost_bb, *_ = solve_full(H, f, const, lb, ub, zfix, 10, TWO, 1018, z)  # a warm start not the answer
    assert row_bb == solve_sequences(H, f, const, lb, ub, zfix, switching_set(10, 10), TWO, z)[0]


def test_symmetric_ties_between_different_plans():
    """Every sequence costs the same with a different plan (H = I, both inputs want 1 V).

    The enumerations give row 0; the MIQP returns one of the tied rows (documented in
    :mod:`controller.miqp`: only ties of one plan are resolved by its rule, others by the gap).
    """
    H, f, const = np.eye(20), -np.ones(20), 20.0
    lb, ub, zfix = -2 * np.ones(20), 2 * np.ones(20), np.zeros(20)
    z = np.empty(20)
    seqs = switching_set(10, 3, 0)
    assert solve_sequences(H, f, const, lb, ub, zfix, seqs, TWO, z)[:2] == (0, pytest.approx(10.0, rel=1e-12))
    r, c, _, st = MiqpFormulation(10, 3, TWO, "SCIP").solve(H, f, const, lb, ub, zfix, seqs, 1, z)
    assert st == 0 and c == pytest.approx(10.0, rel=1e-9)


def test_tie_band_is_relative():
    assert tie_band(1e-10) - 1e-10 == pytest.approx(1e-19, rel=1e-6)
    assert tie_band(0.0) > 0.0


def _osqp_enumeration(c, i):
    """The CVXPY enumeration on OSQP (polished, tolerances 1e-12; the backend's settings): row and cost."""
    import cvxpy as cp

    from controller.backends import _solver_kwargs
    from controller.qp import reduce_sequence

    seqs = switching_set(10, int(c["Ns"][i]), int(c["last_sigma"][i]))
    costs = []
    for seq in seqs:
        Ha, ga, ia, cs = reduce_sequence(c["H"][i], c["f"][i], float(c["const"][i]), c["zfix"][i], seq, TWO)
        scale = float(np.abs(np.diag(Ha)).max())  # scaled to O(1), as CvxpyEnumBackend does
        L = np.linalg.cholesky(Ha / scale)
        z, lb, ub = cp.Variable(len(ga)), c["lb"][i][ia], c["ub"][i][ia]
        prob = cp.Problem(cp.Minimize(cp.sum_squares(L.T @ z + np.linalg.solve(L, ga / scale))), [z >= lb, z <= ub])
        prob.solve(solver="OSQP", **_solver_kwargs("OSQP"))
        za = np.clip(z.value, lb, ub)
        costs.append(float(za @ Ha @ za + 2 * ga @ za + cs))
    costs = np.array(costs)
    return int(np.flatnonzero(costs <= tie_band(costs.min()))[0]), float(costs.min())


def _check_osqp(corpus, idx):
    bad = []
    for i in idx:
        row, cost = _osqp_enumeration(corpus, i)
        if row != corpus["row"][i] or abs(cost - corpus["cost"][i]) > 1e-9 * abs(corpus["cost"][i]) + 1e-300:
            bad.append(f"{corpus['source'][i]} ({corpus['label'][i]}): row {row}, expected {corpus['row'][i]}")
    return bad


def test_osqp_enumeration_is_exact_on_a_subset(corpus):
    """OSQP (``backend: cvxpy_enum, solver: OSQP``, polished with tolerances 1e-12) as a reference: the exact
    rows and costs on every group of the corpus with Ns <= 3 (the full set: ``-m slow``)."""
    idx = [i for i in subset(corpus, 1) if int(corpus["Ns"][i]) <= 3]
    assert len(idx) >= 20
    assert _check_osqp(corpus, idx) == []


@pytest.mark.slow
def test_osqp_enumeration_is_exact_on_the_whole_corpus(corpus):
    assert _check_osqp(corpus, range(len(corpus["row"]))) == []


@pytest.mark.parametrize("Ns", [1, 3, 6, 9])
def test_the_set_branch_and_bound_is_the_enumeration_bit_for_bit(corpus, Ns):
    """Every corpus instance (start-up, moves, standstill, bounds active; +-10 V and +-1.5 V) over S(10, Ns)
    after its last pattern: the branch and bound over the set's free steps returns the enumeration's row, cost
    and plan to the last bit, from no warm start, a wrong one and the answer; on a large set it bounds fewer
    nodes than the set has rows (the enumeration bounds every row)."""
    from controller.qp import ExactQp

    tree = ExactQp(10, TWO, 2**Ns, set_depth=Ns)
    enum = ExactQp(10, TWO, 2**Ns)
    fewer = 0
    for i in range(len(corpus["row"])):
        args = (corpus["H"][i], corpus["f"][i], float(corpus["const"][i]), corpus["lb"][i], corpus["ub"][i],
                corpus["zfix"][i])  # fmt: skip
        seqs = switching_set(10, Ns, int(corpus["last_sigma"][i]))
        z_e, z_t = np.empty(20), np.empty(20)
        row, cost, _, st = enum.solve_sequences(*args, seqs, z_e)
        assert st == 0
        for hint in (-1, (row + 1) % len(seqs), row):
            r2, c2, _, nodes, st2 = tree.solve_set(*args, seqs, hint, z_t)
            assert (st2, r2, c2) == (0, row, cost), (corpus["source"][i], hint)
            assert np.array_equal(z_t, z_e), corpus["source"][i]
        fewer += nodes < len(seqs)
    if Ns >= 6:
        assert fewer >= len(corpus["row"]) // 2, fewer
