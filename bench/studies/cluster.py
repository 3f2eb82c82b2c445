"""Where the studies' tasks run: in this process, on a local Dask cluster, or on a scheduler.

One place starts the cluster (:func:`dask_cluster`): a local one of ``workers`` processes with
one thread each (``threads_per_worker = 1``), whose workers ignore Ctrl-C, or the
dask.distributed scheduler at an address (``tcp://host:8786``: workers started by hand with
``dask worker ADDRESS --nthreads 1``, or by dask-jobqueue). A scheduler must answer as Dask
within 15 s (a silent socket or the dashboard's HTTP port is refused in one line) and have a
worker within ``--worker-timeout`` (60 s; it says that it waits); ``--workers`` is at most 4 ×
the cores unless ``--max-workers`` says more (:func:`check_workers`, the one place it is
checked; :class:`ClusterLimits`). Every task first calls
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

import asyncio
import contextlib
import contextvars
import dataclasses
import functools
import logging
import math
import os
import socket
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from avubench.bench.limits import check_count

__all__ = [
    "CONNECT_TIMEOUT_S",
    "SHARE_CORES",
    "WORKERS_PER_CORE",
    "WORKER_TIMEOUT_S",
    "ClusterError",
    "ClusterLimits",
    "Tasks",
    "check_workers",
    "cluster_limits",
    "dask_cluster",
    "first_line",
    "shared_threads",
    "use_limits",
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


#: Seconds to reach a scheduler and hear it answer as Dask (``--scheduler``).
CONNECT_TIMEOUT_S = 15.0
#: Seconds to wait for a scheduler's first worker (``--worker-timeout``).
WORKER_TIMEOUT_S = 60.0
#: Local workers per core, at most, unless ``--max-workers`` says more.
WORKERS_PER_CORE = 4


@dataclasses.dataclass(frozen=True)
class ClusterLimits:
    """How long a run waits for its cluster (s) and how many local workers it may start
    (``None``: :data:`WORKERS_PER_CORE` × the cores). The CLI sets them for a command
    (:func:`cluster_limits`); :func:`dask_cluster` and :class:`Tasks` read them."""

    connect_timeout_s: float = CONNECT_TIMEOUT_S
    worker_timeout_s: float = WORKER_TIMEOUT_S
    max_workers: int | None = None


_LIMITS: contextvars.ContextVar[ClusterLimits | None] = contextvars.ContextVar("cluster_limits", default=None)


def _limits() -> ClusterLimits:
    return _LIMITS.get() or ClusterLimits()


@contextlib.contextmanager
def cluster_limits(
    connect_timeout_s: float | None = None,
    worker_timeout_s: float | None = None,
    max_workers: int | None = None,
) -> Iterator[ClusterLimits]:
    """Within the block, these limits (those given; the others as they were)."""
    given = {"connect_timeout_s": connect_timeout_s, "worker_timeout_s": worker_timeout_s,
             "max_workers": max_workers}  # fmt: skip
    for name, v in given.items():
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ClusterError(f"--{name.removesuffix('_s').replace('_', '-')} must be above 0; got {v}")
    token = _LIMITS.set(dataclasses.replace(_limits(), **{k: v for k, v in given.items() if v is not None}))
    try:
        yield _limits()
    finally:
        _LIMITS.reset(token)


def use_limits(worker_timeout_s: float | None = None, max_workers: int | None = None) -> None:
    """From now on in this context (a CLI command), these limits, the others at their defaults."""
    given = {"worker_timeout_s": worker_timeout_s, "max_workers": max_workers}
    _LIMITS.set(ClusterLimits(**{k: v for k, v in given.items() if v is not None}))


def check_workers(workers: int, max_workers: int | None = None) -> None:
    """Refuse (:class:`ValueError`, one line) fewer than 1 local worker, or more than
    ``max_workers`` (default the limits' own, else :data:`WORKERS_PER_CORE` × the cores)."""
    check_count("workers", workers)
    cores = os.cpu_count() or 1
    top = max_workers or _limits().max_workers or WORKERS_PER_CORE * cores
    if workers > top:
        raise ValueError(
            f"--workers {workers} is more than {top} ({WORKERS_PER_CORE} × the {cores} cores"
            " unless --max-workers says more)"
        )


def _tcp_endpoint(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of a ``tcp://host:port`` or ``host:port`` address; ``None`` for another
    scheme (tls://, inproc://), which :func:`_probe` leaves to Dask."""
    scheme, sep, rest = address.rpartition("://")
    if sep and scheme != "tcp":
        return None
    host, _, port = rest.rpartition(":")
    try:
        return host.strip("[]") or "127.0.0.1", int(port)
    except ValueError:
        raise ClusterError(
            f"--scheduler {address!r}: expected tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786"
        ) from None


def _probe(address: str, timeout_s: float) -> None:
    """Connect to ``address`` and read the handshake a Dask scheduler sends first (its msgpack
    names ``pickle-protocol``), all within ``timeout_s``; else :class:`ClusterError` in one line:
    nothing there, or something that is not Dask (a silent socket, the dashboard's HTTP port)."""
    end = _tcp_endpoint(address)
    if end is None:
        return
    deadline = time.monotonic() + timeout_s
    try:
        with socket.create_connection(end, timeout=timeout_s) as sock:
            got = b""
            while b"pickle-protocol" not in got and len(got) < 1 << 16:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError
                sock.settimeout(left)
                chunk = sock.recv(4096)
                if not chunk:
                    break
                got += chunk
    except TimeoutError:
        raise ClusterError(
            f"{address} accepts connections but did not answer as a Dask scheduler within {timeout_s:g} s"
            " (is it the dashboard's HTTP port? the scheduler's is usually 8786)"
        ) from None
    except OSError as e:
        raise ClusterError(f"cannot start on the Dask scheduler at {address}: {first_line(e)}") from None
    if b"pickle-protocol" not in got:
        raise ClusterError(f"{address} is not a Dask scheduler (it answered something else)")


def _wait_for_workers(client: Any, address: str, timeout_s: float) -> None:
    """Return once the scheduler has a worker; say so on stderr when it has none, and give up with
    :class:`ClusterError` after ``timeout_s``."""
    if client.scheduler_info(n_workers=-1).get("workers"):
        return
    print(
        f"avubench: the Dask scheduler at {address} has no workers; waiting up to {timeout_s:g} s"
        " (--worker-timeout) for one: dask worker ADDRESS --nthreads 1",
        file=sys.stderr,
    )
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except (TimeoutError, asyncio.TimeoutError):
        raise ClusterError(
            f"no worker joined the Dask scheduler at {address} within {timeout_s:g} s (--worker-timeout)"
        ) from None


@contextlib.contextmanager
def dask_cluster(
    workers: int,
    scheduler: str | None,
    timeout_s: float | None = None,
    error: type[Exception] = ClusterError,
    worker_timeout_s: float | None = None,
) -> Iterator[tuple[Any, int]]:
    """``(client, drjit threads per task)``: of the scheduler at ``scheduler``, or of a local cluster
    of ``workers`` processes that ignore Ctrl-C (the run, not each worker, answers it).

    A scheduler must answer as Dask within ``timeout_s`` (default :class:`ClusterLimits`'s, 15 s)
    and have a worker within ``worker_timeout_s`` (default 60 s; it says so while it waits); a
    local cluster is at most :func:`check_workers`'s size. Otherwise ``error`` in one line."""
    import signal

    from dask.distributed import Client, LocalCluster

    limits = _limits()
    timeout_s = limits.connect_timeout_s if timeout_s is None else timeout_s
    worker_timeout_s = limits.worker_timeout_s if worker_timeout_s is None else worker_timeout_s
    cluster = client = None
    try:
        if scheduler:
            _probe(scheduler, timeout_s)
            client, threads = Client(scheduler, timeout=timeout_s), SHARE_CORES
            _wait_for_workers(client, scheduler, worker_timeout_s)
        else:
            check_workers(workers)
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
    except (OSError, TimeoutError, ClusterError, ValueError) as e:
        for c in (client, cluster):
            if c is not None:
                with contextlib.suppress(Exception):
                    c.close()
        if isinstance(e, (ClusterError, ValueError)):
            raise error(str(e)) from None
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

    def __init__(
        self, workers: int = 1, scheduler: str | None = None, timeout_s: float | None = None
    ) -> None:
        if not scheduler:
            check_workers(workers)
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
