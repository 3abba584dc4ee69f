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

__all__ = ["call_isolated", "emit_to", "fork", "kill", "messages", "quiet_faults", "signame"]


def fork() -> tuple[int, int | None]:
    """``os.fork()`` with SIGINT and SIGTERM held: returns ``(pid, signal)``, the signal that arrived meanwhile or
    None.

    The fork runs the interpreter's at-fork hooks (logging's lock among them); a ``KeyboardInterrupt`` raised
    inside one is printed as "Exception ignored" and lost, so a Ctrl-C just as a run started its child let the run
    and the sweep go on. While the fork runs, the two signals are recorded instead of raised; the caller
    acts on the one returned where it can stop cleanly. Outside the main thread Python runs no signal handler
    in this thread, so there is nothing to hold."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return os.fork(), None
    caught: list[int] = []
    # an ignored or default signal stays as it is
    held = {s: h for s in (signal.SIGINT, signal.SIGTERM) if callable(h := signal.getsignal(s))}
    for s in held:
        signal.signal(s, lambda signum, frame: caught.append(signum))
    pid = -1
    try:
        pid = os.fork()
    finally:
        for s, h in held.items():  # the child: Ctrl-C ends it (its parent keeps what it reported)
            signal.signal(s, signal.SIG_DFL if pid == 0 else h)
    return pid, (caught[0] if caught else None)


def kill(pid: int) -> None:
    """End a forked child now and reap it."""
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)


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


def quiet_faults(parent: int | None = None) -> None:
    """In the child: the supervisor reports a crash; a Python fault dump (pytest turns one on) is noise. The
    child dies with ``parent`` (its pid before the fork), a SIGKILL of the parent included."""
    import faulthandler

    faulthandler.disable()
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends the child; the parent writes what was recorded
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(parent)


def die_with_parent(parent: int | None = None) -> None:
    """Have the kernel kill this process when its parent ends, however it ends (Linux: PR_SET_PDEATHSIG); if
    the parent is already gone (it died between the fork and this call), end now."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if parent is not None and os.getppid() != parent:
        os._exit(1)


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
    parent = os.getpid()
    pid, caught = fork()
    if pid == 0:
        code = 0
        try:
            quiet_faults(parent)
            if caught is not None:  # the parent stops too (below)
                os._exit(128 + caught)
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
    if caught is not None:
        from ..errors import Interrupted

        kill(pid)
        out.close()
        raise Interrupted(caught)
    deadline = time.monotonic() + timeout_s
    status = None
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.01)
    else:
        kill(pid)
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
