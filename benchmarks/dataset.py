"""Dataset speed: frames per second on 1 and on 2 local Dask workers, and where the time goes.

Run: ``.venv/bin/python benchmarks/dataset.py [--frames N]``

The same plan (N frames of the default bench, 1024² CCD, a grid of spots over the field) is
rendered three times in one run, into fresh folders: 1 worker process with one LLVM thread,
2 workers with one each (the scaling with workers), and 1 worker with every core (what
``--workers 1`` does); the cluster's start is counted. The stage costs are the medians over
the frames of the times each task measured: scene build, trace (render and diffraction),
sensor models, file writing. The same plan is also rendered into a Zarr store (``store="zarr"``,
the DN frames as one array) beside a folder of the default files, on one worker: their frames per
second and bytes on disk. It also times planning 10⁵ frames of each sampling (the target
is under a second). Each worker
process renders whole frames, one at a time, with the threads given for drjit's LLVM thread
pool (``dr.set_thread_count``; by default the cores shared out, ``cores // workers``) and one
BLAS thread.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.bench.studies.dataset import plan_frames, run_dataset
from avubench.bench.studies.dataset_reader import load_dataset


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=16)
    args = ap.parse_args()
    bench = load_bench()
    specs = plan_frames(bench, args.frames, "grid", seed=1)
    print(f"machine: {machine_description()}")
    print(f"plan: {len(specs)} frames, default bench ({bench.camera.width_px}² CCD, spp {bench.render.spp})")
    for sampling in ("grid", "random", "lhs"):
        t0 = time.perf_counter()
        plan_frames(bench, 100_000, sampling, seed=1)
        print(f"planning 100000 frames, {sampling}: {time.perf_counter() - t0:.2f} s")
    cores = os.cpu_count() or 1
    # (workers, drjit threads a worker): per-core scaling, and the default one worker with both cores.
    configs = ((1, 1), (2, 1), (1, cores))
    fps, stages, sizes = {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        # The store beside the folder: the same plan on one worker with one LLVM thread, the
        # default files against the Zarr store's DN array, frames per second and bytes on disk.
        for store in ("folder", "zarr"):
            out = Path(tmp) / f"store-{store}"
            t0 = time.perf_counter()
            run_dataset(bench, out, specs, workers=1, llvm_threads=1, store=store)
            fps[store] = len(specs) / (time.perf_counter() - t0)
            sizes[store] = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
        for workers, threads in configs:
            out = Path(tmp) / f"w{workers}t{threads}"
            t0 = time.perf_counter()
            run_dataset(bench, out, specs, workers=workers, llvm_threads=threads)
            fps[workers, threads] = len(specs) / (time.perf_counter() - t0)
            rows = load_dataset(out).rows
            stages[workers, threads] = {
                k: float(np.median([r[f"time_{k}"] for r in rows]))
                for k in ("scene_s", "trace_s", "sensor_s", "write_s", "task_s")
            }
    print()
    head = ("workers", "threads", "frames/s", "scene s", "trace s", "sensor s", "write s", "task s")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (8, 8, 9, 8, 8, 9, 8, 7), strict=True)))
    for w, t in configs:
        st = stages[w, t]
        print(
            f"{w:>8} {t:>8} {fps[w, t]:>9.2f} {st['scene_s']:>8.3f} {st['trace_s']:>8.3f}"
            f" {st['sensor_s']:>9.3f} {st['write_s']:>8.3f} {st['task_s']:>7.3f}"
        )
    print(
        f"\nwork split: one frame a task, one task at a time a worker process, one BLAS thread a worker;"
        f" drjit's LLVM pool as the threads column says ({cores} cores)"
    )
    print("\nstore (1 worker, 1 LLVM thread)   frames/s   MB a frame (all the set's files)")
    for store in ("folder", "zarr"):
        print(f"{store:>31} {fps[store]:>10.2f} {sizes[store] / len(specs) / 1e6:>12.3f}")
    print(f"zarr / folder: {fps['zarr'] / fps['folder']:.2f}× the frames per second, "
          f"{sizes['zarr'] / sizes['folder']:.2f}× the bytes")  # fmt: skip
    scaling = fps[2, 1] / fps[1, 1]
    print(f"scaling, 2 workers / 1 worker at one LLVM thread each: {scaling:.2f}× (target ≥ 1.8×)")
    print(f"2 workers (one thread each) / 1 worker with {cores} threads: {fps[2, 1] / fps[1, cores]:.2f}×")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
