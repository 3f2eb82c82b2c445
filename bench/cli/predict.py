"""``avubench predict``: the design attitude, the gimbal angles and the predicted spot, with its truth."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import add_bench_args, load, print_or_dump

NAME = "predict"


def add_parser(sub: Any) -> None:
    """``predict [BENCH] [--set …] [--json]``."""
    p = sub.add_parser(
        "predict",
        help="design attitude, gimbal angles and the predicted spot with its truth record",
    )
    add_bench_args(p)


def run(args: argparse.Namespace) -> int:
    """Print :func:`avubench.bench.studies.analysis.predict` of the bench."""
    from avubench.bench.studies import analysis

    print_or_dump(analysis.predict(load(args)), args.json)
    return 0
