"""``avubench predict``: the design attitude, the gimbal angles and the predicted spot, with its truth."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import add_bench_args, dump, load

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
    from avubench.bench.output.tables import print_kv
    from avubench.bench.studies import analysis

    rep = analysis.predict(load(args))
    if args.json:
        dump(rep)
        return 0
    print_kv("design autocollimation attitude", rep["design_attitude"])
    print_kv("gimbal angles used", {**rep["gimbal"], **rep["gimbal_offset_from_design_arcsec"]})
    print_kv("paper solver's method error at this state", rep["paper_method_error_arcsec"])
    print_kv("truth record", rep["truth"])
    return 0
