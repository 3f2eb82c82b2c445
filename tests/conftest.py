"""Shared test set-up: deterministic hypothesis runs, and one Dask cluster for the session."""

from __future__ import annotations

import pytest
from hypothesis import settings

# Property tests draw from a fixed seed so every CI run checks the same cases.
settings.register_profile("avubench", derandomize=True, deadline=None, max_examples=200)
settings.load_profile("avubench")


@pytest.fixture(scope="session")
def dask_scheduler():
    """The address of one local Dask cluster (two worker processes, one thread each) shared by the
    whole test session. The tests of what a dataset holds render on it (``scheduler=``), so each pays
    neither a cluster's start nor a cold worker's (its imports, the LLVM JIT: some 10 s on 2 cores);
    the tests of the local cluster itself (``workers=``: its start, a crash, Ctrl-C) start their own."""
    from avubench.bench.studies.cluster import dask_cluster
    from avubench.scenes.variant import configure_llvm

    configure_llvm()  # before the workers start: they inherit DRJIT_LIBLLVM_PATH
    with dask_cluster(2, None) as (client, _):  # the local cluster `--workers 2` starts
        yield client.scheduler.address
