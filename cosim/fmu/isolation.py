"""The plant loop in a supervised process: a crash or a hang of a vendor FMU costs only its run.

Design. The parent prepares everything (reference, LTV and QP data, compiled
kernels, the controller), then ``os.fork()``s. The child instantiates and
initialises the FMU and runs the loop of :func:`cosim.master.simulate`,
recording straight into an anonymous shared ``mmap``: the time series, the
per-step compute times, the controller's per-step figures (encoded as a float
matrix), the row counters and the code of the last call made into the FMU.
Rare events (a new controller-table column, an FMU log line, the end of the
loop) are appended to an unlinked temporary file. So the parent, which writes
the results, holds every row recorded up to the instant the child died,
whatever killed it: a signal (SIGSEGV, SIGABRT, SIGFPE, SIGBUS), ``exit()``
inside the FMU, or the watchdog's SIGKILL.

Why fork: the child inherits the prepared process (no re-import: ``spawn``
would pay about 1.2 s of imports per run, and a forkserver would have to
preload and still re-create the controller), and ``os.fork`` works inside
daemonic processes, such as a Dask worker's or a process pool's, where
``multiprocessing`` may not start children. The child leaves with
``os._exit`` so that it never runs the parent's clean-up code.
"""

from __future__ import annotations

import mmap
import os
import select
import signal
import sys
import tempfile
import time

import numpy as np

from ..master import Recording, new_recording, recording_shapes, simulate
from .plant import CALL_NONE
from .supervise import emit_to, fork, kill, messages, quiet_faults, signame

__all__ = ["execute_isolated", "CtrlTable"]

_MAX_COLS = 64  # controller-table columns kept in shared memory (an MPC + UKF run uses 17)
_ROWS, _CTRL, _STARTED, _CALL = range(4)  # the shared counters


class CtrlTable:
    """The controller's per-step ``info`` dicts as rows of a float matrix (shared with the parent).

    A column's layout (key, first column, width, kind) is announced through ``emit`` when the
    key first appears; strings are coded per column, each new one announced once.
    """

    def __init__(self, matrix: np.ndarray, emit) -> None:
        self.m = matrix
        self.emit = emit
        self.cols: dict[str, tuple[int, int, str]] = {}
        self.vocab: dict[tuple[str, str], int] = {}
        self.next = 0
        self.j = 0

    def _add(self, key: str, v) -> tuple[int, int, str] | None:
        if isinstance(v, (bool, np.bool_)):
            kind, width = "bool", 1
        elif isinstance(v, (int, np.integer)):
            kind, width = "int", 1
        elif isinstance(v, str):
            kind, width = "str", 1
        elif isinstance(v, (np.ndarray, list, tuple)):
            kind, width = "array", len(v)
        else:
            kind, width = "float", 1
        if self.next + width > self.m.shape[1]:
            self.cols[key] = None
            self.emit(("dropped", key))
            return None
        col = (self.next, width, kind)
        self.next += width
        self.cols[key] = col
        self.emit(("col", key, *col))
        return col

    def append(self, info: dict) -> None:
        row = self.m[self.j]
        for key, v in info.items():
            col = self.cols[key] if key in self.cols else self._add(key, v)
            if col is None or v is None:
                continue
            start, width, kind = col
            if kind == "array":
                row[start : start + width] = v
            elif kind == "str":
                code = self.vocab.get((key, v))
                if code is None:
                    code = self.vocab[(key, v)] = len(self.vocab)
                    self.emit(("str", code, v))
                row[start] = code
            else:
                row[start] = v
        self.j += 1

    @staticmethod
    def decode(m: np.ndarray, n: int, cols: list[tuple], strings: dict[int, str]) -> list[dict]:
        # column by column (tolist converts a column at C speed), then one dict per row
        keys, columns = [], []
        for key, start, width, kind in cols:
            keys.append(key)
            if kind == "array":
                columns.append(list(m[:n, start : start + width].copy()))
                continue
            vals = m[:n, start].tolist()  # NaN stays float('nan'): a float column keeps it
            if kind == "bool":
                vals = [None if v != v else bool(v) for v in vals]
            elif kind == "int":
                vals = [None if v != v else int(v) for v in vals]
            elif kind == "str":
                vals = [None if v != v else strings.get(int(v), "?") for v in vals]
            columns.append(vals)
        if not keys:
            return [{} for _ in range(n)]
        return [dict(zip(keys, row, strict=True)) for row in zip(*columns, strict=True)]


class _Shared:
    """One anonymous shared mapping carved into the recording's arrays."""

    def __init__(self, n_ticks: int, ratio: int, n_states: int, K: int) -> None:
        n_ctrl = n_ticks // ratio + 1
        shapes = {"counters": ((8,), np.int64)}
        shapes.update({k: (v, np.float64) for k, v in recording_shapes(n_ticks, ratio, n_states, K).items()})
        shapes["ctrl"] = ((n_ctrl, _MAX_COLS), np.float64)
        size = sum(int(np.prod(s)) * 8 for s, _ in shapes.values())
        self.mm = mmap.mmap(-1, max(size, 8))  # MAP_SHARED | MAP_ANONYMOUS: seen by parent and child
        self.arrays: dict[str, np.ndarray] = {}
        off = 0
        for name, (shape, dtype) in shapes.items():
            n = int(np.prod(shape))
            self.arrays[name] = np.frombuffer(self.mm, dtype=dtype, count=n, offset=off).reshape(shape)
            off += n * 8
        self.arrays["counters"][:] = 0
        self.arrays["ctrl"][:] = np.nan

    def close(self) -> None:
        self.arrays.clear()
        try:
            self.mm.close()
        except BufferError:  # a view is still alive somewhere; the mapping goes with the process
            pass


class _LogTee(list):
    """The plant's log lines, each also sent to the parent as it arrives (rare events)."""

    def __init__(self, emit) -> None:
        super().__init__()
        self.emit = emit

    def append(self, line) -> None:
        super().append(line)
        self.emit(("log", line))


def _child(ctx, sh: _Shared, emit, instantiate, options: dict) -> None:
    a = sh.arrays
    C = a["counters"]
    plant = ctx.plant
    plant.trace = C[_CALL : _CALL + 1]
    plant.log_lines = _LogTee(emit)
    rec = new_recording(ctx.scn.n_ticks, ctx.scn.ratio, *a["x"].shape[1:], a["u"].shape[1],
                        {k: a[k] for k in ("x", "y", "u", "pattern", "step_time_s")})  # fmt: skip
    rec.ctrl_info = CtrlTable(a["ctrl"], emit)
    try:
        try:
            instantiate(ctx)
        except Exception as exc:
            from ..errors import InputError

            emit(("input_error" if isinstance(exc, InputError) else "error", str(exc)))
            return
        C[_STARTED] = 1
        out = simulate(plant, ctx.controller, ctx.encoder, counters=C[_ROWS : _CTRL + 1], rec=rec, **options)
        emit(("done", out.error, out.loop_s, out.sharing_violations, out.overrun_holds))
    finally:
        plant.terminate()
        C[_CALL] = CALL_NONE


def execute_isolated(ctx, instantiate, options: dict, progress: bool = False, while_waiting=None) -> Recording:
    """Run the plant loop in a forked, supervised child; return what it recorded, crash or not.

    Parameters
    ----------
    ctx : cosim.runner.RunContext
        The prepared run (scenario, plant, controller, encoder).
    instantiate : callable
        ``instantiate(ctx)``: instantiates and initialises the plant, in the child.
    options : dict
        The keyword arguments of :func:`cosim.master.simulate`.
    while_waiting : callable, optional
        Called in the parent once the child runs (to import what writing the results needs
        on the other core meanwhile); a failure in it is ignored.
    """
    scn = ctx.scn
    sh = _Shared(scn.n_ticks, scn.ratio, len(ctx.plant.outputs), ctx.plant.K)
    log = tempfile.TemporaryFile(prefix="cosim-run-")
    alive_r, alive_w = os.pipe()  # closes when the child ends, however it ends
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid, caught = fork()
    if pid == 0:  # the supervised child
        code = 0
        try:
            os.close(alive_r)
            quiet_faults(parent)
            if caught is not None:  # the parent records the run as interrupted (below)
                os._exit(128 + caught)
            _child(ctx, sh, emit_to(log.fileno()), instantiate, options)
        except BaseException as exc:  # noqa: B036 - nothing may escape into the parent's code
            try:
                emit_to(log.fileno())(("error", f"{type(exc).__name__}: {exc}"))
            except BaseException:  # noqa: B036
                pass
            code = 70
        finally:
            os._exit(code)
    os.close(alive_w)
    try:
        try:
            if caught is not None:  # SIGINT or SIGTERM while the child was forked
                from ..errors import Interrupted

                raise Interrupted(caught)
            if while_waiting is not None:
                try:
                    while_waiting()
                except Exception:  # noqa: S110 - best effort: a failure here shows when the results are written
                    pass
        except KeyboardInterrupt as exc:  # before the loop: the child stops, as it would in it
            status, killed = _interrupted(pid, exc)
        else:
            status, killed = _supervise(pid, alive_r, sh, scn, progress)
        return _collect(ctx, sh, messages(log.fileno()), status, killed)
    finally:
        os.close(alive_r)
        log.close()
        ctx.plant.terminate()  # the parent's copy: only removes the extracted FMU
        sh.close()


def _supervise(pid: int, alive_r: int, sh: _Shared, scn, progress: bool) -> tuple[int, str | None]:
    """Wait for the child; kill it if the loop stalls for ``options.watchdog_s``. Returns (status, why)."""
    C = sh.arrays["counters"]
    bar = None
    if progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=scn.n_ticks + 1, desc=scn.name, unit="tick", unit_scale=True, leave=False, file=sys.stderr)
    watchdog = scn.options.watchdog_s
    last = (-1, -1)
    last_change = time.monotonic()
    killed = None
    try:
        while True:
            ready, _, _ = select.select([alive_r], [], [], 0.05)
            if ready:
                break
            now = time.monotonic()
            seen = (int(C[_ROWS]), int(C[_CTRL]))
            if bar is not None:
                bar.n = seen[0]
                bar.refresh()
            if seen != last or not C[_STARTED]:
                last, last_change = seen, now  # instantiation and precompute are not watched
            elif now - last_change > watchdog:
                killed = f"watchdog: no plant or controller step completed for {watchdog:g} s"
                os.kill(pid, signal.SIGKILL)
                break
    except KeyboardInterrupt as exc:
        return _interrupted(pid, exc)
    except BaseException:
        kill(pid)
        raise
    finally:
        if bar is not None:
            bar.close()
    _, status = os.waitpid(pid, 0)
    return status, killed


def _interrupted(pid: int, exc: KeyboardInterrupt) -> tuple[int, str]:
    """SIGINT or SIGTERM: the child stops, what it recorded is kept (``_collect`` reads the status)."""
    from ..errors import signal_of

    kill(pid)
    return 0, f"interrupted:{signal_of(exc)}"


def _collect(ctx, sh: _Shared, msgs: list, status: int, killed: str | None) -> Recording:
    from ..errors import InputError

    scn = ctx.scn
    a = sh.arrays
    C = a["counters"]
    rows, n_ctrl, call = int(C[_ROWS]), int(C[_CTRL]), int(C[_CALL])
    cols, strings, done = [], {}, None
    for m in msgs:
        if m[0] == "col":
            cols.append(m[1:])
        elif m[0] == "str":
            strings[m[1]] = m[2]
        elif m[0] == "log":
            ctx.plant.log_lines.append(m[1])
        elif m[0] == "input_error":
            raise InputError(m[1])  # e.g. a GUID mismatch found at instantiation: bad input, as in process
        elif m[0] in ("done", "error"):
            done = m
    dt, ratio = scn.plant.step, scn.ratio
    rec = Recording(
        t=np.arange(rows) * dt,
        x=a["x"][:rows].copy(),
        y=a["y"][:rows].copy(),
        u=a["u"][:rows].copy(),
        pattern=a["pattern"][:rows].copy(),
        rows=rows,
        ctrl_t=[(j * ratio) * dt for j in range(n_ctrl)],
        ctrl_info=CtrlTable.decode(a["ctrl"], n_ctrl, cols, strings),
        step_time_s=a["step_time_s"][:n_ctrl].copy(),
    )
    t_now = max(rows - 1, 0) * dt
    where = ctx.plant.call_name(call)
    if killed and killed.startswith("interrupted:"):
        from ..errors import interrupted_message

        rec.interrupted = int(killed.split(":")[1])
        rec.error = interrupted_message(rec.interrupted, t_now)
        return rec
    if done is not None and done[0] == "done":
        rec.error, rec.loop_s, rec.sharing_violations, rec.overrun_holds = done[1:]
        if os.WIFSIGNALED(status) or killed:  # the loop had finished: only terminate/free was hit
            ctx.plant.log_lines.append(f"[Error] the plant process died after the run: {_how(status, killed)}")
        return rec
    if done is not None:  # a Python error in the supervised process, outside the loop
        rec.error = f"{done[1]} (in the plant process, at t = {t_now:.6g} s)"
    elif killed:
        rec.error = f"{killed}; {where} did not return (t = {t_now:.6g} s)"
    elif os.WIFSIGNALED(status):
        rec.error = f"FMU crashed ({signame(os.WTERMSIG(status))}) at t = {t_now:.6g} s in {where}"
    else:
        code = os.WEXITSTATUS(status) if os.WIFEXITED(status) else status
        rec.error = f"the plant process exited (status {code}) at t = {t_now:.6g} s in {where}: the FMU called exit()"
    tail = "; ".join(ctx.plant.log_lines[-3:])
    if tail:
        rec.error += f" (FMU log: {tail})"
    return rec


def _how(status: int, killed: str | None) -> str:
    if killed:
        return killed
    return signame(os.WTERMSIG(status))
