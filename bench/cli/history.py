"""``avubench history``: α, γ of many replays of one instrument over time, with control limits."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import add_json, dump

NAME = "history"


def add_parser(sub: Any) -> None:
    """``history DIR… --out OUT [--json]``."""
    hi = sub.add_parser(
        "history",
        help="α, γ of many replays of one instrument over time, with control limits (exit 1 on drift)",
    )
    hi.add_argument("replays", nargs="+", metavar="DIR", help="replay output folders (each with replay.json)")
    hi.add_argument("--out", required=True, metavar="OUT", help="output folder for history.json and the plot")
    add_json(hi)


def run(args: argparse.Namespace) -> int:
    """The history into ``--out``; exit 1 when it shows drift."""
    from avubench.bench.output.tables import print_table
    from avubench.bench.studies.history import run_history

    hist = run_history(args.replays)
    hist.save(args.out, args.overwrite)
    if args.json:
        dump(hist.to_json())
    else:
        print_table(hist.table())
        print(f"drift: {'FLAGGED' if hist.drift else 'none'}; plot and history.json in {args.out}")
    return 1 if hist.drift else 0
