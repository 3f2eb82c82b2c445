"""``avubench field-map``: the bench objective's distortion and light shifts over the CCD."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import add_bench_args, dump, load, print_tables

NAME = "field-map"


def add_parser(sub: Any) -> None:
    """``field-map [BENCH] --out DIR [--grid N] [--json]``."""
    p = sub.add_parser(
        "field-map",
        help="the objective's shift of the light from the chief ray and the paraxial image over the CCD",
    )
    add_bench_args(p)
    p.add_argument("--out", required=True, metavar="DIR", help="write field_map.json, .png and .html here")
    p.add_argument("--grid", type=int, default=5, metavar="N", help="N × N field points (default 5)")


def check(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A grid of 1 to 41 points a side."""
    if not 1 <= args.grid <= 41:
        parser.error(f"--grid must be between 1 and 41; got {args.grid}")


def run(args: argparse.Namespace) -> int:
    """Trace the map, save its files, print its table (or its JSON)."""
    from avubench.bench.studies.field_map import field_map_report

    report = field_map_report(load(args), n=args.grid)
    report.save(args.out, args.overwrite)
    if args.json:
        dump(report.to_json())
        return 0
    print_tables(report)
    return 0
