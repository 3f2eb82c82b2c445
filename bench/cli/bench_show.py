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
    bench_sub.add_parser("list", help="the shipped benches, which a BENCH argument may name")


def run(args: argparse.Namespace) -> int:
    """Print the bench: every key with its value, where it came from, unit, allowed range and meaning
    (or ``--json``, ``--toml``); ``bench list``: the shipped benches' names and what each is."""
    if args.bench_command == "list":
        from avubench.bench.config import DEFAULT_BENCH, shipped_benches

        benches = {"default": DEFAULT_BENCH, **shipped_benches()}
        width = max(20, *(len(name) for name in benches))
        for name, path in benches.items():
            first = next((line[1:].strip() for line in path.read_text(encoding="utf-8").splitlines()
                          if line.startswith("#")), "")  # fmt: skip
            print(f"{name:{width}s} {first}")
        return 0
    bench = load(args)
    if args.toml:
        sys.stdout.write(bench.to_toml())
        return 0
    if args.json:
        dump(bench.resolved_dict())
        return 0
    from avubench.bench.config import bench_table
    from avubench.bench.output.tables import print_table

    print_table(bench_table(bench))
    return 0
