"""``avubench compare``: autocollimation against the star-simulator stand, same ПО and sensor."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import add_bench_args, add_max_memory, check_render_memory, dump, load

NAME = "compare"
COUNTS = {
    "launches": ("launches", 1),
    "draws": ("compare_draws", 1),
    "instruments": ("instruments", 1),
}


def add_parser(sub: Any) -> None:
    """``compare [BENCH] --out DIR [--launches N] [--draws N] [--instruments N]``."""
    cm = sub.add_parser(
        "compare", help="autocollimation against the legacy star-simulator stand, same ПО and sensor"
    )
    add_bench_args(cm)
    add_max_memory(cm)
    cm.add_argument("--out", required=True, metavar="DIR", help="output folder for the tables and report")
    cm.add_argument("--launches", type=int, default=3, help="autocollimation launches (default 3)")
    cm.add_argument("--draws", type=int, default=None, help="stand draws (default legacy.draws)")
    cm.add_argument("--instruments", type=int, default=1,
                    help="autocollimation instruments, each with its fixed errors (default 1)")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Run both methods into ``--out``; print the comparison's table and the machine."""
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.output.tables import print_table
    from avubench.bench.studies.compare import run_compare

    bench = load(args)
    check_render_memory(args, bench)
    with progress_bar(not args.json, transient=True) as progress:
        result = run_compare(
            bench, args.launches, args.draws, progress=progress, instruments=args.instruments
        )
    result.save(args.out, args.overwrite)
    if args.json:
        dump(result.to_json())
        return 0
    table = result.table()
    print_table(table.with_title(f"{table.title}, files in {args.out}"))
    print(f"machine: {result.machine}")
    return 0
