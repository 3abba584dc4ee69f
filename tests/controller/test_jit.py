"""The kernel cache folder follows the kernels' sources (numba alone misses a callee changed in another file)."""

from controller._jit import cache_dir


def test_cache_folder_is_keyed_by_every_kernel_source(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    (tmp_path / "kern.py").write_text("@njit\ndef f(): return 1\n")
    (tmp_path / "plain.py").write_text("x = 1\n")
    first = cache_dir(tmp_path)
    assert first.is_dir() and first.parent == tmp_path / "__pycache__"
    (tmp_path / "plain.py").write_text("x = 2\n")  # no kernels in it: same folder
    assert cache_dir(tmp_path) == first
    (tmp_path / "kern.py").write_text("@njit\ndef f(): return 2\n")
    second = cache_dir(tmp_path)
    assert second != first and second.is_dir() and not first.exists()  # the stale kernels are gone
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert cache_dir(tmp_path) is None  # the user's own setting wins
