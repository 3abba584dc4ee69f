"""``cosim cache``: the on-disk cache shown part by part and cleared, on a temporary ``SCARA_COSIM_CACHE``."""

import json

import numpy as np
import pytest

from cosim import cache, precompute
from cosim.cli import main


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv("SCARA_COSIM_CACHE", str(tmp_path / "c"))
    monkeypatch.delenv("SCARA_COSIM_PRECOMPUTE_MAX_MB", raising=False)
    return tmp_path / "c"


def test_an_empty_cache_is_shown_as_empty(root, capsys):
    assert main(["cache"]) == 0
    out = capsys.readouterr().out
    assert str(root) in out and "precompute" in out and "0 entries" in out and "cap 500 MB" in out


def test_entries_are_counted_and_cleared(root, capsys):
    for i in range(3):
        precompute.cached_arrays("t", {"i": i}, lambda: {"a": np.zeros(12500)})  # 100 kB each
    (root / "fmu").mkdir(parents=True)
    (root / "fmu" / "x.fmu").write_bytes(b"x" * 1000)
    parts = {p.name: p for p in cache.parts()}
    assert parts["precompute"].entries == 3 and 3 * 100_000 < parts["precompute"].bytes < 3 * 101_000
    assert parts["fmu"].entries == 1 and parts["fmu"].bytes == 1000 and parts["clib"].entries == 0
    assert main(["cache", "--json"]) == 0
    shown = {p["name"]: p for p in json.loads(capsys.readouterr().out)["parts"]}
    assert shown["precompute"]["entries"] == 3 and shown["fmu"]["bytes"] == 1000
    assert main(["cache", "clear"]) == 0  # the precompute part only, by default
    assert "removed 3 entries" in capsys.readouterr().out
    parts = {p.name: p for p in cache.parts()}
    assert parts["precompute"].entries == 0 and parts["fmu"].entries == 1
    assert main(["cache", "clear", "--all"]) == 0
    assert all(p.entries == 0 for p in cache.parts())


def test_the_cap_keeps_the_cache_within_it(root, monkeypatch):
    monkeypatch.setenv("SCARA_COSIM_PRECOMPUTE_MAX_MB", "0.25")
    for i in range(5):
        precompute.cached_arrays("t", {"i": i}, lambda: {"a": np.zeros(10000)})
    part = {p.name: p for p in cache.parts()}["precompute"]
    assert part.bytes <= 250_000 and part.entries == 3


@pytest.mark.parametrize("value", ["lots", "-1", "nan", "inf"])
def test_a_bad_cap_is_one_line(root, monkeypatch, capsys, value):
    monkeypatch.setenv("SCARA_COSIM_PRECOMPUTE_MAX_MB", value)
    assert main(["cache"]) == 2
    err = capsys.readouterr().err.strip()
    assert "SCARA_COSIM_PRECOMPUTE_MAX_MB" in err and repr(value) in err and "\n" not in err
