"""Runs on a Dask cluster (optional extra ``cluster``: ``pip install 'ripna_events[cluster]'``).

``map_on_dask("tcp://host:8786", fn, jobs)`` submits one task per job to the scheduler
at that address; ``"local"`` starts a throw-away ``LocalCluster`` on this machine, which
is how the tests exercise this path. Workers need ripna_events installed.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

__all__ = ["ClusterError", "map_on_dask"]

R = TypeVar("R")


class ClusterError(RuntimeError):
    """Dask is missing or the scheduler cannot be reached."""


def map_on_dask(address: str, fn: Callable[[Any], R],
                jobs: Sequence[Any]) -> Iterator[tuple[int, R]]:
    """Yield (index, fn(job)) for every job as the cluster finishes them.

    Callers that store results do so as they arrive, so a lost cluster loses only runs
    in flight. A worker that dies has its jobs run again by the others (Dask's own
    rescheduling); a job that has killed ``distributed.scheduler.allowed-failures``
    workers (3 by default), or a lost connection to the scheduler, ends the iteration
    with a :class:`ClusterError`.
    """
    try:
        from concurrent.futures import CancelledError

        from dask.distributed import Client, LocalCluster, as_completed
        from distributed.scheduler import KilledWorker
    except ImportError:
        raise ClusterError(
            "running on a cluster needs Dask: pip install 'ripna_events[cluster]'") from None
    cluster = None
    try:
        if address == "local":
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            client = Client(address, timeout="10s")
    except (OSError, ValueError, TypeError) as exc:  # unreachable, or not an address
        if cluster is not None:
            cluster.close()
        raise ClusterError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        futures = [client.submit(fn, job, pure=False) for job in jobs]
        index = {f.key: k for k, f in enumerate(futures)}
        for fut in as_completed(futures):
            try:
                result = fut.result()
            except KilledWorker as exc:
                raise ClusterError(f"a run on the Dask cluster at {address} killed its "
                                   f"workers: {exc}") from None
            except (CancelledError, OSError) as exc:
                reason = " ".join(str(exc).split()) or type(exc).__name__
                raise ClusterError(f"lost the Dask cluster at {address}: {reason}") from None
            yield index[fut.key], result
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
