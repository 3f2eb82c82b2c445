"""``avubench campaign``: simulated launches of the paper's protocol; its printout, which ``demo``
shares."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.budget import print_budget
from avubench.bench.cli.common import (
    add_bench_args,
    add_correct_return_shift,
    add_max_memory,
    add_method,
    add_tasks_where,
    check_render_memory,
    dump,
    load,
)

NAME = "campaign"
COUNTS = {"launches": ("launches", 1), "workers": ("workers", 1)}


def add_parser(sub: Any) -> None:
    """``campaign [BENCH] --launches N --out DIR …``."""
    cp = sub.add_parser(
        "campaign", help="simulated launches of the paper's protocol: σ within and between launches, bias"
    )
    add_bench_args(cp)
    add_correct_return_shift(cp)
    add_max_memory(cp)
    cp.add_argument("--launches", type=int, required=True, help="number of launches")
    cp.add_argument("--out", required=True, metavar="DIR", help="output folder for the tables")
    add_method(cp)
    cp.add_argument(
        "--no-budget", action="store_true", help="skip the error budget (one short run per error source)"
    )
    cp.add_argument(
        "--save-frames",
        action="store_true",
        help="also write the DN frames, launch.csv and the stand's bench.toml (a folder replay reads)",
    )
    add_tasks_where(cp)


def print_campaign(result: Any, out_dir: Any) -> None:
    """The campaign's statistics (titled with the folder of its tables), then its budget if run."""
    from avubench.bench.output.tables import print_table

    table = result.statistics.table()
    print_table(table.with_title(f"{table.title}, tables in {out_dir}"))
    if result.budget is not None:
        print_budget(result.budget)


def run(args: argparse.Namespace) -> int:
    """Run the campaign into ``--out``; print its tables and the machine."""
    from avubench.bench.output.folders import ResultFolder
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.studies.campaign import run_campaign
    from avubench.bench.studies.methods import method_of

    bench = load(args)
    check_render_memory(args, bench)
    with progress_bar(not args.json) as progress, ResultFolder(args.out, NAME, args.overwrite) as folder:
        method = method_of(args.method, args.exec_timeout)
        result = run_campaign(
            bench, args.launches, method, not args.no_budget, progress,
            frames_dir=folder.stage if args.save_frames else None,  # frames too go in whole, or not at all
            workers=args.workers, scheduler=args.scheduler,
        )  # fmt: skip
        result.save(folder)
    if args.json:
        dump(result.to_json())
        return 0
    print_campaign(result, args.out)
    print(f"machine: {result.machine}")
    return 0
