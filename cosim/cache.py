"""The on-disk cache: what it holds, how large it is, and clearing it.

Three parts live under ``$SCARA_COSIM_CACHE`` (default ``~/.cache/scara-cosim/``), each rebuilt on demand:

``precompute``
    The reference and the MPC's per-sample data (``.npz``), kept least-recently-used within
    ``SCARA_COSIM_PRECOMPUTE_MAX_MB`` (:data:`DEFAULT_PRECOMPUTE_MAX_MB` by default).
``fmu``
    The plant FMUs built from ``fmu_plant/``, one per source version and variant.
``clib``
    The controller's C library, one per version of its sources.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError

__all__ = ["CachePart", "root", "parts", "clear", "precompute_limit_mb", "DEFAULT_PRECOMPUTE_MAX_MB", "PARTS"]

PARTS = ("precompute", "fmu", "clib")
DEFAULT_PRECOMPUTE_MAX_MB = 500.0  # the main job keeps 76 MB (MPC data 73, reference 3): six such scenarios
ENV_MAX = "SCARA_COSIM_PRECOMPUTE_MAX_MB"


@dataclass(frozen=True)
class CachePart:
    """One part of the cache: its folder, its number of entries and their size in bytes."""

    name: str
    path: Path
    entries: int
    bytes: int


def root() -> Path:
    """The cache's folder (``$SCARA_COSIM_CACHE``, or ``~/.cache/scara-cosim``)."""
    from fmu_plant.build import cache_dir  # the one place that says where; the C library's builder agrees

    return cache_dir().parent


def precompute_limit_mb() -> float:
    """The precompute cache's cap in MB (``SCARA_COSIM_PRECOMPUTE_MAX_MB``), or :class:`InputError` naming it."""
    raw = os.environ.get(ENV_MAX)
    if raw is None or raw == "":
        return DEFAULT_PRECOMPUTE_MAX_MB
    try:
        value = float(raw)
    except ValueError:
        value = float("nan")
    if not value >= 0 or value == float("inf"):
        raise InputError(f"expected a finite number of MB >= 0, got {raw!r}", key=ENV_MAX)
    return value


def _entries(path: Path) -> list[Path]:
    if not path.is_dir():
        return []
    return [p for p in path.iterdir() if not p.name.startswith(".")]


def _size(path: Path) -> int:
    try:
        if path.is_dir() and not path.is_symlink():
            return sum(_size(p) for p in path.iterdir())
        return path.lstat().st_size
    except OSError:  # removed by a concurrent run meanwhile
        return 0


def parts() -> list[CachePart]:
    """Each part of the cache with its entries and size (a part not yet created has none)."""
    out = []
    for name in PARTS:
        path = root() / name
        entries = _entries(path)
        out.append(CachePart(name, path, len(entries), sum(_size(p) for p in entries)))
    return out


def clear(which: tuple[str, ...] = ("precompute",)) -> list[CachePart]:
    """Remove the named parts' entries; returns what each held before. The next run rebuilds what it needs."""
    for name in which:
        if name not in PARTS:
            raise InputError(f"expected one of {', '.join(PARTS)}, got {name!r}", key="cache part")
    before = [p for p in parts() if p.name in which]
    for part in before:
        for entry in _entries(part.path):
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                entry.unlink(missing_ok=True)
    return before
