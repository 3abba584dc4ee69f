"""The versions recorded in every result and printed by the command line."""

from __future__ import annotations

import importlib.metadata as md

from cosim.cli import build_parser
from cosim.versions import _versions, version_line, versions


def test_the_versions_are_looked_up_once_a_process(monkeypatch):
    """Each lookup walks the installed distributions: the parser's help and --version and each result written
    share one, and a caller that edits its copy does not change the next one's."""
    _versions.cache_clear()
    calls = []
    real = md.version
    monkeypatch.setattr(md, "version", lambda d: calls.append(d) or real(d))
    build_parser()
    first = versions()
    first["numpy"] = "edited"
    assert versions()["numpy"] == real("numpy") and version_line().startswith("python ")
    assert len(calls) == len(first) - 1  # one lookup per distribution (python's own is not one)
    _versions.cache_clear()
