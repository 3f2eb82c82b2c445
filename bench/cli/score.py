"""``avubench score``: an outside algorithm's results file scored against a dataset's truth."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from avubench.bench.cli.common import add_json, dump

NAME = "score"


def add_parser(sub: Any) -> None:
    """``score DATASET RESULTS.csv [--out DIR] [--json]``."""
    sc = sub.add_parser(
        "score",
        help="score an outside algorithm's results file (stem,x_px,y_px[,sigma_px]) against a dataset",
    )
    sc.add_argument("dataset", metavar="DATASET", help="a dataset folder written by avubench dataset")
    sc.add_argument(
        "results", metavar="RESULTS.csv", help="the results: columns stem, x_px, y_px, optional sigma_px"
    )
    sc.add_argument("--out", default=None, metavar="DIR", help="write score.json and score_frames.csv here")
    add_json(sc)


def run(args: argparse.Namespace) -> int:
    """Score the results; print the scorecard."""
    from avubench.bench.output.tables import print_table
    from avubench.bench.studies.score import score_results

    card = score_results(args.dataset, Path(args.results))
    if args.out is not None:
        card.save(args.out, args.overwrite)
    if args.json:
        dump(card.to_json())
    else:
        print_table(card.table())
    return 0
