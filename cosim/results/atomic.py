"""Every result file written whole or not at all: to a temporary name beside it, then renamed over it.

A reader (a CI job, ``cosim report`` on a folder being written, a second run) sees the previous file or the new
one, never half of either; a full disk or a read-only folder leaves the previous state and says which path failed
(:class:`WriteFailed`, exit 3).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from ..errors import EXIT_ABORTED, CosimError

__all__ = ["WriteFailed", "write_bytes", "write_text", "write_with"]


class WriteFailed(CosimError):
    """A result file could not be written (disk full, read-only, removed folder); the previous one is kept."""

    exit_code = EXIT_ABORTED


def write_with(path: str | Path, writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp)`` to write a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        writer(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        reason = exc.strerror or type(exc).__name__
        raise WriteFailed(f"{path}: cannot write it ({reason}); any previous file there is as it was") from None
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
    return path


def write_bytes(path: str | Path, data: bytes) -> Path:
    return write_with(path, lambda tmp: tmp.write_bytes(data))


def write_text(path: str | Path, text: str) -> Path:
    return write_with(path, lambda tmp: tmp.write_text(text))
