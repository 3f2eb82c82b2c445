"""``avubench score``: outside algorithms' results files scored against a dataset's truths."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from avubench.bench.cli.common import add_json, print_or_dump

NAME = "score"


def add_parser(sub: Any) -> None:
    """``score DATASET RESULTS.csv… [--out DIR] [--json]``."""
    sc = sub.add_parser(
        "score",
        help="score outside algorithms' results files (stem,x_px,y_px[,sigma_px]) against a dataset",
    )
    sc.add_argument("dataset", metavar="DATASET", help="a dataset folder written by avubench dataset")
    sc.add_argument(
        "results",
        metavar="RESULTS.csv",
        nargs="+",
        help="the results: columns stem, x_px, y_px, optional sigma_px; several are scored side by side,"
        " each named by its file's stem, with their paired comparisons",
    )
    sc.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="write score.json, score_frames.csv, the plots and score.html here (as centroid-eval --dataset)",
    )
    add_json(sc)


def run(args: argparse.Namespace) -> int:
    """Score the results; print the scorecard (the tables centroid-eval --dataset prints)."""
    from avubench.bench.studies.score import score_results

    card = score_results(args.dataset, [Path(r) for r in args.results])
    if args.out is not None:
        card.save(args.out, args.overwrite)
    print_or_dump(card, args.json)
    return 0
