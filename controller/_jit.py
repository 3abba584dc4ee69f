"""Where numba keeps its compiled kernels: a folder keyed by the kernels' sources.

numba's on-disk cache checks only the time stamp of the file that defines a
function, yet a kernel has its callees from other modules compiled into it
(``ukf_fast._encoder_steps`` holds ``ukf_model.propagate_batch``). After an
edit or an upgrade in place, such a kernel would keep running the old callee.
Keying the folder by a hash of every file that defines kernels makes a
change to any of them a fresh cache. ``NUMBA_CACHE_DIR``, when set, wins.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

import numba

__all__ = ["cache_dir", "kernels_cached"]


def _kernel_sources(here: Path) -> list[Path]:
    return [p for p in sorted(here.glob("*.py")) if "@njit" in p.read_text()]


def cache_dir(here: Path | None = None) -> Path | None:
    """The folder the kernels of package folder ``here`` (this one by default) are cached in, created, with
    other versions' folders removed (``None``: numba's own choice)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    here = here or Path(__file__).resolve().parent
    h = hashlib.sha256()
    for p in _kernel_sources(here):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    root = here / "__pycache__"
    path = root / f"numba-{h.hexdigest()[:16]}"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:  # a read-only install: numba falls back to its user-wide cache
        return None
    for old in root.glob("numba-*"):  # earlier versions' kernels are dead weight
        if old != path:
            shutil.rmtree(old, ignore_errors=True)
    return path


def kernels_cached(modules: tuple[str, ...] = ("qp", "ukf_fast", "ukf_model")) -> bool:
    """True when compiled kernels of every module in ``modules`` are in the cache folder (a first run after
    an install or an edit compiles them, which takes tens of seconds)."""
    folder = Path(numba.config.CACHE_DIR) if numba.config.CACHE_DIR else None
    if folder is None or not folder.is_dir():
        return True  # numba's own cache location: not ours to judge
    found = {p.name.split(".", 1)[0] for p in folder.rglob("*.nbi")}
    return all(m in found for m in modules)


_dir = cache_dir()
if _dir is not None:
    numba.config.CACHE_DIR = str(_dir)
