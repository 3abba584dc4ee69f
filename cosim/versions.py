"""Versions of this package and of the libraries that shape its numbers (recorded in every result)."""

from __future__ import annotations

import functools

__all__ = ["versions", "version_line"]


def versions() -> dict[str, str]:
    """``{distribution: version}`` for Python, this package and the libraries a run's numbers depend on."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str], ...]:
    """Looked up once a process: each lookup walks the installed distributions (about 40 ms), and the
    command line's help, its --version and every result written ask for them."""
    import importlib.metadata as md
    import platform

    out = {"python": platform.python_version()}
    for dist in ("scara-cosim", "fmpy", "numpy", "scipy", "cvxpy", "osqp", "filterpy", "pandas"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return tuple(out.items())


def version_line() -> str:
    """The versions as one line, ``python 3.11.7, scara-cosim 0.1.0, ...``."""
    return ", ".join(f"{k} {v}" for k, v in versions().items())
