"""Threads per process: BLAS and OpenMP pools pinned once, so per-frame fits never oversubscribe.

The pipeline's ``mle`` (Newton's method in NumPy) and ``gauss`` (scipy's least squares) centroids
fit small models whose BLAS calls are far too small to gain from threads; with OpenBLAS's
default of one thread per core in each of several busy processes (the CLI beside Dask workers,
two workers on two cores) the fits ran 20× slower under load. :func:`pin_threads` limits every
BLAS and OpenMP pool of the process to ``n`` threads (threadpoolctl) for the rest of its life;
the CLI calls it at start and each Dask task in its worker. drjit's own thread pool (the
render) is set apart, per worker.
"""

from __future__ import annotations

from typing import Any

__all__ = ["pin_threads"]

_pinned: dict[int, Any] = {}


#: The environment variables that size the pools of libraries loaded later (and of child processes).
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def pin_threads(n: int = 1) -> None:
    """Limit this process's BLAS and OpenMP thread pools to ``n`` threads (once; later calls no-ops).

    The pools already loaded are limited by threadpoolctl; those loaded later (scipy's own
    OpenBLAS, a Dask worker's) read the environment variables set here. A user who set one of
    :data:`THREAD_VARIABLES` has chosen: nothing is changed then.
    """
    import os

    if _pinned or any(v in os.environ for v in THREAD_VARIABLES):
        return
    from threadpoolctl import threadpool_limits

    for v in THREAD_VARIABLES:
        os.environ[v] = str(n)
    _pinned[n] = threadpool_limits(limits=n)  # kept: the limits hold while the object lives
