"""Sweeps on a Dask cluster (``cosim sweep --scheduler ADDRESS``).

Each run is one task executing :func:`cosim.sweep.run_one` on a worker; the
workers need this package installed and must see the ``--out`` directory
(a shared file system), as local processes do. ``--scheduler local:N``
starts a ``LocalCluster`` of N single-threaded workers (for trying it out,
and for the tests).
"""

from __future__ import annotations

from pathlib import Path

from .errors import InputError

__all__ = ["execute_dask"]


def _client(address: str):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError("dask.distributed is not installed: pip install -e '.[dask]'", key="--scheduler") from None
    if address.startswith("local"):
        n = int(address.split(":", 1)[1]) if ":" in address else 2
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        return Client(cluster), cluster
    try:
        return Client(address, timeout=10), None
    except Exception as exc:
        raise InputError(f"cannot reach the Dask scheduler: {exc}", key="--scheduler") from None


def execute_dask(todo, out: Path, address: str):
    """Yield ``(run, summary)`` as tasks finish on the cluster."""
    from dask.distributed import as_completed

    from .sweep import run_one

    client, cluster = _client(address)
    try:
        futures = {}
        for run in todo:
            fut = client.submit(
                run_one, run.data, run.base_dir, str(out / run.hash[:16]), key=f"run-{run.hash}", pure=False
            )
            futures[fut] = run
        for fut in as_completed(list(futures)):
            run = futures[fut]
            try:
                summary = fut.result()
            except Exception as exc:
                summary = {"status": "error", "passed": False, "error": f"Dask task failed: {exc}"}
            yield run, summary
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
