"""``avubench demo``: the main job on a bench: render frames, measure the spot, solve α/γ, a campaign."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from avubench.bench.cli.campaign import print_campaign
from avubench.bench.cli.common import add_bench_args, add_max_memory, check_render_memory, dump, load

NAME = "demo"


def add_parser(sub: Any) -> None:
    """``demo [BENCH] [--out DIR]``."""
    d = sub.add_parser("demo", help="the main job on a bench: render frames, measure the spot, solve α/γ")
    add_bench_args(d)
    add_max_memory(d)
    d.add_argument(
        "--out", default="avubench-demo", metavar="DIR", help="output folder (default ./avubench-demo)"
    )


def run(args: argparse.Namespace) -> int:
    """Run the demo into ``--out``; print its frames, solutions and the campaign."""
    from avubench.bench.output.progress import progress_bar
    from avubench.bench.output.tables import print_kv, print_table
    from avubench.bench.studies.demo import run_demo

    bench = load(args)
    check_render_memory(args, bench)
    with progress_bar(not args.json, transient=True) as progress:
        result = run_demo(bench, progress).located(args.out)
    result.save(args.out, args.overwrite)
    if args.json:
        dump(result.to_json())
        return 0
    print_kv(
        f"avubench demo — bench '{result.bench}', frames in {result.out_dir}",
        {
            "truth α, arcsec": result.truth_alpha_arcsec,
            "truth γ, arcsec": result.truth_gamma_arcsec,
            **{f"design {k}": v for k, v in result.design_attitude.items()},
        },
    )
    print_table(result.frames_table())
    print_table(result.solutions_table())
    print_campaign(result.campaign, Path(result.campaign_report).parent)
    print(f"campaign report: {result.campaign_report}")
    return 0
