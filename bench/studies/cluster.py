"""Where the studies' tasks run: in this process, on a local Dask cluster, or on a scheduler.

One place starts the cluster (:func:`dask_cluster`): a local one of ``workers`` processes with
one thread each (``threads_per_worker = 1``), whose workers ignore Ctrl-C, or the
dask.distributed scheduler at an address (``tcp://host:8786``: workers started by hand with
``dask worker ADDRESS --nthreads 1``, or by dask-jobqueue). Every task first calls
:func:`worker_setup`: the LLVM path (a worker of an outside cluster has not inherited it), BLAS
and OpenMP pinned to one thread, and drjit's pool to the worker's share of the cores (the
tracing, two workers on two cores: one LLVM thread each; on a scheduler's workers, their
machine's cores over the Dask threads on it, :func:`shared_threads`).

:class:`Tasks` maps a function over independent items — a dataset's frames, a campaign's
launches, a budget's runs — in order, in this process (``workers = 1``, no scheduler: no
cluster at all) or one task per item on the cluster; each item's result depends only on the
item, so the results are the same wherever they ran.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from avubench.bench.limits import check_count

__all__ = [
    "SHARE_CORES",
    "ClusterError",
    "Tasks",
    "dask_cluster",
    "first_line",
    "shared_threads",
    "worker_setup",
]


class ClusterError(RuntimeError):
    """The cluster could not be started or reached (one line)."""


#: ``threads`` for a scheduler's workers: each shares its machine's cores among the Dask
#: threads there (:func:`shared_threads`).
SHARE_CORES = -1


def worker_setup(threads: int = 0) -> None:
    """A task's first call in its worker: the LLVM path, one BLAS thread, ``threads`` drjit threads
    (0: drjit's own default; :data:`SHARE_CORES`: :func:`shared_threads`)."""
    from avubench.bench.threads import pin_threads
    from avubench.scenes.variant import configure_llvm

    configure_llvm()
    pin_threads()
    if threads == SHARE_CORES:
        threads = shared_threads()
    if threads:
        import drjit as dr

        if dr.thread_count() != threads:
            dr.set_thread_count(threads)


@functools.lru_cache(maxsize=1)
def shared_threads() -> int:
    """drjit threads for a task in this Dask worker: its machine's cores over the Dask threads of
    every worker on that host (as the scheduler lists them when first asked), at least 1. A worker
    process started by hand (``dask worker --nworkers 4 --nthreads 1`` on 16 cores: 4 each) does
    not oversubscribe its machine the way drjit's default, every core a worker, would."""
    from dask.distributed import get_client, get_worker

    worker = get_worker()
    listed = get_client().scheduler_info(n_workers=-1)["workers"]
    me = listed.get(worker.address, {})
    host = me.get("host")
    on_host = sum(w.get("nthreads", 1) for w in listed.values() if w.get("host") == host) if host else 0
    return max(1, (os.cpu_count() or 1) // max(on_host, worker.state.nthreads, 1))


def first_line(e: BaseException) -> str:
    """An exception's first line, or its type's name."""
    text = str(e).strip()
    return text.splitlines()[0] if text else type(e).__name__


@contextlib.contextmanager
def dask_cluster(
    workers: int, scheduler: str | None, timeout_s: float = 10.0, error: type[Exception] = ClusterError
) -> Iterator[tuple[Any, int]]:
    """``(client, drjit threads per task)``: of the scheduler at ``scheduler``, or of a local cluster
    of ``workers`` processes that ignore Ctrl-C (the run, not each worker, answers it). One that
    cannot be started or reached within ``timeout_s`` raises ``error`` in one line."""
    import signal

    from dask.distributed import Client, LocalCluster

    cluster = None
    try:
        if scheduler:
            client, threads = Client(scheduler, timeout=timeout_s), SHARE_CORES
        else:
            # Workers inherit an ignored SIGINT (and Python keeps it ignored): no tracebacks from them.
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                cluster = LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    # The scheduler's HTTP server (its metrics) on a free port: 8787 may be another
                    # cluster's on a shared machine, and taking it warns.
                    scheduler_kwargs={"dashboard_address": ":0"},
                    silence_logs=logging.CRITICAL,  # a failed task is reported once, in one line
                )
            finally:
                signal.signal(signal.SIGINT, previous)
            client = Client(cluster)
            threads = max(1, (os.cpu_count() or 1) // workers)
    except (OSError, TimeoutError) as e:
        if cluster is not None:
            cluster.close()
        where = f"the Dask scheduler at {scheduler}" if scheduler else "a local Dask cluster"
        raise error(f"cannot start on {where}: {first_line(e)}") from None
    try:
        yield client, threads
    finally:
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


def _task(fn: Callable[..., Any], threads: int, args: tuple[Any, ...]) -> Any:
    worker_setup(threads)
    return fn(*args)


class Tasks:
    """Independent tasks, in this process or on Dask (module docstring); a context manager."""

    def __init__(self, workers: int = 1, scheduler: str | None = None, timeout_s: float = 10.0) -> None:
        check_count("workers", workers)
        self.workers, self.scheduler, self.timeout_s = workers, scheduler, timeout_s
        self._stack = contextlib.ExitStack()
        self._client: Any = None
        self._threads = 0

    def __enter__(self) -> Tasks:
        if self.workers > 1 or self.scheduler:
            from avubench.scenes.variant import configure_llvm

            configure_llvm()  # before any worker starts: they inherit DRJIT_LIBLLVM_PATH
            self._client, self._threads = self._stack.enter_context(
                dask_cluster(self.workers, self.scheduler, self.timeout_s)
            )
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    def map(
        self,
        fn: Callable[..., Any],
        items: Sequence[tuple[Any, ...]],
        done: Callable[[Any], None] | None = None,
    ) -> list[Any]:
        """``[fn(*item) for item in items]``, in order; ``done(result)`` as each finishes."""
        if self._client is None:
            out = []
            for item in items:
                out.append(fn(*item))
                if done is not None:
                    done(out[-1])
            return out
        from dask.distributed import as_completed

        futures = [self._client.submit(_task, fn, self._threads, item, pure=False) for item in items]
        try:
            for fut in as_completed(futures):
                if done is not None:
                    done(fut.result())
            return [f.result() for f in futures]
        finally:
            for f in futures:
                f.cancel()
