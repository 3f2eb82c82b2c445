"""``avubench centroid``: find the spot in an image and centroid it; whether it was measured,
which ``solve IMAGE`` shares."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from avubench.bench.cli.common import add_json, add_method, print_or_dump

NAME = "centroid"


def add_parser(sub: Any) -> None:
    """``centroid IMAGE [--method METHOD] [--json]``."""
    c = sub.add_parser(
        "centroid", help="find the spot in an image (EXR, PNG, 16-bit TIFF, FITS, .npy) and centroid it"
    )
    c.add_argument("image", metavar="IMAGE", help="the frame: EXR, PNG, 16-bit TIFF, FITS or .npy")
    add_method(c)
    add_json(c)


def measured(rep: Any) -> int:
    """0 when the image's spot was found and centroided (an ``ImageReport``); else one line on
    stderr and 1."""
    if rep.measured:
        return 0
    flags = ", ".join(rep.measurement.flags) or "none"
    print(f"avubench: error: {rep.image}: no spot was measured (flags: {flags})", file=sys.stderr)
    return 1


def run(args: argparse.Namespace) -> int:
    """Centroid the image; exit 1 when no spot was measured."""
    from avubench.bench.studies.image_jobs import centroid_report
    from avubench.bench.studies.methods import method_of

    rep = centroid_report(args.image, method_of(args.method, args.exec_timeout))
    print_or_dump(rep, args.json)
    return measured(rep)
