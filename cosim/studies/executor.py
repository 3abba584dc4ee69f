"""Where runs execute: local worker processes or a Dask cluster, kept open across batches.

A sweep submits its runs once; a tuning study submits a batch per round of
trials, so the pool (or the Dask client) lives as long as the command and the
workers' imports are paid once. Only the parent process talks to the results
table or the study; workers only run scenarios (:func:`cosim.studies.worker.run_one`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass

from .worker import death_message, failed, run_one

__all__ = ["Job", "RunExecutor"]


@dataclass(frozen=True)
class Job:
    """One resolved scenario to run into ``run_dir``."""

    key: str
    data: dict
    base_dir: str
    run_dir: str
    figures: bool = False  # sweeps and studies render figures only when asked (cosim report DIR does later)


class RunExecutor:
    """Run jobs in parallel; yields ``(job, summary)`` as they finish.

    Parameters
    ----------
    workers : int
        Local worker processes (1: in this process).
    scheduler : str, optional
        A Dask scheduler address, or ``local:N`` for a ``LocalCluster``.
    fresh_process : bool
        Give every run a new worker process (FMUs that allow one instance per process).
    """

    def __init__(self, workers: int = 1, scheduler: str | None = None, fresh_process: bool = False) -> None:
        self.workers = max(1, int(workers))
        self.scheduler = scheduler
        self.fresh_process = fresh_process
        self._pool = None
        self._dask = None

    def __enter__(self) -> RunExecutor:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt) and self._pool is not None:
            # SIGINT or SIGTERM: the runs in progress are abandoned now (a run's folder without its summary is
            # run again on resume), not waited for
            for proc in list(getattr(self._pool, "_processes", {}).values()):
                try:
                    proc.kill()
                except (OSError, AttributeError):
                    pass
        self.close(wait=exc_type is None)

    def close(self, wait: bool = True) -> None:
        """Shut the workers down. ``wait``: until they have exited, as after a sweep that ended normally (the
        workers are idle by then). Not waiting leaves the pool's own thread to send them their stop signal,
        which raced with the command's exit: its finalizers close the pool's queue first, the signal is
        never written, and the exit waits for the idle workers for ever (seen once on a 2 s sweep)."""
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None
        if self._dask is not None:
            from .sweep_dask import close_client

            close_client(*self._dask)
            self._dask = None

    def run(self, jobs: list[Job]) -> Iterator[tuple[Job, dict]]:
        if not jobs:
            return
        if self.scheduler:
            from .sweep_dask import execute_dask, open_client

            if self._dask is None:
                self._dask = open_client(self.scheduler)
            yield from execute_dask(self._dask[0], jobs)
            return
        if self.workers == 1:
            for job in jobs:
                yield job, run_one(job.data, job.base_dir, job.run_dir, job.figures)
            return
        yield from self._run_local(jobs)

    def _new_pool(self, workers: int):
        from concurrent.futures import ProcessPoolExecutor

        from ..fmu.supervise import die_with_parent

        return ProcessPoolExecutor(max_workers=workers, max_tasks_per_child=1 if self.fresh_process else None,
                                   initializer=die_with_parent, initargs=(os.getpid(),))  # fmt: skip

    def _run_local(self, jobs: list[Job]) -> Iterator[tuple[Job, dict]]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        if self._pool is None:
            self._pool = self._new_pool(self.workers)
        futures = {self._pool.submit(run_one, j.data, j.base_dir, j.run_dir, j.figures): j for j in jobs}
        broken: list[Job] = []
        for fut in as_completed(futures):
            job = futures[fut]
            try:
                yield job, fut.result()
            except BrokenProcessPool:
                broken.append(job)  # this run, or one beside it, killed its worker
            except Exception as exc:
                yield job, failed(f"worker failed: {type(exc).__name__}: {exc}")
        if broken:
            # A dead worker breaks the whole pool and every run in it; which run killed it is
            # unknown, so each affected run is retried alone in a pool of its own, and only
            # a run that kills that one is recorded as failed.
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
            for job in broken:
                solo = self._new_pool(1)
                try:
                    yield job, solo.submit(run_one, job.data, job.base_dir, job.run_dir, job.figures).result()
                except BrokenProcessPool:
                    yield job, failed(death_message(job.run_dir))
                finally:
                    solo.shutdown(wait=True, cancel_futures=True)  # see close()
