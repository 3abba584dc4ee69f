"""The resource budget: what a command is asked to do, estimated before any work, against documented limits.

A scenario, a sweep or a tune file comes from many hands; a typo (``duration: 30000``, ``N: 30, Ns: 30``, a grid
of a billion points, ``--workers 10000``) must not take the machine down. Every command estimates its runs,
the MPC's switching set, its workers and its memory, and refuses what exceeds the budget with the estimate and
the limit (exit 2). ``--budget NAME=VALUE`` (or ``SCARA_COSIM_BUDGET="NAME=VALUE,..."``) raises a limit.

The memory estimate is calibrated on this project's runs (a 2-core x86-64 machine): about 150 MB for the
process, 3.6 kB per plant step (recording, time series, reference), and the MPC's per-sample data (its
prediction and QP matrices, about 2.5 copies of them alive while the run is prepared and saved).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass

from .errors import InputError

__all__ = ["Budget", "estimate_run", "check_run", "check_runs", "check_workers", "ENV"]

ENV = "SCARA_COSIM_BUDGET"
BASE_MB = 150.0
BYTES_PER_PLANT_STEP = 3600.0
MPC_COPIES = 2.5


def _default_workers() -> int:
    return max(8, 4 * (os.cpu_count() or 1))


@dataclass(frozen=True)
class Budget:
    """The limits a command is held to (raise one with ``--budget NAME=VALUE`` or ``SCARA_COSIM_BUDGET``)."""

    memory_mb: float = 4000.0  # the estimated peak of one run's process
    runs: int = 10_000  # runs of one sweep or trials of one study
    workers: int = dataclasses.field(default_factory=_default_workers)  # processes a sweep or study starts
    sequences: int = 65_536  # |S(N, Ns)|: the MPC's switching set, enumerated every sample

    @classmethod
    def current(cls, given: dict | str | list | None = None) -> Budget:
        """The defaults, then ``SCARA_COSIM_BUDGET``, then ``given`` (``{"memory_mb": 8000}`` or
        ``"memory_mb=8000"`` or a list of such)."""
        b = cls()
        for source, key in ((os.environ.get(ENV), ENV), (given, "--budget")):
            b = b._with(_parse(source, key), key)
        return b

    def _with(self, values: dict, key: str) -> Budget:
        names = {f.name for f in dataclasses.fields(self)}
        out = {}
        for name, raw in values.items():
            if name not in names:
                raise InputError(f"unknown budget {name!r}: expected one of {', '.join(sorted(names))}", key=key)
            try:
                v = float(raw)
            except (TypeError, ValueError):
                raise InputError(f"{name}: expected a number, got {raw!r}", key=key) from None
            if not (v > 0 and v < float("inf")):
                raise InputError(f"{name}: expected a finite number > 0, got {raw!r}", key=key)
            out[name] = v if name == "memory_mb" else int(v)
        return dataclasses.replace(self, **out)


def _parse(source, key: str) -> dict:
    if source is None or source == "":
        return {}
    if isinstance(source, dict):
        return dict(source)
    items = source.split(",") if isinstance(source, str) else list(source)
    out = {}
    for item in items:
        if not isinstance(item, str) or "=" not in item:
            raise InputError(f"expected NAME=VALUE (such as memory_mb=8000), got {item!r}", key=key)
        name, value = item.split("=", 1)
        out[name.strip()] = value.strip()
    return out


def _hint(name: str) -> str:
    return f"raise it with --budget {name}=N (or {ENV}={name}=N)"


def estimate_run(scn) -> dict:
    """What one run of ``scn`` needs: plant steps, controller samples, the switching set and memory [MB]."""
    steps = scn.n_ticks
    samples = steps // scn.ratio + 1
    out = {"plant_steps": steps, "controller_samples": samples, "sequences": 0, "memory_mb": BASE_MB}
    out["memory_mb"] += steps * BYTES_PER_PLANT_STEP / 1e6
    if scn.controller.kind == "mpc":
        m, topo = scn.controller.mpc, scn.topology
        nk, nx = m.N * topo.K, 4 * topo.K
        per_sample = 8.0 * (4 * nk * nk + 3 * nk + nx * nx + nx * topo.K)
        out["sequences"] = topo.n_pat**m.Ns
        set_bytes = topo.n_pat * out["sequences"] * m.N * 4.0 * 3  # per previous pattern, and the C's copies
        out["memory_mb"] += (samples * per_sample * MPC_COPIES + set_bytes) / 1e6
    return out


def check_run(scn, budget: Budget | None = None, file: str | None = None) -> dict:
    """Refuse (:class:`InputError`, exit 2) a run the budget cannot hold; else its estimate."""
    b = budget or Budget.current()
    est = estimate_run(scn)
    file = file or scn.source().get("file") or "<scenario>"
    if est["sequences"] > b.sequences:
        m = scn.controller.mpc
        raise InputError(
            f"N = {m.N}, Ns = {m.Ns} on {scn.topology.n_pat} service patterns is |S| = {est['sequences']:,} "
            f"sequences to solve every sample: above the budget of {b.sequences:,} ({_hint('sequences')}, or "
            "lower Ns)", file=file, key="controller.mpc.Ns")  # fmt: skip
    if est["memory_mb"] > b.memory_mb:
        raise InputError(
            f"this run needs about {est['memory_mb']:,.0f} MB ({est['plant_steps']:,} plant steps of "
            f"{scn.plant.step:g} s): above the budget of {b.memory_mb:,.0f} MB ({_hint('memory_mb')}, or "
            "shorten duration)", file=file, key="duration")  # fmt: skip
    avail = _available_memory()
    if avail is not None and est["memory_mb"] * 1e6 > 0.5 * avail:  # a raised budget cannot make memory
        raise InputError(
            f"this run needs about {est['memory_mb']:,.0f} MB ({est['plant_steps']:,} plant steps of "
            f"{scn.plant.step:g} s): more than half of the {avail / 1e6:,.0f} MB available now; "
            "shorten duration or record at a coarser plant.step", file=file, key="duration")  # fmt: skip
    return est


def _available_memory() -> int | None:
    """Bytes of memory available now (Linux: MemAvailable), or None where it cannot be read."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_runs(n: int, budget: Budget | None = None, file: str | None = None, what: str = "runs") -> None:
    b = budget or Budget.current()
    if n > b.runs:
        raise InputError(f"{n:,} {what}: above the budget of {b.runs:,} ({_hint('runs')})", file=file)


def check_workers(workers, budget: Budget | None = None, key: str = "--workers") -> int | None:
    """``workers`` as a count of processes (``None``: the default), or :class:`InputError`."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int):
        raise InputError(f"expected a whole number of workers >= 1, got {workers!r}", key=key)
    if workers < 1:
        raise InputError(f"expected a number of workers >= 1, got {workers}", key=key)
    b = budget or Budget.current()
    if workers > b.workers:
        raise InputError(f"{workers} workers: above the budget of {b.workers} processes here "
                         f"({os.cpu_count()} cores; {_hint('workers')})", key=key)  # fmt: skip
    return workers
