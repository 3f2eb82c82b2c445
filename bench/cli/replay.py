"""``avubench replay``: a stand's launch folder through the pipeline, with the acceptance verdict."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from avubench.bench.cli.common import add_bench_args, add_correct_return_shift, add_method, dump

NAME = "replay"


def add_parser(sub: Any) -> None:
    """``replay DIR [BENCH] --out OUT [--acceptance FILE] [--max-rows N] [--method …] [--simulate]``."""
    rp = sub.add_parser(
        "replay",
        help="a stand's launch folder (launch.csv, frames, bench.toml) through the pipeline: statistics,"
        " acceptance verdict, protocol (exit 1 on fail)",
    )
    rp.add_argument(
        "folder", metavar="DIR", help="the launch folder: launch.csv and the frames (docs/REPLAY.md)"
    )
    add_bench_args(rp)
    add_correct_return_shift(rp)
    rp.add_argument(
        "--out", required=True, metavar="OUT", help="output folder for replay.json, tables, protocol"
    )
    add_method(rp)
    rp.add_argument(
        "--acceptance",
        metavar="FILE",
        default=None,
        help="a TOML file of [acceptance] criteria (the launch folder's own are ignored)",
    )
    rp.add_argument(
        "--max-rows",
        type=int,
        default=100_000,
        metavar="N",
        help="most rows launch.csv may have (default 100000)",
    )
    rp.add_argument(
        "--simulate",
        action="store_true",
        help="also run a campaign of the same protocol on the bench and overlay its distributions",
    )


def run(args: argparse.Namespace) -> int:
    """Replay the folder into ``--out``; exit 1 when it fails its acceptance."""
    import sys

    from avubench.bench.output.progress import progress_bar
    from avubench.bench.output.tables import print_table
    from avubench.bench.output.text import printable
    from avubench.bench.studies.launch_folder import replay_bench
    from avubench.bench.studies.methods import method_of
    from avubench.bench.studies.replay import PAGE_ROWS, run_replay

    rb = replay_bench(args.folder, args.bench, args.overrides, args.acceptance)
    for w in rb.warnings:
        print(f"avubench: warning: {printable(w)}", file=sys.stderr)
    method = method_of(args.method, args.exec_timeout)
    with progress_bar(not args.json, transient=True) as progress:
        result = run_replay(
            rb.bench, args.folder, method, args.simulate, progress, args.max_rows, rb.acceptance_source
        )
    result.save(args.out, args.overwrite)
    if args.json:
        dump(result.to_json())
    else:
        table = result.statistics.table()
        print_table(table.with_title(f"{table.title}, files in {args.out}"))
        print_table(result.means_table(PAGE_ROWS))
        if result.bad_rows:
            print_table(result.bad_rows_summary())
        if result.simulated is not None:
            print_table(result.simulated.statistics.table().with_title("simulated campaign, same protocol"))
        v = result.verdict
        print(f"verdict: {v.verdict.upper()}" + "".join(f"\n  - {r}" for r in v.reasons[:PAGE_ROWS]))
        src = result.acceptance_source
        print(f"acceptance criteria from {src['path']} (SHA-256 {src['sha256']})")
        print(f"protocol: {Path(args.out) / result.outputs['protocol']}; machine: {result.machine}")
    return 0 if result.verdict.passed else 1
