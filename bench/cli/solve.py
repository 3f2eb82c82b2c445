"""``avubench solve``: φ_PZS, ψ_PZS, α and γ from an image or from a spot position."""

from __future__ import annotations

import argparse
import math
from typing import Any

from avubench.bench.cli.centroid import measured
from avubench.bench.cli.common import (
    add_correct_return_shift,
    add_json,
    add_method,
    add_set,
    load,
    print_or_dump,
)

NAME = "solve"


def add_parser(sub: Any) -> None:
    """``solve IMAGE [BENCH]`` or ``solve [BENCH] --spot X_PX Y_PX``, with the solver options."""
    s = sub.add_parser(
        "solve",
        help="φ_PZS, ψ_PZS, α and γ from an image (solve IMAGE [BENCH]) or a spot (solve [BENCH] --spot X Y)",
    )
    s.add_argument("inputs", nargs="*", metavar="[IMAGE] [BENCH]", help="an image and/or a bench TOML file")
    add_set(s, "override a bench key")
    add_correct_return_shift(s)
    add_json(s)
    s.add_argument(
        "--spot",
        nargs=2,
        type=float,
        default=None,
        metavar=("X_PX", "Y_PX"),
        help="spot position: column, row (integer at pixel centres), instead of an image",
    )
    add_method(s, " for an image")
    s.add_argument(
        "--solver", choices=("paper", "exact", "both"), default="both", help="which solver(s) (default both)"
    )
    s.add_argument(
        "--beta-f-arcsec",
        type=float,
        default=0.0,
        help="β_f assumed by the exact solver (default 0)",
    )


def check(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """IMAGE [BENCH], or at most one BENCH with ``--spot``; a finite β_f (``parser.error`` otherwise)."""
    if not math.isfinite(args.beta_f_arcsec):
        parser.error(f"--beta-f-arcsec must be a finite number; got {args.beta_f_arcsec}")
    if args.spot is None and not 1 <= len(args.inputs) <= 2:
        parser.error("solve: give IMAGE [BENCH], or [BENCH] --spot X_PX Y_PX")
    if args.spot is not None and len(args.inputs) > 1:
        parser.error("solve: with --spot, give at most one BENCH")
    args.bench = args.inputs[0] if args.spot is not None and args.inputs else None


def run(args: argparse.Namespace) -> int:
    """Solve the image's spot (exit 1 when none is measured), or the given spot."""
    solvers = ("paper", "exact") if args.solver == "both" else (args.solver,)
    if args.spot is None:
        from avubench.bench.studies.image_jobs import solve_image_report
        from avubench.bench.studies.methods import method_of

        image, bench_path = args.inputs[0], (args.inputs[1] if len(args.inputs) > 1 else None)
        rep = solve_image_report(image, bench_path, args.overrides, method_of(args.method, args.exec_timeout))
        print_or_dump(rep, args.json)
        return measured(rep)
    from avubench.bench.studies.image_jobs import solve_report

    print_or_dump(solve_report(load(args), tuple(args.spot), solvers, args.beta_f_arcsec), args.json)
    return 0
