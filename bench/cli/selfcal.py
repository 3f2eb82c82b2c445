"""``avubench selfcal``: α, γ, β_f (and more) from a designed set of attitudes, every frame rendered."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import (
    add_bench_args,
    add_max_memory,
    add_method,
    check_render_memory,
    dump,
    load,
)

NAME = "selfcal"


def add_parser(sub: Any) -> None:
    """``selfcal [BENCH] (--out DIR | --plan-only) [--method …]``."""
    sf = sub.add_parser(
        "selfcal",
        help="self-calibration: α, γ, β_f (and more) from a designed set of attitudes, every frame rendered",
    )
    add_bench_args(sf)
    add_max_memory(sf)
    sf.add_argument("--out", metavar="DIR", help="output folder for selfcal.json, the frames' CSV and report")
    add_method(sf)
    sf.add_argument(
        "--plan-only",
        action="store_true",
        help="print the attitudes' expected σ of each parameter; render nothing",
    )


def run(args: argparse.Namespace) -> int:
    """The plan's expected σ (``--plan-only``), or the self-calibration into ``--out``."""
    from avubench.bench.output.tables import print_table
    from avubench.bench.studies.selfcal import plan_selfcal, run_selfcal

    bench = load(args)
    check_render_memory(args, bench)
    if args.plan_only:
        plan = plan_selfcal(bench)
        if args.json:
            dump(plan.to_json())
        else:
            print_table(plan.table())
        return 0
    if not args.out:
        raise ValueError("selfcal: give --out DIR (or --plan-only)")
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.studies.methods import method_of

    with progress_bar(not args.json, transient=True) as progress:
        result = run_selfcal(bench, method_of(args.method, args.exec_timeout), progress)
    result.save(args.out, args.overwrite)
    if args.json:
        dump(result.to_json())
        return 0
    for t in result.tables():
        print_table(t)
    print(f"selfcal.json, selfcal_frames.csv and selfcal.html in {args.out}; machine: {result.machine}")
    return 0
