"""``avubench budget``: the error budget, each source alone and all together; its printout, which
``campaign`` shares."""

from __future__ import annotations

import argparse
from typing import Any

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

NAME = "budget"
COUNTS = {"workers": ("workers", 1)}


def add_parser(sub: Any) -> None:
    """``budget [BENCH] --out DIR [--method …] [--workers K | --scheduler ADDRESS]``."""
    bu = sub.add_parser(
        "budget",
        help="error budget: each error source alone and all together by Monte Carlo; autodiff sensitivities",
    )
    add_bench_args(bu)
    add_correct_return_shift(bu)
    add_max_memory(bu)
    bu.add_argument("--out", required=True, metavar="DIR", help="output folder for the tables and report")
    add_method(bu)
    add_tasks_where(bu)


def print_budget(budget: Any) -> None:
    """The budget's table and its sensitivities' table."""
    from avubench.bench.output.tables import print_table

    print_table(budget.table())
    print_table(budget.sensitivities.table())


def run(args: argparse.Namespace) -> int:
    """Run the budget into ``--out``; print its tables."""
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.studies.budget import run_budget
    from avubench.bench.studies.methods import method_of

    bench = load(args)
    check_render_memory(args, bench)
    with progress_bar(not args.json, transient=True) as progress:
        budget = run_budget(
            bench, method_of(args.method, args.exec_timeout), progress, args.workers, args.scheduler
        )
    budget.save(args.out, args.overwrite)
    if args.json:
        dump(budget.to_json())
        return 0
    print_budget(budget)
    print(f"tables and report in {args.out}; machine: {budget.machine}")
    return 0
