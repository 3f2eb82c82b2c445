"""The ``avubench`` command line.

Every command takes an optional bench file (the shipped default otherwise) and any number
of ``--set section.key=value`` overrides, and prints a readable table or, with ``--json``,
JSON. Bad input ends with a one-line ``avubench: error: …`` and exit code 2.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from avubench import __version__
from avubench.bench.config import BenchConfig, BenchError, load_bench
from avubench.bench.output.files import OutputError, json_text
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import progress_bar
from avubench.bench.output.tables import print_kv, print_rows, print_table
from avubench.bench.studies import analysis
from avubench.bench.studies.cluster import ClusterError, use_limits
from avubench.bench.studies.dataset import SAMPLINGS, DatasetError
from avubench.bench.studies.methods import method_of
from avubench.bench.threads import pin_threads
from avubench.pipeline.centroids import METHODS

__all__ = ["main"]

#: How a centroid method is named on the command line (bench/studies/methods.py).
METHOD_HELP = (
    f"{', '.join(METHODS)} (default mle), MODULE:FUNCTION (a Python plug-in), exec:COMMAND"
    " (an outside program), or a name registered under avubench.centroiders"
)


def _common(p: argparse.ArgumentParser, with_json: bool = True) -> None:
    p.add_argument(
        "bench",
        nargs="?",
        default=None,
        metavar="BENCH",
        help="bench TOML file (default: the shipped bench)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a bench key (repeatable), e.g. --set camera.focal_length_mm=60",
    )
    if with_json:
        p.add_argument("--json", action="store_true", help="print JSON instead of a table")


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors as the CLI's other errors: one line ``avubench: error: …``, exit 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``message`` as one line and exit with 2 (argparse adds a usage block)."""
        self.exit(2, f"avubench: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="avubench",
        description="Optical test-bench simulator for the autocollimation calibration of a ПО АВУ on a ТГС.",
    )
    ap.add_argument("--version", action="version", version=f"avubench {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    bench = sub.add_parser("bench", help="inspect a bench file")
    bench_sub = bench.add_subparsers(dest="bench_command", required=True, metavar="ACTION")
    show = bench_sub.add_parser("show", help="print the resolved bench")
    _common(show)
    show.add_argument("--toml", action="store_true", help="print the resolved bench as a TOML file")

    p = sub.add_parser(
        "predict",
        help="design attitude, gimbal angles and the predicted spot with its truth record",
    )
    _common(p)

    s = sub.add_parser(
        "solve",
        help="φ_PZS, ψ_PZS, α and γ from an image (solve IMAGE [BENCH]) or a spot (solve [BENCH] --spot X Y)",
    )
    s.add_argument("inputs", nargs="*", metavar="[IMAGE] [BENCH]", help="an image and/or a bench TOML file")
    s.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a bench key",
    )
    s.add_argument("--json", action="store_true", help="print JSON instead of a table")
    s.add_argument(
        "--spot",
        nargs=2,
        type=float,
        default=None,
        metavar=("X_PX", "Y_PX"),
        help="spot position: column, row (integer at pixel centres), instead of an image",
    )
    _method_arg(s, " for an image")
    s.add_argument(
        "--solver", choices=("paper", "exact", "both"), default="both", help="which solver(s) (default both)"
    )
    s.add_argument(
        "--beta-f-arcsec",
        type=float,
        default=0.0,
        help="β_f assumed by the exact solver (default 0)",
    )

    c = sub.add_parser(
        "centroid", help="find the spot in an image (EXR, PNG, 16-bit TIFF, FITS, .npy) and centroid it"
    )
    c.add_argument("image", metavar="IMAGE", help="the frame: EXR, PNG, 16-bit TIFF, FITS or .npy")
    _method_arg(c)
    c.add_argument("--json", action="store_true", help="print JSON instead of a table")

    ds = sub.add_parser(
        "dataset", help="render a synthetic dataset on Dask: frames, truth, a Parquet manifest"
    )
    _common(ds, with_json=True)
    ds.add_argument("--frames", type=int, default=None, help="spot positions (per sweep combination)")
    ds.add_argument(
        "--suite",
        default=None,
        metavar="NAME",
        help="a named, versioned benchmark suite (nominal, low-snr, defocus-sweep, ghost-and-hot-pixels,"
        " field-edge, saturation): its bench, frames and sampling; only --seed varies it",
    )
    ds.add_argument("--out", required=True, metavar="DIR", help="the dataset's folder (created if needed)")
    ds.add_argument("--seed", type=int, default=1, help="seed of the plan and of every frame's seed")
    where = ds.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing dask.distributed scheduler")
    _cluster_limits(ds)
    ds.add_argument(
        "--sampling",
        choices=SAMPLINGS,
        default=None,
        help="spots over the field, or the frames of the seed's launches ([campaign])",
    )
    ds.add_argument(
        "--dark-frames",
        action="store_true",
        help="place spots over the whole field, also where the returned beam misses the pupil (dark frames)",
    )
    ds.add_argument(
        "--overwrite",
        action="store_true",
        help="the folder holds another plan: remove its frames and render this plan anew",
    )
    ds.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="KEY=START:STOP:N",
        help="sweep a bench key (repeatable)",
    )

    cp = sub.add_parser(
        "campaign", help="simulated launches of the seed's protocol: σ within and between launches, bias"
    )
    _common(cp)
    cp.add_argument("--launches", type=int, required=True, help="number of launches")
    cp.add_argument("--out", required=True, metavar="DIR", help="output folder for the tables")
    _method_arg(cp)
    cp.add_argument(
        "--no-budget", action="store_true", help="skip the error budget (one short run per error source)"
    )
    cp.add_argument(
        "--save-frames",
        action="store_true",
        help="also write the DN frames, launch.csv and the stand's bench.toml (a folder replay reads)",
    )
    _tasks_where(cp)

    rp = sub.add_parser(
        "replay",
        help="a stand's launch folder (launch.csv, frames, bench.toml) through the pipeline: statistics,"
        " acceptance verdict, protocol (exit 1 on fail)",
    )
    rp.add_argument(
        "folder", metavar="DIR", help="the launch folder: launch.csv and the frames (docs/REPLAY.md)"
    )
    _common(rp)
    rp.add_argument(
        "--out", required=True, metavar="OUT", help="output folder for replay.json, tables, protocol"
    )
    _method_arg(rp)
    rp.add_argument(
        "--acceptance",
        metavar="FILE",
        default=None,
        help="a TOML file of [acceptance] criteria (the launch folder's own are ignored)",
    )
    rp.add_argument(
        "--max-rows",
        type=int,
        default=100_000,
        metavar="N",
        help="most rows launch.csv may have (default 100000)",
    )
    rp.add_argument(
        "--simulate",
        action="store_true",
        help="also run a campaign of the same protocol on the bench and overlay its distributions",
    )

    hi = sub.add_parser(
        "history",
        help="α, γ of many replays of one instrument over time, with control limits (exit 1 on drift)",
    )
    hi.add_argument("replays", nargs="+", metavar="DIR", help="replay output folders (each with replay.json)")
    hi.add_argument("--out", required=True, metavar="OUT", help="output folder for history.json and the plot")
    hi.add_argument("--json", action="store_true", help="print JSON instead of a table")

    bu = sub.add_parser(
        "budget",
        help="error budget: each error source alone and all together by Monte Carlo; autodiff sensitivities",
    )
    _common(bu)
    bu.add_argument("--out", required=True, metavar="DIR", help="output folder for the tables and report")
    _method_arg(bu)
    _tasks_where(bu)

    cm = sub.add_parser(
        "compare", help="autocollimation against the legacy star-simulator stand, same ПО and sensor"
    )
    _common(cm)
    cm.add_argument("--out", required=True, metavar="DIR", help="output folder for the tables and report")
    cm.add_argument("--launches", type=int, default=3, help="autocollimation launches (default 3)")
    cm.add_argument("--draws", type=int, default=None, help="stand draws (default legacy.draws)")
    cm.add_argument("--instruments", type=int, default=1,
                    help="autocollimation instruments, each with its fixed errors (default 1)")  # fmt: skip

    ft = sub.add_parser(
        "fit-table", help="the error-source magnitudes that reproduce a measured σ table (within, between)"
    )
    ft.add_argument("inputs", nargs="*", metavar="TABLE [BENCH]", help="the σ table (TOML), then the bench")
    ft.add_argument(
        "--seed-table", action="store_true", help="fit the seed's own table (METHOD.md §8); give no TABLE"
    )
    ft.add_argument(
        "--out", required=True, metavar="DIR", help="output folder for fit.json, the benches, fit.html"
    )
    ft.add_argument(
        "--sources", default=None, metavar="KEY,KEY", help="the bench keys to fit (default: all six)"
    )
    ft.add_argument(
        "--mc-launches", type=int, default=0, metavar="N",
        help="refine once by a Monte Carlo campaign of N launches through the whole chain (default 0: none)",
    )  # fmt: skip
    _tasks_where(ft)
    ft.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="override a bench key (repeatable)")  # fmt: skip
    ft.add_argument("--json", action="store_true", help="print JSON instead of tables")

    sf = sub.add_parser(
        "selfcal",
        help="self-calibration: α, γ, β_f (and more) from a designed set of attitudes, every frame rendered",
    )
    _common(sf)
    sf.add_argument("--out", metavar="DIR", help="output folder for selfcal.json, the frames' CSV and report")
    _method_arg(sf)
    sf.add_argument(
        "--plan-only",
        action="store_true",
        help="print the attitudes' expected σ of each parameter; render nothing",
    )

    ev = sub.add_parser(
        "centroid-eval", help="bias (S-curve) and RMS of every centroid method beside the Cramér–Rao bound"
    )
    _common(ev)
    ev.add_argument("--out", required=True, metavar="DIR", help="output folder for the CSV and plots")
    ev.add_argument("--trials", type=int, default=50, help="noisy frames per point (default 50)")
    ev.add_argument(
        "--sigmas",
        type=float,
        nargs="+",
        default=[0.5, 0.7, 1.0, 1.5],
        metavar="PX",
        help="spot widths σ, px",
    )
    ev.add_argument(
        "--signals", type=float, nargs="+", default=[1e3, 1e4, 1e5], metavar="E", help="spot signals, e⁻"
    )
    ev.add_argument("--phases", type=int, default=6, help="sub-pixel phases from 0 to 0.5 px (default 6)")
    ev.add_argument(
        "--methods",
        nargs="+",
        default=list(METHODS),
        metavar="METHOD",
        help="centroid methods (default all built-in ones); or plug-ins: " + METHOD_HELP,
    )
    ev.add_argument(
        "--dataset", metavar="DIR", help="evaluate on the DN frames of a dataset instead of a sweep"
    )

    sc = sub.add_parser(
        "score",
        help="score an outside algorithm's results file (stem,x_px,y_px[,sigma_px]) against a dataset",
    )
    sc.add_argument("dataset", metavar="DATASET", help="a dataset folder written by avubench dataset")
    sc.add_argument(
        "results", metavar="RESULTS.csv", help="the results: columns stem, x_px, y_px, optional sigma_px"
    )
    sc.add_argument("--out", default=None, metavar="DIR", help="write score.json and score_frames.csv here")
    sc.add_argument("--json", action="store_true", help="print JSON instead of a table")

    me = sub.add_parser(
        "method-error", help="the paper solver's method error over random nominal geometries (METHOD.md §6)"
    )
    _common(me)
    me.add_argument(
        "--draws", type=int, default=200, help="number of random nominal geometries (default 200)"
    )
    me.add_argument("--seed", type=int, default=20261213, help="seed of the draws")

    r = sub.add_parser(
        "render", help="render the CCD irradiance with Mitsuba 3: EXR, JSON sidecar, PNG preview"
    )
    _common(r)
    r.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    r.add_argument("--full", action="store_true", help="render the full frame, not the ROI around the spot")
    r.add_argument("--spp", type=int, default=None, help="samples per pixel (default: render.spp)")
    r.add_argument("--seed", type=int, default=None, help="sampler seed (default: render.seed)")

    d = sub.add_parser("demo", help="the main job on a bench: render frames, measure the spot, solve α/γ")
    _common(d)
    d.add_argument(
        "--out", default="avubench-demo", metavar="DIR", help="output folder (default ./avubench-demo)"
    )
    return ap


def _dump(obj: Any) -> None:
    print(json_text(obj))


def _cmd_bench_show(bench: BenchConfig, args: argparse.Namespace) -> None:
    if args.toml:
        sys.stdout.write(bench.to_toml())
        return
    if args.json:
        _dump(bench.to_dict())
        return
    specs = bench.specs()
    rows = [
        (f"{name}.{key}", value, specs[name][key].unit, specs[name][key].doc)
        for name, table in bench.to_dict().items()
        for key, value in table.items()
    ]
    print_rows(f"bench: {bench.origin}", ("key", "value", "unit", "meaning"), rows)


def _cmd_predict(bench: BenchConfig, args: argparse.Namespace) -> None:
    rep = analysis.predict(bench)
    if args.json:
        _dump(rep)
        return
    print_kv("design autocollimation attitude", rep["design_attitude"])
    print_kv("gimbal angles used", {**rep["gimbal"], **rep["gimbal_offset_from_design_arcsec"]})
    print_kv("paper solver's method error at this state", rep["paper_method_error_arcsec"])
    print_kv("truth record", rep["truth"])


def _print_measurement(rep: dict[str, Any]) -> None:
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


def _measured(rep: dict[str, Any]) -> int:
    """0 when the image's spot was found and centroided; else one line on stderr and 1."""
    if rep.get("centroid") is not None and math.isfinite(rep["centroid"]["x"]):
        return 0
    flags = ", ".join(rep["flags"]) or "none"
    print(f"avubench: error: {rep['image']}: no spot was measured (flags: {flags})", file=sys.stderr)
    return 1


def _cmd_centroid(args: argparse.Namespace) -> int:
    from avubench.bench.studies.image_jobs import centroid_report

    rep = centroid_report(args.image, method_of(args.method))
    if args.json:
        _dump(rep)
    else:
        _print_measurement(rep)
    return _measured(rep)


def _cmd_solve(bench: BenchConfig | None, args: argparse.Namespace) -> int:
    solvers = ("paper", "exact") if args.solver == "both" else (args.solver,)
    if args.spot is None:
        from avubench.bench.studies.image_jobs import solve_image_report

        image, bench_path = args.inputs[0], (args.inputs[1] if len(args.inputs) > 1 else None)
        rep = solve_image_report(image, bench_path, args.overrides, method_of(args.method))
        if args.json:
            _dump(rep)
            return _measured(rep)
        _print_measurement(rep)
        sol = rep.get("solution")
        if sol is not None:
            keys = list(next(iter(sol["solutions"].values())))
            rows = [(k, *(sol["solutions"][name][k] for name in ("paper", "exact"))) for k in keys]
            print_rows("solution (errors against the bench's truth)", ("quantity", "paper", "exact"), rows)
        return _measured(rep)
    assert bench is not None
    from avubench.pipeline.solve import solve_spot

    rep = solve_spot(bench.instrument(), tuple(args.spot), solvers, args.beta_f_arcsec).to_dict()
    if args.json:
        _dump(rep)
        return 0
    print_kv("input", {"spot_x_px": rep["spot_x_px"], "spot_y_px": rep["spot_y_px"], **rep["gimbal"]})
    keys = list(next(iter(rep["solutions"].values())))
    rows = [(k, *(rep["solutions"][name][k] for name in solvers)) for k in keys]
    print_rows("solution (errors against the bench's truth)", ("quantity", *solvers), rows)
    return 0


def _method_arg(p: argparse.ArgumentParser, what: str = "") -> None:
    """``--method METHOD`` (default ``mle``) of the commands that centroid a frame."""
    p.add_argument("--method", default="mle", metavar="METHOD", help=f"centroid method{what}; {METHOD_HELP}")


def _tasks_where(p: argparse.ArgumentParser) -> None:
    """``--workers K | --scheduler ADDRESS`` of the studies whose launches and runs are tasks."""
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1, help="local worker processes (default 1: this one)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing dask.distributed scheduler")
    _cluster_limits(p)


def _cluster_limits(p: argparse.ArgumentParser) -> None:
    """``--worker-timeout S`` and ``--max-workers N`` (bench/studies/cluster.py)."""
    p.add_argument("--worker-timeout", type=float, default=None, metavar="S",
                   help="seconds to wait for a scheduler's first worker (default 60)")  # fmt: skip
    p.add_argument("--max-workers", type=int, default=None, metavar="N",
                   help="allow more than 4 local workers per core")  # fmt: skip


def _cmd_budget(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.budget import run_budget

    with progress_bar(not args.json, transient=True) as progress:
        budget = run_budget(bench, args.out, method_of(args.method), progress, args.workers, args.scheduler)
    if args.json:
        _dump(budget.to_json())
        return
    _print_budget(budget)
    print(f"tables and report in {args.out}; machine: {budget.machine}")


def _print_budget(budget: Any) -> None:
    print_table(budget.table())
    print_table(budget.sensitivities.table())


def _cmd_campaign(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.campaign import run_campaign

    with progress_bar(not args.json) as progress:
        method = method_of(args.method)
        result = run_campaign(
            bench, args.launches, args.out, method, not args.no_budget, progress,
            save_frames=args.save_frames, workers=args.workers, scheduler=args.scheduler,
        )  # fmt: skip
    if args.json:
        _dump(result.to_json())
        return
    _print_campaign(result, args.out)
    print(f"machine: {result.machine}")


def _print_campaign(result: Any, out_dir: Any) -> None:
    table = result.statistics.table()
    print_table(table.with_title(f"{table.title}, tables in {out_dir}"))
    if result.budget is not None:
        _print_budget(result.budget)


def _cmd_replay(args: argparse.Namespace) -> int:
    from avubench.bench.output.text import printable
    from avubench.bench.studies.launch_folder import replay_bench
    from avubench.bench.studies.replay import PAGE_ROWS, run_replay

    rb = replay_bench(args.folder, args.bench, args.overrides, args.acceptance)
    for w in rb.warnings:
        print(f"avubench: warning: {printable(w)}", file=sys.stderr)
    with progress_bar(not args.json, transient=True) as progress:
        result = run_replay(
            rb.bench, args.folder, args.out, method_of(args.method), args.simulate, progress,
            args.max_rows, rb.acceptance_source,
        )  # fmt: skip
    if args.json:
        _dump(result.to_json())
    else:
        table = result.statistics.table()
        print_table(table.with_title(f"{table.title}, files in {args.out}"))
        print_table(result.means_table(PAGE_ROWS))
        if result.bad_rows:
            print_table(result.bad_rows_summary())
        if result.simulated is not None:
            print_table(result.simulated.statistics.table().with_title("simulated campaign, same protocol"))
        v = result.verdict
        print(f"verdict: {v.verdict.upper()}" + "".join(f"\n  - {r}" for r in v.reasons[:PAGE_ROWS]))
        src = result.acceptance_source
        print(f"acceptance criteria from {src['path']} (SHA-256 {src['sha256']})")
        print(f"protocol: {Path(args.out) / result.files['protocol']}; machine: {result.machine}")
    return 0 if result.verdict.passed else 1


def _cmd_history(args: argparse.Namespace) -> int:
    from avubench.bench.studies.history import run_history

    hist = run_history(args.replays, args.out)
    if args.json:
        _dump(hist.to_json())
    else:
        print_table(hist.table())
        print(f"drift: {'FLAGGED' if hist.drift else 'none'}; plot and history.json in {args.out}")
    return 1 if hist.drift else 0


def _cmd_compare(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.compare import run_compare

    with progress_bar(not args.json, transient=True) as progress:
        result = run_compare(
            bench, args.out, args.launches, args.draws, progress=progress, instruments=args.instruments
        )
    if args.json:
        _dump(result.to_json())
        return
    table = result.table()
    print_table(table.with_title(f"{table.title}, files in {args.out}"))
    print(f"machine: {result.machine}")


def _cmd_fit_table(args: argparse.Namespace) -> None:
    from avubench.bench.studies.fit_table import DEFAULT_SOURCES, SEED_TABLE_FILE, run_fit_table

    if args.seed_table and len(args.inputs) > 1:
        raise ValueError("fit-table: with --seed-table, give at most one BENCH")
    if not args.seed_table and not 1 <= len(args.inputs) <= 2:
        raise ValueError("fit-table: give TABLE [BENCH], or --seed-table [BENCH]")
    table = SEED_TABLE_FILE if args.seed_table else Path(args.inputs[0])
    rest = args.inputs if args.seed_table else args.inputs[1:]
    bench = load_bench(rest[0] if rest else None, args.overrides)
    keys = tuple(k.strip() for k in args.sources.split(",")) if args.sources else DEFAULT_SOURCES
    with progress_bar(not args.json, transient=True) as progress:
        result = run_fit_table(
            bench, table, args.out, keys, args.mc_launches, progress, args.workers, args.scheduler
        )
    if args.json:
        _dump(result.to_json())
        return
    for f in result.instruments:
        print_table(f.table())
    print(f"fit.json, bench_<name>.toml and fit.html in {args.out}; machine: {result.machine}")


def _cmd_selfcal(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.selfcal import plan_selfcal, run_selfcal

    if args.plan_only:
        plan = plan_selfcal(bench)
        if args.json:
            _dump(plan.to_json())
        else:
            print_table(plan.table())
        return
    if not args.out:
        raise ValueError("selfcal: give --out DIR (or --plan-only)")
    with progress_bar(not args.json, transient=True) as progress:
        result = run_selfcal(bench, args.out, method_of(args.method), progress)
    if args.json:
        _dump(result.to_json())
        return
    print_table(result.table())
    print(f"selfcal.json, selfcal_frames.csv and selfcal.html in {args.out}; machine: {result.machine}")


def _cmd_dataset(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.dataset import disk_estimate_bytes, plan_frames, run_dataset

    if args.workers < 1:
        raise ValueError(f"--workers must be at least 1; got {args.workers}")
    suite = None
    if args.suite is not None:
        from avubench.bench.studies.suites import suite_plan

        plan_flags = (
            ("a bench file", args.bench), ("--set", args.overrides), ("--frames", args.frames is not None),
            ("--sampling", args.sampling), ("--sweep", args.sweep), ("--dark-frames", args.dark_frames),
        )  # fmt: skip
        mixed = [flag for flag, given in plan_flags if given]
        if mixed:
            raise ValueError(f"--suite fixes the bench and the plan; drop {', '.join(mixed)}")
        chosen, bench, specs = suite_plan(args.suite, args.seed)
        suite = chosen.tag(args.seed)
    elif args.frames is None:
        raise ValueError("dataset needs --frames N, or a benchmark --suite NAME")
    else:
        sampling = args.sampling or "grid"
        specs = plan_frames(bench, args.frames, sampling, args.seed, args.sweep, args.dark_frames)
    if len(specs) >= 1000:  # a long run: say what it will take before it starts
        gb = disk_estimate_bytes(bench, len(specs)) / 1e9
        print(
            f"avubench: {len(specs):,} frames into {args.out}: at most {gb:.1f} GB on disk;"
            " the time left shows as the frames finish",
            file=sys.stderr,
        )
    with progress_bar(not args.json) as progress:
        summary = run_dataset(
            bench,
            args.out,
            specs,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=progress,
            overwrite=args.overwrite,
            suite=suite,
        )
    if args.json:
        _dump(summary.to_json())
        return
    print_kv(f"dataset in {summary.out_dir}", {k: v for k, v in summary.to_json().items() if k != "out_dir"})


def _cmd_centroid_eval(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.centroid_eval import run_dataset_evaluation, run_sweep_evaluation

    methods = [method_of(m) for m in args.methods]  # each named method must exist, before any work
    with progress_bar(not args.json, transient=True) as progress:
        if args.dataset:
            result: Any = run_dataset_evaluation(args.dataset, args.out, methods, progress)
        else:
            result = run_sweep_evaluation(
                bench, args.out, args.sigmas, args.signals, args.phases, args.trials, methods, progress
            )
    if args.json:
        _dump(result.to_json())
        return
    table = result.table()
    print_table(table if args.dataset else table.with_title(f"{table.title} into {args.out}"))
    print(f"machine: {result.machine}")


def _cmd_score(args: argparse.Namespace) -> int:
    from avubench.bench.studies.score import score_results

    card = score_results(args.dataset, args.results, args.out)
    if args.json:
        _dump(card.to_json())
    else:
        print_table(card.table())
    return 0


def _cmd_method_error(bench: BenchConfig, args: argparse.Namespace) -> None:
    if args.draws < 1:
        raise ValueError(f"--draws must be at least 1; got {args.draws}")
    rep = analysis.method_error_study(bench, args.draws, args.seed)
    if args.json:
        _dump(rep)
        return
    cols = ("min", "q25", "median", "q75", "max")
    rows = [(label, *(c[k] for k in cols)) for label, c in rep["cases"].items()]
    print_rows(
        f"paper solver's method error max(|Δα|, |Δγ|), arcsec, over {rep['draws']} nominal geometries"
        f" (seed {rep['seed']}; A ∈ [0°, 90°], h ∈ [−60°, 60°], β ∈ [−180°, 180°];"
        " other angles from the bench)",
        ("offset from design", *cols),
        rows,
    )
    print(f"machine: {machine_description()}")


def _cmd_render(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.render_job import render_to_files

    if args.spp is not None and args.spp < 1:
        raise ValueError(f"--spp must be at least 1; got {args.spp}")
    extra: dict[str, Any] = {"render.roi": "full"} if args.full else {}
    extra |= {"render.spp": args.spp} if args.spp is not None else {}
    extra |= {"render.seed": args.seed} if args.seed is not None else {}
    rec = render_to_files(bench.with_values(extra), args.out)
    if args.json:
        _dump(rec)
        return
    rend, truth = rec["render"], rec["truth"]
    print_kv(
        f"rendered into {args.out}",
        {
            **{k: v for k, v in rec["files"].items()},
            "variant": rend["mitsuba_variant"],
            "seconds": rec["timing"]["render_s"],
            "spp": rend["spp"],
            "roi (x0, y0, w, h) px": [
                rend["roi_x0_px"],
                rend["roi_y0_px"],
                rend["roi_width_px"],
                rend["roi_height_px"],
            ],
            "analytic spot (x, y) px": [truth["spot_x_px"], truth["spot_y_px"]],
            "rendered centroid (x, y) px": [rend["centroid_x_px"], rend["centroid_y_px"]],
            "flux, W": rend["flux_W"],
        },
    )


def _cmd_demo(bench: BenchConfig, args: argparse.Namespace) -> None:
    from avubench.bench.studies.demo import run_demo

    with progress_bar(not args.json, transient=True) as progress:
        result = run_demo(bench, args.out, progress)
    if args.json:
        _dump(result.to_json())
        return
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
    _print_campaign(result.campaign, Path(result.campaign_report).parent)
    print(f"campaign report: {result.campaign_report}")


#: The largest value of each count option, by command: checked before any work starts.
LIMITS: dict[str, dict[str, int]] = {
    "dataset": {"frames": 10_000_000},
    "campaign": {"launches": 10_000},
    "compare": {"launches": 10_000, "draws": 100_000, "instruments": 10_000},
    "fit-table": {"mc_launches": 10_000},
    "method-error": {"draws": 1_000_000},
    "centroid-eval": {"trials": 100_000, "phases": 1_000},
}


def _parse(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> argparse.Namespace:
    """The arguments, with the checks argparse cannot make (one line and exit 2 otherwise)."""
    args = parser.parse_args(argv)
    for dest, top in LIMITS.get(args.command, {}).items():
        value = getattr(args, dest, None)
        if value is not None and value > top:
            flag = "--" + dest.replace("_", "-")
            parser.error(f"{flag} {value} is more than the {top:,} that avubench {args.command} takes")
    wt, mw = getattr(args, "worker_timeout", None), getattr(args, "max_workers", None)
    if (wt is not None and not (math.isfinite(wt) and wt > 0)) or (mw is not None and mw < 1):
        parser.error(f"--worker-timeout must be above 0 and --max-workers at least 1; got {wt}, {mw}")
    use_limits(wt, mw)
    if getattr(args, "seed", None) is not None and args.seed < 0:
        parser.error(f"--seed must be 0 or more; got {args.seed}")
    if not math.isfinite(getattr(args, "beta_f_arcsec", 0.0)):
        parser.error(f"--beta-f-arcsec must be a finite number; got {args.beta_f_arcsec}")
    if args.command == "solve":
        if args.spot is None and not 1 <= len(args.inputs) <= 2:
            parser.error("solve: give IMAGE [BENCH], or [BENCH] --spot X_PX Y_PX")
        if args.spot is not None and len(args.inputs) > 1:
            parser.error("solve: with --spot, give at most one BENCH")
        args.bench = args.inputs[0] if args.spot is not None and args.inputs else None
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code: 0 done, 1 a measurement failed (no spot), a replay failed
    its acceptance or a history shows drift, 2 bad input, 130 interrupted."""
    pin_threads()  # one BLAS/OpenMP thread: the fits are small, the cores are busy elsewhere
    parser = _parser()
    try:  # argparse exits on bad arguments, --help and --version: its code is returned
        args = _parse(parser, argv)
    except SystemExit as e:
        return e.code if isinstance(e.code, int) else 2
    try:
        if args.command == "centroid":
            return _cmd_centroid(args)
        if args.command == "score":
            return _cmd_score(args)
        if args.command == "replay":
            return _cmd_replay(args)
        if args.command == "history":
            return _cmd_history(args)
        if args.command == "fit-table":
            _cmd_fit_table(args)
            return 0
        bench = (
            None if args.command == "solve" and args.spot is None else load_bench(args.bench, args.overrides)
        )
        if args.command == "bench":
            _cmd_bench_show(bench, args)
        else:
            rc = {
                "predict": _cmd_predict,
                "solve": _cmd_solve,
                "method-error": _cmd_method_error,
                "centroid-eval": _cmd_centroid_eval,
                "dataset": _cmd_dataset,
                "campaign": _cmd_campaign,
                "budget": _cmd_budget,
                "compare": _cmd_compare,
                "selfcal": _cmd_selfcal,
                "render": _cmd_render,
                "demo": _cmd_demo,
            }[args.command](bench, args)
            if rc:
                return int(rc)
    except (BenchError, OutputError, ValueError, DatasetError, ClusterError) as e:
        if os.environ.get("AVUBENCH_DEBUG"):
            raise
        print(f"avubench: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("avubench: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (| head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
