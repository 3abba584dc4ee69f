"""Forked, supervised calls: the primitives the plant loop's supervisor and the pre-flight smoke run share.

A child is ``os.fork()``ed so it inherits the prepared process; it reports through length-prefixed
pickles in an unlinked temporary file, and a shared one-element array holds the code of the last
call it made into the FMU, so a crash can be placed.
"""

from __future__ import annotations

import mmap
import os
import pickle
import signal
import struct
import sys
import tempfile
import time

import numpy as np

from .plant import CALL_NONE

__all__ = ["call_isolated", "emit_to", "messages", "quiet_faults", "signame"]


def emit_to(fd: int):
    def emit(msg) -> None:
        data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
        os.write(fd, struct.pack("<I", len(data)) + data)

    return emit


def messages(fd: int) -> list:
    os.lseek(fd, 0, os.SEEK_SET)
    raw = b""
    while chunk := os.read(fd, 1 << 20):
        raw += chunk
    out, i = [], 0
    while i + 4 <= len(raw):
        (n,) = struct.unpack_from("<I", raw, i)
        if i + 4 + n > len(raw):
            break  # the child died while writing this one
        try:
            out.append(pickle.loads(raw[i + 4 : i + 4 + n]))
        except Exception:
            break
        i += 4 + n
    return out


def quiet_faults() -> None:
    """In the child: the supervisor reports a crash; a Python fault dump (pytest turns one on) is noise."""
    import faulthandler

    faulthandler.disable()
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends the child; the parent writes what was recorded


def signame(sig: int) -> str:
    try:
        return signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"


def call_isolated(fn, timeout_s: float = 60.0):
    """``fn(trace)`` in a forked child; ``trace`` is a shared one-element array of the last call code.

    Returns ``("ok", value)``, ``("error", message)`` for a Python exception,
    ``("crashed", signal name, code)``, ``("exited", status, code)`` or ``("hung", None, code)``.
    """
    mm = mmap.mmap(-1, 8)
    trace = np.frombuffer(mm, dtype=np.int64, count=1)
    trace[0] = CALL_NONE
    out = tempfile.TemporaryFile(prefix="cosim-call-")
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        code = 0
        try:
            quiet_faults()
            emit = emit_to(out.fileno())
            try:
                emit(("ok", fn(trace)))
            except Exception as exc:
                emit(
                    (
                        "error",
                        f"{type(exc).__name__}: {exc}" if not str(exc).startswith(type(exc).__name__) else str(exc),
                    )
                )
        except BaseException:  # noqa: B036
            code = 70
        finally:
            os._exit(code)
    deadline = time.monotonic() + timeout_s
    status = None
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.01)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        status = None
    code = int(trace[0])
    msgs = messages(out.fileno())
    out.close()
    del trace
    mm.close()
    if status is None:
        return ("hung", None, code)
    if msgs:
        return msgs[-1]
    if os.WIFSIGNALED(status):
        return ("crashed", signame(os.WTERMSIG(status)), code)
    return ("exited", os.WEXITSTATUS(status) if os.WIFEXITED(status) else status, code)
