"""Tasks for the dataset tests: a worker that dies once, and a frame that always fails."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from avubench.bench.studies.dataset import FrameSpec, render_task


def crash_once(bench_toml: str, spec: FrameSpec, out_dir: str, threads: int = 0) -> dict[str, Any]:
    """Kill this worker process the first time frame 1 comes up, then render as usual."""
    marker = Path(out_dir) / ".crashed"
    if spec.index == 1 and not marker.exists():
        marker.write_text("")
        os._exit(1)
    return render_task(bench_toml, spec, out_dir, threads)


def always_fail(bench_toml: str, spec: FrameSpec, out_dir: str, threads: int = 0) -> dict[str, Any]:
    """Frame 2 never renders."""
    if spec.index == 2:
        raise RuntimeError("the CCD caught fire")
    return render_task(bench_toml, spec, out_dir, threads)
