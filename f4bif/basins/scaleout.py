"""Chunks of work in this process or on a Dask cluster, each result handed back as it arrives.

`map_chunks(fn, tasks, on_result)` calls `fn(*task)` for every task that is not already done and passes
`(index, result)` to `on_result` in the order the results arrive (the caller stores them, e.g. appends them
to a checkpoint file), so that an interrupted run keeps every finished chunk and a lost worker costs only
the chunks it held (Dask reruns them elsewhere). Where a task runs never changes its result.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Sequence

from f4bif.errors import DataError


@dataclass(frozen=True)
class Cluster:
    """Where chunks run: `scheduler` (address of a running Dask scheduler), else `workers` local worker
    processes on a Dask LocalCluster (`processes=False`: threads of this process), else (workers <= 1)
    one after another in this process, without Dask."""

    scheduler: str | None = None
    workers: int | None = None
    processes: bool = True
    timeout_s: float = 10.0

    @property
    def local(self) -> bool:
        return self.scheduler is None and (self.workers is None or self.workers <= 1)

    def describe(self) -> str:
        if self.scheduler:
            return f"Dask scheduler {self.scheduler}"
        if self.local:
            return "this process"
        return f"Dask LocalCluster, {self.workers} {'processes' if self.processes else 'threads'}"


@contextlib.contextmanager
def client(cluster: Cluster) -> Iterator[Any]:
    """A dask.distributed Client for `cluster` (None when it runs in this process); an address that cannot
    be reached raises `DataError` keyed `scheduler`."""
    if cluster.local:
        yield None
        return
    from dask.distributed import Client, LocalCluster  # deferred: dask only when a cluster is asked for
    if cluster.scheduler:
        try:
            c = Client(cluster.scheduler, timeout=cluster.timeout_s, set_as_default=True)
        except (OSError, TimeoutError, ValueError) as err:
            raise DataError(f"cannot reach the Dask scheduler ({type(err).__name__}: {err})",
                            key="scheduler", value=cluster.scheduler) from None
        with c:
            yield c
        return
    with LocalCluster(n_workers=int(cluster.workers), threads_per_worker=1, processes=cluster.processes,
                      dashboard_address=None) as lc, Client(lc, set_as_default=True) as c:
        yield c


def map_chunks(fn: Callable, tasks: Sequence[tuple], on_result: Callable[[int, Any], None], *,
               cluster: Cluster | None = None, done: Sequence[int] = (), progress: Callable[[int], None] | None = None,
               ) -> None:
    """fn(*tasks[i]) for every i not in `done`; on_result(i, result) as each returns (see the module)."""
    cluster = cluster or Cluster()
    todo = [i for i in range(len(tasks)) if i not in set(done)]
    with client(cluster) as c:
        if c is None:
            for i in todo:
                on_result(i, fn(*tasks[i]))
                if progress:
                    progress(i)
            return
        from dask.distributed import as_completed  # deferred: dask only when a cluster is asked for
        futures = {c.submit(fn, *tasks[i], pure=False, key=f"f4bif-chunk-{i}-{id(tasks)}"): i for i in todo}
        try:
            for fut in as_completed(futures):
                i = futures[fut]
                on_result(i, fut.result())
                if progress:
                    progress(i)
        finally:
            for fut in futures:
                fut.cancel()
