"""``avubench bench show``: the resolved bench as a table, JSON or a TOML file."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from avubench.bench.cli.common import add_bench_args, dump, load

NAME = "bench"
#: Reads the bench file only: no thread pools to pin, nothing to compute.
COMPUTES = False


def add_parser(sub: Any) -> None:
    """``bench show [BENCH] [--set …] [--json | --toml]``."""
    bench = sub.add_parser("bench", help="inspect a bench file")
    bench_sub = bench.add_subparsers(dest="bench_command", required=True, metavar="ACTION")
    show = bench_sub.add_parser("show", help="print the resolved bench")
    add_bench_args(show)
    show.add_argument("--toml", action="store_true", help="print the resolved bench as a TOML file")


def run(args: argparse.Namespace) -> int:
    """Print the bench: every key with its value, unit and meaning (or ``--json``, ``--toml``)."""
    bench = load(args)
    if args.toml:
        sys.stdout.write(bench.to_toml())
        return 0
    if args.json:
        dump(bench.to_dict())
        return 0
    from avubench.bench.output.tables import print_rows

    specs = bench.specs()
    rows = [
        (f"{name}.{key}", value, specs[name][key].unit, specs[name][key].doc)
        for name, table in bench.to_dict().items()
        for key, value in table.items()
    ]
    print_rows(f"bench: {bench.origin}", ("key", "value", "unit", "meaning"), rows)
    return 0
