"""``avubench render``: the CCD irradiance rendered with Mitsuba 3 (EXR, JSON sidecar, PNG preview)."""

from __future__ import annotations

import argparse
from typing import Any

from avubench.bench.cli.common import (
    add_bench_args,
    add_max_memory,
    check_render_memory,
    dump,
    load,
    max_memory_bytes,
)

NAME = "render"
COUNTS = {"spp": ("spp", 1)}


def add_parser(sub: Any) -> None:
    """``render [BENCH] --out DIR [--full] [--spp N] [--seed S]``."""
    r = sub.add_parser(
        "render", help="render the CCD irradiance with Mitsuba 3: EXR, JSON sidecar, PNG preview"
    )
    add_bench_args(r)
    add_max_memory(r)
    r.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    r.add_argument("--full", action="store_true", help="render the full frame, not the ROI around the spot")
    r.add_argument("--spp", type=int, default=None, help="samples per pixel (default: render.spp)")
    r.add_argument("--seed", type=int, default=None, help="sampler seed (default: render.seed)")


def run(args: argparse.Namespace) -> int:
    """Render into ``--out``; print the files, the ROI and the spot."""
    from avubench.bench.output.tables import print_table
    from avubench.bench.studies.render_job import run_render

    bench = load(args)
    check_render_memory(args, bench)
    extra: dict[str, Any] = {"render.roi": "full"} if args.full else {}
    extra |= {"render.spp": args.spp} if args.spp is not None else {}
    extra |= {"render.seed": args.seed} if args.seed is not None else {}
    rec = run_render(bench.with_values(extra), max_memory=max_memory_bytes(args))
    rec.save(args.out, args.overwrite)
    if args.json:
        dump(rec.to_json())
        return 0
    print_table(rec.tables()[0].with_title(f"rendered into {args.out}"))
    return 0
