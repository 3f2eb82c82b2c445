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

Before and after (issue 27): ``--old REV`` (default :data:`OLD_REV`, the tree the issue measured,
before its work began) is unpacked with ``git archive`` into a temporary folder, laid out as the
``avubench`` package (symlinks to its four layers), and the same ``avubench dataset --frames N
--workers 1`` runs in it and in this tree, alternating, each pinned to one core
(``os.sched_setaffinity``; the worker process inherits it): frames per second per core, the split of
a frame's time from each manifest, and how many frames' files have the same SHA-256 in both. The
two trees share this interpreter and its installed libraries. ``--old none`` leaves it out.
"""

from __future__ import annotations

import argparse
import io
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.bench.studies.dataset import plan_frames, run_dataset
from avubench.bench.studies.dataset_reader import load_dataset

REPO = Path(__file__).resolve().parents[1]
#: The parent of the first commit of issue 27's work: the tree whose timings the issue quotes.
OLD_REV = "254c3a7"
#: The package's four layers and its own folder, as pyproject's package-dir maps them.
LAYERS = {"optics": "optics", "scenes": "scenes", "pipeline": "pipeline", "bench": "bench"}
#: Runs the CLI of the tree on sys.path[0] (the tree's package before the installed one).
CLI = (
    "import sys; sys.path.insert(0, sys.argv[1]); from avubench.bench.cli import main;"
    " raise SystemExit(main(sys.argv[2:]))"
)


def tree_site(rev: str | None, into: Path) -> Path:
    """A folder holding ``avubench`` as the tree of ``rev`` lays it out (this tree for None): the
    package folder's files and its four layers, symlinked. Put first on ``sys.path``, it is imported
    instead of the installed package."""
    src = REPO
    if rev is not None:
        src = into / f"tree-{rev}"
        src.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", rev], check=True, capture_output=True
        ).stdout
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(src, filter="data")
    site = into / f"site-{rev or 'this'}"
    pkg = site / "avubench"
    pkg.mkdir(parents=True)
    for f in (src / "package").iterdir():
        (pkg / f.name).symlink_to(f)
    for name, folder in LAYERS.items():
        (pkg / name).symlink_to(src / folder)
    return site


def one_core() -> None:
    """Pins the calling process (and what it starts) to the first core it may use."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def cli_dataset(site: Path, frames: int, out: Path) -> float:
    """Seconds for ``avubench dataset --frames N --workers 1 --out OUT`` of the tree in ``site``, on
    one core."""
    argv = ["dataset", "--frames", str(frames), "--workers", "1", "--out", str(out), "--json"]
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", CLI, str(site), *argv], check=True, stdout=subprocess.DEVNULL,
                   preexec_fn=one_core)  # fmt: skip
    return time.perf_counter() - t0


def same_files(before: list[dict], after: list[dict]) -> dict[str, int]:
    """For each file both manifests hash (``<file>_sha256``), the frames (by index) whose file has
    the same SHA-256 in both."""
    old = {r["index"]: r for r in before}
    keys = sorted(k for k in after[0] if k.endswith("_sha256") and k in old[after[0]["index"]])
    return {
        k.removesuffix("_sha256"): sum(1 for r in after if old.get(r["index"], {}).get(k) == r[k])
        for k in keys
    }


def before_after(rev: str, frames: int, tmp: Path) -> None:
    """Prints the old tree beside this one (module docstring)."""
    sites = {"before": tree_site(rev, tmp), "after": tree_site(None, tmp)}
    seconds: dict[str, list[float]] = {k: [] for k in sites}
    rows: dict[str, list[dict]] = {}
    for rep in range(2):  # alternating: before, after, before, after
        for name, site in sites.items():
            out = tmp / f"{name}-{rep}"
            seconds[name].append(cli_dataset(site, frames, out))
            rows[name] = load_dataset(out).rows
    print(f"\nbefore ({rev}) and after, one core each, `avubench dataset --frames {frames} --workers 1`,"
          " best of two alternating runs (the cluster's start included)")  # fmt: skip
    print("     tree  frames/s/core  scene s  trace s  sensor s  write s  task s")
    fps = {}
    for name in sites:
        fps[name] = frames / min(seconds[name])
        st = {k: float(np.median([r[f"time_{k}"] for r in rows[name]])) for k in STAGES}
        cols = f"{st['scene_s']:>8.3f} {st['trace_s']:>8.3f} {st['sensor_s']:>9.3f} {st['write_s']:>8.3f}"
        print(f"{name:>9} {fps[name]:>14.2f} {cols} {st['task_s']:>7.3f}")
    print(f"after / before: {fps['after'] / fps['before']:.2f}× the frames per second per core (target ≥ 3×)")
    same = same_files(rows["before"], rows["after"])
    print(f"frames whose file has the same SHA-256 in both trees, of {len(rows['after'])}: "
          + ", ".join(f"{k} {n}" for k, n in same.items()))  # fmt: skip


STAGES = ("scene_s", "trace_s", "sensor_s", "write_s", "task_s")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=16)
    ap.add_argument(
        "--old",
        default=OLD_REV,
        help=f"the tree before, a git revision (default {OLD_REV}); none: leave it out",
    )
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
            stages[workers, threads] = {k: float(np.median([r[f"time_{k}"] for r in rows])) for k in STAGES}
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
    if args.old != "none":
        with tempfile.TemporaryDirectory() as tmp:
            before_after(args.old, len(specs), Path(tmp))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
