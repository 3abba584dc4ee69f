"""The service topology: patterns, their order, the default successor and S(N, Ns), in Python and in C; the wirings
that are not partitions are refused."""

import ctypes

import numpy as np
import pytest

from controller.clib import library
from controller.topology import Topology, TopologyError

TWO = Topology(((1, 2),), 2)
FOUR = Topology(((1, 2), (3, 4)), 4)
THREE_ONE = Topology(((1, 2, 3), (4,)), 4)

# the paper's Table 1 (N = 10, Ns = 3) in its own notation: sigma = 1 serves motor 1
TABLE1_SIGMA = [
    (1, 1, 1, 0, 1, 0, 1, 0, 1, 0),
    (1, 1, 0, 1, 0, 1, 0, 1, 0, 1),
    (1, 0, 1, 0, 1, 0, 1, 0, 1, 0),
    (1, 0, 0, 1, 0, 1, 0, 1, 0, 1),
    (0, 1, 1, 0, 1, 0, 1, 0, 1, 0),
    (0, 1, 0, 1, 0, 1, 0, 1, 0, 1),
    (0, 0, 1, 0, 1, 0, 1, 0, 1, 0),
    (0, 0, 0, 1, 0, 1, 0, 1, 0, 1),
]


def c_set(t: Topology, N: int, Ns: int, last: int) -> np.ndarray:
    """S(N, Ns) as the C library computes it from the topology's C mirror."""
    lib, ct = library(), t.to_c()
    rows = lib.topo_set_rows(ctypes.byref(ct), N, Ns, 1 << 22)
    out = np.full((rows, N), -1, np.int32)
    n = lib.topo_switching_set(ctypes.byref(ct), N, Ns, last, 1 << 22, out.ctypes.data)
    assert n == rows and lib.topo_check(ctypes.byref(ct)) == 0
    return out


def test_one_amplifier_of_two_motors_is_the_papers_table_1_row_for_row():
    """Pattern 0 serves motor 1 (sigma = 1): the rows in the order the project always had them, in both languages."""
    want = 1 - np.array(TABLE1_SIGMA)
    assert np.array_equal(TWO.switching_set(10, 3), want)
    assert np.array_equal(c_set(TWO, 10, 3, 1), want)
    assert TWO.patterns.tolist() == [[1, 0], [0, 1]] and TWO.successors.tolist() == [1, 0]
    # Ns = 0 continues the alternation from the pattern last applied; before any, from pattern 1
    assert TWO.switching_set(5, 0, 0).tolist() == [[1, 0, 1, 0, 1]] == c_set(TWO, 5, 0, 0).tolist()
    assert TWO.switching_set(5, 0).tolist() == [[0, 1, 0, 1, 0]] == c_set(TWO, 5, 0, TWO.first_pattern).tolist()
    full = TWO.switching_set(6, 6)
    assert len({tuple(r) for r in full}) == 64 and np.array_equal(full, c_set(TWO, 6, 6, 0))
    assert all(np.array_equal(TWO.sequence(r, 6), full[r]) for r in (0, 17, 63))


@pytest.mark.parametrize(
    "t, first_rows, last_row",
    [
        # [[1, 2], [3, 4]]: pattern 0 serves 1+3, 1: 1+4, 2: 2+3, 3: 2+4; the successor swaps both amplifiers
        (FOUR, [[0, 0, 3, 0, 3, 0], [0, 1, 2, 1, 2, 1]], [3, 3, 0, 3, 0, 3]),
        # [[1, 2, 3], [4]]: three patterns (1, 2, 3 served, with 4); round robin 0 -> 1 -> 2 -> 0
        (THREE_ONE, [[0, 0, 1, 2, 0, 1], [0, 1, 2, 0, 1, 2]], [2, 2, 0, 1, 2, 0]),
    ],
)
def test_sets_of_larger_wirings_in_python_and_c(t, first_rows, last_row):
    N, Ns = 6, 2
    S = t.switching_set(N, Ns)
    assert S.shape == (t.n_pat**Ns, N)
    assert S[:2].tolist() == first_rows and S[-1].tolist() == last_row
    assert np.array_equal(S, c_set(t, N, Ns, t.first_pattern))
    # the free prefix counts up, first step most significant; then the default successor
    assert [tuple(r[:Ns]) for r in S] == sorted(tuple(r[:Ns]) for r in S)
    for r in S:
        for i in range(Ns, N):
            assert r[i] == t.successor(r[i - 1])
    for last in range(t.n_pat):  # Ns = 0: one row, the successors of the last pattern
        row = t.switching_set(N, 0, last)
        assert np.array_equal(row, c_set(t, N, 0, last)) and row[0, 0] == t.successor(last)
    full = t.switching_set(4, 4)
    assert len(full) == t.n_pat**4 and len({tuple(r) for r in full}) == t.n_pat**4
    assert np.array_equal(full, c_set(t, 4, 4, 0))


def test_patterns_serve_one_motor_per_amplifier():
    for t in (TWO, FOUR, THREE_ONE, Topology(((2,), (1,)), 2)):
        for p in range(t.n_pat):
            served = t.served(p)
            for amp in t.amplifiers:
                assert served[[m - 1 for m in amp]].sum() == 1
            assert sorted(t.serving(p)) == sorted(int(m) + 1 for m in np.flatnonzero(served))
        assert sorted(t.successors.tolist()) == list(range(t.n_pat))  # a permutation: every pattern comes round
    # lexicographic by each amplifier's served motor, the amplifiers in the order listed
    assert [FOUR.serving(p) for p in range(4)] == [(1, 3), (1, 4), (2, 3), (2, 4)]
    assert [THREE_ONE.serving(p) for p in range(3)] == [(1, 4), (2, 4), (3, 4)]
    assert FOUR.share_sizes == (2, 2, 2, 2) and THREE_ONE.share_sizes == (3, 3, 3, 1)
    alone = Topology.from_sharing(False)
    assert alone.n_pat == 1 and not alone.shares and alone.switching_set(3, 3).tolist() == [[0, 0, 0]]


@pytest.mark.parametrize(
    "amps, K, why",
    [
        ([[1, 2], [2]], 2, "motor 2 is on two amplifiers"),
        ([[1]], 2, "motor 2 is on no amplifier"),
        ([[1, 3]], 2, "motor 3 does not exist"),
        ([[1, 2], []], 2, "every amplifier needs at least one motor"),
        ([], 2, "every amplifier needs at least one motor"),
    ],
)
def test_a_wiring_that_is_not_a_partition_is_refused(amps, K, why):
    with pytest.raises(TopologyError, match=why):
        Topology.of(amps, K)


def test_the_check_of_a_command():
    assert TWO.violation(np.array([0.3, 0.0]), 0) is None
    assert "motor 2 is unserved in pattern 0" in TWO.violation(np.array([0.3, 0.1]), 0)
    assert TWO.violation(np.array([0.0, -0.2]), 1) is None
    assert "amplifier [1, 2] drives motors [1, 2]" in TWO.violation(np.array([0.3, 0.1]), None)
    assert FOUR.violation(np.array([0.1, 0.0, 0.0, 0.2]), 1) is None
    assert "motor 3" in FOUR.violation(np.array([0.1, 0.0, 0.3, 0.2]), 1)
    assert "does not exist" in FOUR.violation(np.zeros(4), 4)


def test_partitions_are_every_wiring_once():
    """Bell numbers of wirings, each a valid topology, none twice, each amplifier count as asked."""
    from controller.topology import TopologyError, partitions

    for K, bell in ((1, 1), (2, 2), (3, 5), (4, 15), (5, 52)):
        ps = partitions(K)
        assert len(ps) == bell and len(set(ps)) == bell
        for p in ps:
            assert sorted(m for a in p for m in a) == list(range(1, K + 1))
            Topology(p, K=K)  # validates
    assert [len(partitions(4, m)) for m in (1, 2, 3, 4)] == [1, 7, 6, 1]  # Stirling numbers of the second kind
    assert partitions(4, [1, 4]) == [((1, 2, 3, 4),), ((1,), (2,), (3,), (4,))]
    assert ((1, 2), (3, 4)) in partitions(4, 2) and ((1, 3), (2, 4)) in partitions(4, 2)
    with pytest.raises(TopologyError, match="expected counts in 1..4"):
        partitions(4, 5)
