"""One writer per results directory: a lock held from the start of a run to its last write.

The lock is a POSIX record lock (``fcntl.lockf``) on ``DIR/.cosim.lock``: the kernel drops it when
its process ends, however it ends, so a killed run leaves no lock that blocks the next one. Such
a lock belongs to the process, not to its forked children (the supervised plant process, a
sweep's pool), which therefore never keep it alive. The file holds who took the lock, so a
second writer is told who holds it.
"""

from __future__ import annotations

import fcntl
import os
import sys
import time
from pathlib import Path

from ..errors import InputError

__all__ = ["ResultsLock", "check_out_dir", "LOCK_NAME"]

LOCK_NAME = ".cosim.lock"
_HELD: set[str] = set()  # POSIX locks do not exclude the process itself: this does


def check_out_dir(path: str | Path, key: str = "--out") -> Path:
    """``path`` as a results directory: refused (exit 2) when it is a file or lies under one."""
    path = Path(path)
    for p in (path, *path.parents):
        if p.exists() and not p.is_dir():
            what = "is a file" if p == path else f"lies under the file {p}"
            raise InputError("expected a directory for the results, but this path " + what, file=str(path), key=key)
    existing = next((p for p in (path, *path.parents) if p.exists()), None)
    if existing is not None and not os.access(existing, os.W_OK | os.X_OK):
        where = "" if existing == path else f" ({existing} is read-only)"
        raise InputError(f"cannot write here: permission denied{where}", file=str(path), key=key)
    return path


class ResultsLock:
    """Exclusive write access to one results directory (created if missing).

    Parameters
    ----------
    path : path-like
        The results directory.
    what : str
        Who takes the lock, shown to a second writer (``cosim run X.yaml``).

    Raises
    ------
    InputError
        When another process (or another run in this one) holds the lock.
    """

    def __init__(self, path: str | Path, what: str = "") -> None:
        self.path = Path(path)
        self.what = what or " ".join(["cosim", *sys.argv[1:2]])
        self._fd: int | None = None
        self._created: Path | None = None

    def __enter__(self) -> ResultsLock:
        check_out_dir(self.path)
        key = str(self.path.resolve())
        if key in _HELD:
            raise InputError("another run in this process is writing these results", file=str(self.path))
        missing = [p for p in (self.path, *self.path.parents) if not p.exists()]
        self._created = missing[-1] if missing else None  # the topmost folder this lock made
        self.path.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 4096, 0).decode(errors="replace").strip() or "another process"
            os.close(fd)
            self._created = None
            raise InputError(
                f"being written by {holder}; wait for it or choose another --out", file=str(self.path)
            ) from None
        os.ftruncate(fd, 0)
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        os.pwrite(fd, f"pid {os.getpid()} ({self.what}, since {stamp})\n".encode(), 0)
        self._fd = fd
        _HELD.add(key)
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.release(failed=exc_type is not None)

    def release(self, failed: bool = False) -> None:
        """Drop the lock. After a failure before anything was written (bad input found late), the
        folders this lock made are removed again, so a refused command leaves nothing behind."""
        if self._fd is None:
            return
        _HELD.discard(str(self.path.resolve()))
        try:
            os.ftruncate(self._fd, 0)
        finally:
            os.close(self._fd)  # closing drops the lock
            self._fd = None
        if failed and self._created is not None and [p.name for p in self.path.iterdir()] == [LOCK_NAME]:
            (self.path / LOCK_NAME).unlink(missing_ok=True)
            for p in (self.path, *self.path.parents):
                try:
                    p.rmdir()
                except OSError:
                    break
                if p == self._created:
                    break
