"""``avubench centroid-eval``: bias and RMS of centroid methods beside the Cramér–Rao bound."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import (
    PLUGIN_FORMS,
    add_bench_args,
    add_exec_timeout,
    dump,
    load,
    print_or_dump,
)
from avubench.pipeline.method_names import METHOD_NAMES

NAME = "centroid-eval"
COUNTS = {"trials": ("trials", 1), "phases": ("phases", 1)}


def add_parser(sub: Any) -> None:
    """``centroid-eval [BENCH] --out DIR [--trials N] [--sigmas …] [--signals …] [--phases N]
    [--methods …] [--dataset DIR]``."""
    ev = sub.add_parser(
        "centroid-eval", help="bias (S-curve) and RMS of every centroid method beside the Cramér–Rao bound"
    )
    add_bench_args(ev)
    ev.add_argument("--out", required=True, metavar="DIR", help="output folder for the CSV and plots")
    add_exec_timeout(ev)
    ev.add_argument("--trials", type=int, default=50, help="noisy frames per point (default 50)")
    ev.add_argument(
        "--sigmas",
        type=float,
        nargs="+",
        default=[0.5, 0.7, 1.0, 1.5],
        metavar="PX",
        help="spot widths σ, px",
    )
    ev.add_argument(
        "--signals", type=float, nargs="+", default=[1e3, 1e4, 1e5], metavar="E", help="spot signals, e⁻"
    )
    ev.add_argument("--phases", type=int, default=6, help="sub-pixel phases from 0 to 0.5 px (default 6)")
    ev.add_argument(
        "--methods",
        nargs="+",
        default=list(METHOD_NAMES),
        metavar="METHOD",
        help=f"centroid methods, each {', '.join(METHOD_NAMES)} or {PLUGIN_FORMS} (default: all the"
        " built-in ones)",
    )
    ev.add_argument(
        "--dataset",
        metavar="DIR",
        help="score the methods on the DN frames of a dataset instead of a sweep: the scorecard of"
        " avubench score (score.json, score_frames.csv, plots, score.html)",
    )
    ev.add_argument(
        "--flat-field",
        choices=("none", "sensor"),
        help="with --dataset: divide the spot's signal by each pixel's gain before the built-in"
        " centroids (sensor: the frames' sensor's PRNU pattern, their master flat; default: the"
        " dataset bench's pipeline.flat_field)",
    )


def out_kind(args: argparse.Namespace) -> str:
    """The kind of result ``--out`` holds: a scorecard (``score``'s) with ``--dataset``, else a sweep."""
    return "score" if args.dataset else "centroid-eval"


def run(args: argparse.Namespace) -> int:
    """Evaluate the methods on a sweep (or a dataset's frames) into ``--out``; print the table."""
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.output.tables import print_table
    from avubench.bench.studies.centroid_eval import run_dataset_evaluation, run_sweep_evaluation
    from avubench.bench.studies.methods import method_of

    bench = load(args)
    methods = [
        method_of(m, args.exec_timeout) for m in args.methods
    ]  # each named method must exist, before any work
    with progress_bar(not args.json, transient=True) as progress:
        if args.dataset:
            card = run_dataset_evaluation(args.dataset, methods, progress, flat_field=args.flat_field)
            card.save(args.out, args.overwrite)
            print_or_dump(card, args.json)  # what avubench score prints
            return 0
        result = run_sweep_evaluation(
            bench, args.sigmas, args.signals, args.phases, args.trials, methods, progress
        )
    result.save(args.out, args.overwrite)
    if args.json:
        dump(result.to_json())
        return 0
    table = result.table()
    print_table(table.with_title(f"{table.title} into {args.out}"))
    print(f"machine: {result.machine}")
    return 0
