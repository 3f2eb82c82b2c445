"""``avubench method-error``: the paper solver's method error over random nominal geometries."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import add_bench_args, dump, load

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
    from avubench.bench.output.tables import print_rows
    from avubench.bench.studies import analysis

    rep = analysis.method_error_study(load(args), args.draws, args.seed)
    if args.json:
        dump(rep)
        return 0
    cols = ("min", "q25", "median", "q75", "max")
    rows = [(label, *(c[k] for k in cols)) for label, c in rep["cases"].items()]
    print_rows(
        f"paper solver's method error max(|Δα|, |Δγ|), arcsec, over {rep['draws']} nominal geometries"
        f" (seed {rep['seed']}; A ∈ [0°, 90°], h ∈ [−60°, 60°], β ∈ [−180°, 180°];"
        " other angles from the bench)",
        ("offset from design", *cols),
        rows,
    )
    print(f"machine: {machine_description()}")
    return 0
