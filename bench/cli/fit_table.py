"""``avubench fit-table``: the error-source magnitudes that reproduce a measured σ table."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from avubench.bench.cli.common import add_json, add_set, add_tasks_where, dump

NAME = "fit-table"
COUNTS = {"mc_launches": ("mc_launches", None), "workers": ("workers", 1)}
#: The old spelling of ``--paper-table`` (the paper was called "the seed"); still taken.
OLD_PAPER_TABLE = "--seed-table"


class _PaperTable(argparse.Action):
    """``--paper-table`` (a switch); given as :data:`OLD_PAPER_TABLE`, it says the new name once."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=False, **kwargs)

    def __call__(self, parser: Any, namespace: Any, values: Any, option_string: str | None = None) -> None:
        if option_string == OLD_PAPER_TABLE and not getattr(namespace, self.dest):
            print(f"avubench: {OLD_PAPER_TABLE} is now --paper-table", file=sys.stderr)
        setattr(namespace, self.dest, True)


def add_parser(sub: Any) -> None:
    """``fit-table (TABLE | --paper-table) [BENCH] --out DIR [--sources …] [--mc-launches N] …``."""
    ft = sub.add_parser(
        "fit-table", help="the error-source magnitudes that reproduce a measured σ table (within, between)"
    )
    ft.add_argument("inputs", nargs="*", metavar="TABLE [BENCH]", help="the σ table (TOML), then the bench")
    ft.add_argument(
        "--paper-table",
        OLD_PAPER_TABLE,
        action=_PaperTable,
        help=f"fit the paper's own table (METHOD.md §8); give no TABLE ({OLD_PAPER_TABLE}: its old name)",
    )
    ft.add_argument(
        "--out", required=True, metavar="DIR", help="output folder for fit.json, the benches, fit.html"
    )
    ft.add_argument(
        "--sources", default=None, metavar="KEY,KEY", help="the bench keys to fit (default: all six)"
    )
    ft.add_argument(
        "--mc-launches", type=int, default=0, metavar="N",
        help="refine once by a Monte Carlo campaign of N launches through the whole chain (default 0: none)",
    )  # fmt: skip
    add_tasks_where(ft)
    add_set(ft, "override a bench key (repeatable)")
    add_json(ft, "tables")


def run(args: argparse.Namespace) -> int:
    """Fit the table (or the paper's) into ``--out``; print each instrument's fit."""
    if args.paper_table and len(args.inputs) > 1:
        raise ValueError("fit-table: with --paper-table, give at most one BENCH")
    if not args.paper_table and not 1 <= len(args.inputs) <= 2:
        raise ValueError("fit-table: give TABLE [BENCH], or --paper-table [BENCH]")
    if args.mc_launches == 1 or args.mc_launches < 0:  # σ between launches needs two
        raise ValueError(f"--mc-launches must be 0 (no refinement) or at least 2; got {args.mc_launches}")
    from avubench.bench.config import load_bench
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.output.tables import print_table
    from avubench.bench.studies.fit_table import DEFAULT_SOURCES, PAPER_TABLE_FILE, run_fit_table

    table = PAPER_TABLE_FILE if args.paper_table else Path(args.inputs[0])
    rest = args.inputs if args.paper_table else args.inputs[1:]
    bench = load_bench(rest[0] if rest else None, args.overrides)
    keys = tuple(k.strip() for k in args.sources.split(",")) if args.sources else DEFAULT_SOURCES
    with progress_bar(not args.json, transient=True) as progress:
        result = run_fit_table(bench, table, keys, args.mc_launches, progress, args.workers, args.scheduler)
    result.save(args.out, args.overwrite)
    if args.json:
        dump(result.to_json())
        return 0
    for t in result.tables():
        print_table(t)
    print(f"fit.json, bench_<name>.toml and fit.html in {args.out}; machine: {result.machine}")
    return 0
