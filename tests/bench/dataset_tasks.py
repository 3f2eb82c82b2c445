"""Tasks for the dataset tests: a worker that dies once, and a frame that always fails."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from avubench.bench.studies.dataset import FrameSpec, render_task


def crash_once(bench_toml: str, spec: FrameSpec, out_dir: str, threads: int = 0, **kw: Any) -> dict[str, Any]:
    """Kill this worker process the first time frame 1 comes up, then render as usual."""
    marker = Path(out_dir) / ".crashed"
    if spec.index == 1 and not marker.exists():
        marker.write_text("")
        os._exit(1)
    return render_task(bench_toml, spec, out_dir, threads, **kw)


def always_fail(
    bench_toml: str, spec: FrameSpec, out_dir: str, threads: int = 0, **kw: Any
) -> dict[str, Any]:
    """Frame 2 never renders."""
    if spec.index == 2:
        raise RuntimeError("the CCD caught fire")
    return render_task(bench_toml, spec, out_dir, threads, **kw)


def worker_state(k: int) -> tuple[int, int, int, str]:
    """``(k, k², this process's BLAS threads, its pid)``: what a task of :class:`Tasks` saw."""
    from threadpoolctl import threadpool_info

    blas = max((p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"), default=1)
    return k, k * k, blas, str(os.getpid())


def drjit_threads(k: int) -> tuple[int, int]:
    """``(k, drjit's thread count)`` in the worker that ran the task (after :func:`worker_setup`)."""
    import drjit as dr

    return k, dr.thread_count()
