import numpy as np
import pytest

from controller.switching import switching_set

TABLE1 = {
    (1, 1, 1, 0, 1, 0, 1, 0, 1, 0),
    (1, 0, 1, 0, 1, 0, 1, 0, 1, 0),
    (0, 1, 1, 0, 1, 0, 1, 0, 1, 0),
    (0, 0, 1, 0, 1, 0, 1, 0, 1, 0),
    (1, 1, 0, 1, 0, 1, 0, 1, 0, 1),
    (1, 0, 0, 1, 0, 1, 0, 1, 0, 1),
    (0, 1, 0, 1, 0, 1, 0, 1, 0, 1),
    (0, 0, 0, 1, 0, 1, 0, 1, 0, 1),
}


def test_n10_ns3_is_the_papers_table_1():
    S = switching_set(10, 3)
    assert S.shape == (8, 10) and {tuple(int(v) for v in r) for r in S} == TABLE1
    assert tuple(S[0]) == (1, 1, 1, 0, 1, 0, 1, 0, 1, 0)  # documented order: first serves motor 1


def test_ns0_continues_the_alternation():
    assert switching_set(5, 0, last_sigma=1).tolist() == [[0, 1, 0, 1, 0]]
    assert switching_set(5, 0, last_sigma=0).tolist() == [[1, 0, 1, 0, 1]]


def test_ns_equal_n_is_every_sequence_once():
    S = switching_set(6, 6)
    assert len({tuple(r) for r in S}) == 64


@pytest.mark.parametrize("N, Ns", [(4, 1), (7, 3), (10, 5), (15, 7)])
def test_alternation_after_the_switch_horizon(N, Ns):
    S = switching_set(N, Ns)
    assert S.shape == (2**Ns, N)
    for r in S:
        assert np.all(np.diff(r[Ns - 1 :]) != 0)


def test_bad_arguments():
    with pytest.raises(ValueError):
        switching_set(3, 4)
    with pytest.raises(ValueError):
        switching_set(3, 1, last_sigma=2)
