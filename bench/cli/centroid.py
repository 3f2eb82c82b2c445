"""``avubench centroid``: find the spot in an image and centroid it; the measurement's printout,
which ``solve IMAGE`` shares."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from avubench.bench.cli.common import add_json, add_method, dump

NAME = "centroid"


def add_parser(sub: Any) -> None:
    """``centroid IMAGE [--method METHOD] [--json]``."""
    c = sub.add_parser(
        "centroid", help="find the spot in an image (EXR, PNG, 16-bit TIFF, FITS, .npy) and centroid it"
    )
    c.add_argument("image", metavar="IMAGE", help="the frame: EXR, PNG, 16-bit TIFF, FITS or .npy")
    add_method(c)
    add_json(c)


def print_measurement(rep: dict[str, Any]) -> None:
    """The image's measurement as a table: shape, flags, candidates, background, centroid ± σ."""
    from avubench.bench.output.tables import print_kv

    c = rep.get("centroid")
    rows = {
        "image": rep["image"],
        "shape, dtype": f"{rep['shape'][1]}×{rep['shape'][0]}, {rep['dtype']}",
        "flags": ", ".join(rep["flags"]) or "none",
        "notes": ", ".join(rep["notes"]) or "none",
        "candidates": rep["candidates"],
        f"background, {rep['counts_unit']}": rep["background_counts"],
    }
    if c is not None:
        rows |= {
            f"x_px ± σ ({c['method']})": f"{c['x']:.4f} ± {c['sigma_x']:.4f}",
            f"y_px ± σ ({c['method']})": f"{c['y']:.4f} ± {c['sigma_y']:.4f}",
        }
    if "centroid_minus_truth_px" in rep:
        rows["centroid − truth, px"] = rep["centroid_minus_truth_px"]
    print_kv("spot", rows)


def measured(rep: dict[str, Any]) -> int:
    """0 when the image's spot was found and centroided; else one line on stderr and 1."""
    if rep.get("centroid") is not None and math.isfinite(rep["centroid"]["x"]):
        return 0
    flags = ", ".join(rep["flags"]) or "none"
    print(f"avubench: error: {rep['image']}: no spot was measured (flags: {flags})", file=sys.stderr)
    return 1


def run(args: argparse.Namespace) -> int:
    """Centroid the image; exit 1 when no spot was measured."""
    from avubench.bench.studies.image_jobs import centroid_report
    from avubench.bench.studies.methods import method_of

    rep = centroid_report(args.image, method_of(args.method))
    if args.json:
        dump(rep)
    else:
        print_measurement(rep)
    return measured(rep)
