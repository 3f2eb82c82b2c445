"""``avubench dataset``: a synthetic dataset rendered on Dask (frames, truth, a Parquet manifest)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from avubench.bench.cli.common import (
    add_bench_args,
    add_max_memory,
    add_tasks_where,
    check_render_memory,
    dump,
    load,
)
from avubench.bench.output.frame_files import DEFAULT_FILES, FILE_KEYS, check_files
from avubench.bench.output.frame_store import DEFAULT_STORE_FILES, STORE_KEYS, check_store_files
from avubench.bench.samplings import SAMPLINGS

NAME = "dataset"
COUNTS = {"frames": ("frames", 1), "workers": ("workers", 1)}


def add_parser(sub: Any) -> None:
    """``dataset [BENCH] --out DIR (--frames N | --suite NAME) …``."""
    ds = sub.add_parser(
        "dataset", help="render a synthetic dataset on Dask: frames, truth, a Parquet manifest"
    )
    add_bench_args(ds, with_json=True)
    add_max_memory(ds)
    ds.add_argument(
        "--frames",
        type=int,
        default=None,
        help="spot positions (per sweep combination); with --suite, the first N frames of its plan",
    )
    ds.add_argument(
        "--suite",
        default=None,
        metavar="NAME",
        help="a named, versioned benchmark suite (nominal, low-snr, defocus-sweep, ghost-and-hot-pixels,"
        " field-edge, saturation): its bench, frames and sampling; only --seed varies it, and --frames N"
        " renders the first N frames of its plan",
    )
    ds.add_argument("--out", required=True, metavar="DIR", help="the dataset's folder (created if needed)")
    ds.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the plan and of every frame (default 1; not with --sampling campaign: campaign.seed)",
    )
    add_tasks_where(ds, default=2, help="local worker processes (default 2)")
    ds.add_argument(
        "--sampling",
        choices=SAMPLINGS,
        default=None,
        help="spots over the field, or the frames of the paper's launches ([campaign])",
    )
    ds.add_argument(
        "--dark-frames",
        action="store_true",
        help="place spots over the whole field, also where the returned beam misses the pupil (dark frames)",
    )
    ds.add_argument(
        "--overwrite",
        action="store_true",
        help="the folder holds another plan (or another kind of result): remove its frames, render this anew",
    )
    ds.add_argument(
        "--files",
        default=None,
        metavar="KEY,…",
        help=f"the files of each frame, comma-separated, of {', '.join(FILE_KEYS)} (record_json always"
        f" among them; default {','.join(DEFAULT_FILES)}); with --store zarr the store's arrays, of"
        f" {', '.join(STORE_KEYS)} (default {','.join(DEFAULT_STORE_FILES)}); the manifest has columns"
        " for those written",
    )
    ds.add_argument(
        "--store",
        choices=("folder", "zarr"),
        default="folder",
        help="where the frames go: files in the folder (default), or one Zarr array [frame, row, col]"
        " in DIR/frames.zarr, a chunk a frame, the truth in the manifest",
    )
    ds.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="KEY=START:STOP:N",
        help="sweep a bench key (repeatable)",
    )


def run(args: argparse.Namespace) -> int:
    """Plan the frames (a suite's, or ``--frames`` over the field), render them, print the summary."""
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.output.tables import print_kv
    from avubench.bench.studies.dataset import disk_estimate_bytes, plan_frames, run_dataset

    if args.store == "zarr":
        files = DEFAULT_STORE_FILES if args.files is None else check_store_files(args.files)
    else:
        files = DEFAULT_FILES if args.files is None else check_files(args.files)
    bench = load(args)
    check_render_memory(args, bench)
    suite = None
    if args.suite is not None:
        from avubench.bench.studies.suites import suite_plan

        plan_flags = (
            ("a bench file", args.bench), ("--set", args.overrides), ("--sampling", args.sampling),
            ("--sweep", args.sweep), ("--dark-frames", args.dark_frames),
        )  # fmt: skip
        mixed = [flag for flag, given in plan_flags if given]
        if mixed:
            raise ValueError(f"--suite fixes the bench and the plan; drop {', '.join(mixed)}")
        seed = 1 if args.seed is None else args.seed
        _, bench, specs, suite = suite_plan(args.suite, seed, args.frames)
    elif args.frames is None:
        raise ValueError("dataset needs --frames N, or a benchmark --suite NAME")
    else:
        sampling = args.sampling or "grid"
        specs = plan_frames(bench, args.frames, sampling, args.seed, args.sweep, args.dark_frames)
    if len(specs) >= 1000:  # a long run: say what it will take before it starts
        gb = disk_estimate_bytes(bench, len(specs), files, args.store) / 1e9
        print(
            f"avubench: {len(specs):,} frames into {args.out}: at most {gb:.1f} GB on disk;"
            " the time left shows as the frames finish",
            file=sys.stderr,
        )
    with progress_bar(not args.json) as progress:
        summary = run_dataset(
            bench,
            args.out,
            specs,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=progress,
            overwrite=args.overwrite,
            suite=suite,
            files=files,
            store=args.store,
        )
    if args.json:
        dump(summary.to_json())
        return 0
    print_kv(f"dataset in {summary.out_dir}", {k: v for k, v in summary.to_json().items() if k != "out_dir"})
    return 0
