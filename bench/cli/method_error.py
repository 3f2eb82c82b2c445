"""``avubench method-error``: the paper solver's method error over random nominal geometries."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import add_bench_args, dump, load, print_tables

NAME = "method-error"
COUNTS = {"draws": ("method_error_draws", 1)}


def add_parser(sub: Any) -> None:
    """``method-error [BENCH] [--draws N] [--seed S] [--json]``."""
    me = sub.add_parser(
        "method-error", help="the paper solver's method error over random nominal geometries (METHOD.md §6)"
    )
    add_bench_args(me)
    me.add_argument(
        "--draws", type=int, default=200, help="number of random nominal geometries (default 200)"
    )
    me.add_argument("--seed", type=int, default=20261213, help="seed of the draws")


def run(args: argparse.Namespace) -> int:
    """The study's quantiles per offset from the design attitude, and the machine."""
    from avubench.bench.output.machine import machine_description
    from avubench.bench.studies import analysis

    rep = analysis.method_error_study(load(args), args.draws, args.seed)
    if args.json:
        dump(rep.to_json())
        return 0
    print_tables(rep)
    print(f"machine: {machine_description()}")
    return 0
