"""Runs on a Dask cluster (``--scheduler ADDRESS``).

Each run is one task executing :func:`cosim.studies.worker.run_one` on a worker; the
workers need this package installed and must see the output directory (a
shared file system), as local processes do. ``--scheduler local:N`` starts a
``LocalCluster`` of N single-threaded workers (for trying it out, and for the
tests).
"""

from __future__ import annotations

from ..errors import InputError

__all__ = ["open_client", "close_client", "execute_dask"]


def open_client(address: str):
    """``(client, cluster_or_None)`` for a scheduler address or ``local[:N]``."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError("dask.distributed is not installed: pip install -e '.[dask]'", key="--scheduler") from None
    if address.startswith("local"):
        try:
            n = int(address.split(":", 1)[1]) if ":" in address else 2
        except ValueError:
            raise InputError(f"expected local:N with N workers, got {address!r}", key="--scheduler") from None
        if n < 1:
            raise InputError(f"expected local:N with N >= 1, got {address!r}", key="--scheduler")
        import dask

        # a task whose worker died is not handed to the next worker (the default retries it 3 times)
        dask.config.set({"distributed.scheduler.allowed-failures": 0})
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        return Client(cluster), cluster
    try:
        return Client(address, timeout=10), None
    except Exception as exc:
        raise InputError(f"cannot reach the Dask scheduler {address!r}: {exc}", key="--scheduler") from None


def close_client(client, cluster) -> None:
    client.close()
    if cluster is not None:
        cluster.close()


def execute_dask(client, jobs):
    """Yield ``(job, summary)`` as tasks finish on the cluster.

    ``retries=0``: a run whose worker died is recorded as failed, not handed to
    the next worker to kill it too.
    """
    import uuid

    from dask.distributed import as_completed

    from .worker import death_message, failed, run_one

    futures = {}
    for job in jobs:
        key = f"run-{job.key}-{uuid.uuid4().hex[:12]}"
        fut = client.submit(run_one, job.data, job.base_dir, job.run_dir, job.figures, key=key, pure=False, retries=0)
        futures[fut] = job
    for fut in as_completed(list(futures)):
        job = futures[fut]
        try:
            summary = fut.result()
        except Exception as exc:
            msg = death_message(job.run_dir)
            summary = failed(msg if "died" not in msg else f"Dask task failed: {type(exc).__name__}: {exc}")
        yield job, summary
