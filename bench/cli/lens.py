"""``avubench lens``: ``lens show LENS`` (a prescription, its paraxial figures, a drawing), ``lens list``."""

from __future__ import annotations

import argparse
import math
from typing import Any

from avubench.bench.cli.common import add_json, add_overwrite, print_or_dump

NAME = "lens"


def add_parser(sub: Any) -> None:
    """``lens show LENS [--wavelength-nm W] [--out DIR] [--json]`` and ``lens list``."""
    p = sub.add_parser("lens", help="a lens prescription: its surfaces, paraxial figures and drawing")
    lsub = p.add_subparsers(dest="lens_command", required=True, metavar="ACTION")
    show = lsub.add_parser(
        "show", help="print a lens's prescription and paraxial figures; --out: the drawing"
    )
    show.add_argument(
        "lens", metavar="LENS", help="a lens file (.toml or Zemax .zmx) or a shipped lens's name"
    )
    show.add_argument(
        "--wavelength-nm", type=float, default=None, help="wavelength (default the bench's source, 650 nm)"
    )
    show.add_argument(
        "--out", default=None, metavar="DIR", help="write lens.json, lens.png and lens.html here"
    )
    add_overwrite(show)
    add_json(show)
    lsub.add_parser("list", help="the shipped lenses' names")


def check(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A finite wavelength in the optical range (``--out`` is checked as every command's is)."""
    w = getattr(args, "wavelength_nm", None)
    if w is not None and not (math.isfinite(w) and 100.0 <= w <= 20000.0):
        parser.error(f"--wavelength-nm must be between 100 and 20000; got {w}")


def run(args: argparse.Namespace) -> int:
    """Print the lens's tables (or the shipped names); with ``--out``, save its files."""
    if args.lens_command == "list":
        from avubench.optics.lens.prescription import shipped_lenses

        print("\n".join(shipped_lenses()))
        return 0
    from avubench.bench.config import load_bench
    from avubench.bench.studies.lens_show import lens_report

    w = args.wavelength_nm if args.wavelength_nm is not None else load_bench().source.wavelength_nm
    report = lens_report(args.lens, w)
    if args.out is not None:
        report.save(args.out, args.overwrite)
    print_or_dump(report, args.json)
    return 0
