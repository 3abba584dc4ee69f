"""The on-disk cache of the reference and the MPC data: same numbers warm or cold, safe to share."""

import numpy as np
import pandas as pd
import pytest

import cosim
from cosim import precompute
from tests.cosim.test_sweep import SCENARIOS


@pytest.fixture
def cache(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    monkeypatch.setattr(precompute, "_root", lambda: root)
    return root


def _run(tmp_path, name):
    run = cosim.run(SCENARIOS / "mpc_fullstate_switched.yaml", set=["duration=0.15"], out=tmp_path / name)
    return run.summary, pd.read_parquet(run.path / "timeseries.parquet")


def test_cold_warm_and_off_give_identical_runs(tmp_path, cache, monkeypatch):
    s_cold, ts_cold = _run(tmp_path, "cold")
    entries = sorted(p.name.split("-")[0] for p in cache.glob("*.npz"))
    assert entries == ["mpc", "reference"]
    s_warm, ts_warm = _run(tmp_path, "warm")
    monkeypatch.setenv("SCARA_COSIM_PRECOMPUTE_CACHE", "0")
    s_off, ts_off = _run(tmp_path, "off")
    pd.testing.assert_frame_equal(ts_cold, ts_warm, check_exact=True)
    pd.testing.assert_frame_equal(ts_cold, ts_off, check_exact=True)
    assert s_cold["metrics"] == s_warm["metrics"] == s_off["metrics"]


def test_a_damaged_entry_is_rebuilt_and_a_code_change_is_a_new_key(tmp_path, cache, monkeypatch):
    calls = []

    def build():
        calls.append(1)
        return {"a": np.arange(5.0)}

    a = precompute.cached_arrays("t", {"x": 1}, build)
    (entry,) = cache.glob("t-*.npz")
    assert np.array_equal(precompute.cached_arrays("t", {"x": 1}, build)["a"], a["a"]) and len(calls) == 1
    entry.write_bytes(b"not an npz")  # e.g. a disk that filled up mid-write by another tool
    assert np.array_equal(precompute.cached_arrays("t", {"x": 1}, build)["a"], a["a"]) and len(calls) == 2
    for damage in (entry.read_bytes()[:-30], b""):  # cut short (the zip's directory lost), and empty
        entry.write_bytes(damage)
        assert np.array_equal(precompute.cached_arrays("t", {"x": 1}, build)["a"], a["a"])
    assert len(calls) == 4
    mapped = precompute.cached_arrays("t", {"x": 1}, build)["a"]  # a view of the entry, mapped copy-on-write
    mapped[:] = -1.0
    assert np.array_equal(precompute.cached_arrays("t", {"x": 1}, build)["a"], a["a"]) and len(calls) == 4
    calls[:] = [1, 1]
    precompute.cached_arrays("t", {"x": 2}, build)
    assert len(calls) == 3 and len(list(cache.glob("t-*.npz"))) == 2
    monkeypatch.setattr(precompute, "code_version", lambda: "another version")
    precompute.cached_arrays("t", {"x": 1}, build)
    assert len(calls) == 4
    assert not list(cache.glob("*.tmp"))  # written to a temporary file and renamed


def test_the_least_recently_used_entries_go_beyond_the_size_limit(cache, monkeypatch):
    import os
    import time

    monkeypatch.setenv("SCARA_COSIM_PRECOMPUTE_MAX_MB", "0.25")  # room for three 80 kB entries
    for i in range(3):
        precompute.cached_arrays("t", {"i": i}, lambda: {"a": np.zeros(10000)})
    old = time.time() - 100
    for p in cache.glob("*.npz"):
        os.utime(p, (old, old))
    precompute.cached_arrays("t", {"i": 0}, lambda: {"a": np.zeros(10000)})  # a hit: now the most recent
    precompute.cached_arrays("t", {"i": 3}, lambda: {"a": np.zeros(10000)})  # one too many
    keys = {precompute._key("t", {"i": i}) for i in (0, 3)}
    assert {p.stem.split("-")[1] for p in cache.glob("*.npz")} >= keys and len(list(cache.glob("*.npz"))) == 3
    stale, fresh = cache / "t-killed.tmp", cache / "t-writing.tmp"  # a writer killed mid-write; one at work
    stale.write_bytes(b"x" * 1000)
    fresh.write_bytes(b"x")
    os.utime(stale, (time.time() - 7200, time.time() - 7200))
    precompute.cached_arrays("t", {"i": 4}, lambda: {"a": np.zeros(10)})
    assert not stale.exists() and fresh.exists()


def test_a_small_entry_outlives_larger_newer_ones(cache, monkeypatch):
    """An identification (a few numbers, a minute to rebuild) is not pushed out by the MPC data of the plants
    identified after it: the large entries go first, the oldest of them first."""
    import os
    import time

    monkeypatch.setenv("SCARA_COSIM_PRECOMPUTE_MAX_MB", "3")
    precompute.cached_arrays("identify", {"i": 0}, lambda: {"a": np.zeros(100)})
    old = time.time() - 100
    for p in cache.glob("*.npz"):
        os.utime(p, (old, old))
    for i in range(3):  # 1.2 MB each: the third goes over the limit
        precompute.cached_arrays("mpc", {"i": i}, lambda: {"a": np.zeros(150_000)})
        t = old + 10 * (i + 1)
        os.utime(cache / f"mpc-{precompute._key('mpc', {'i': i})}.npz", (t, t))
    precompute.cached_arrays("mpc", {"i": 3}, lambda: {"a": np.zeros(150_000)})
    left = {p.name.split("-")[0] + str(i) for i in range(4) for p in cache.glob("*.npz")
            if p.stem.split("-")[1] in (precompute._key("identify", {"i": i}), precompute._key("mpc", {"i": i}))}
    assert "identify0" in left and "mpc0" not in left and {"mpc2", "mpc3"} <= left


def test_parallel_writers_never_leave_a_partial_entry(tmp_path, cache):
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2) as ex:
        outs = list(ex.map(_write_big, [str(cache)] * 6))
    assert all(outs)
    (entry,) = cache.glob("big-*.npz")
    with np.load(entry) as z:
        assert z["a"].shape == (2000, 500)


def _write_big(root):
    from pathlib import Path

    precompute._root = lambda: Path(root)
    arr = precompute.cached_arrays("big", {"k": 1}, lambda: {"a": np.ones((2000, 500))})["a"]
    return bool(arr.shape == (2000, 500) and arr.sum() == 1e6)
