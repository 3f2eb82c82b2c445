"""The campaign job: launches of the seed's protocol, the error budget, their files and tables.

:func:`run_campaign` runs ``launches`` launches (:mod:`bench.launch`), frame by frame, then the
error budget (:mod:`bench.budget`) unless told not to, and writes into its folder:

- ``frames.csv`` (every frame), ``campaign.json`` (the statistics, the seed's table, the budget);
- ``budget.csv``, ``budget_frames.csv``, ``sensitivities.csv`` (the budget's tables);
- ``report.html``, the self-contained report (:func:`bench.report.campaign_report`).

``avubench campaign`` and ``avubench demo`` both run it; :func:`print_campaign` and
:func:`print_budget` print its results as tables. Angles in arcsec, or у.е. where named.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn

from avubench.bench.config import BenchConfig
from avubench.bench.output.machine import machine_description
from avubench.bench.output.tables import print_rows
from avubench.bench.studies.launch import FrameDraw

__all__ = [
    "PROGRESS_COLUMNS",
    "budget_with_progress",
    "print_budget",
    "print_campaign",
    "run_campaign",
    "spot_pngs",
    "write_budget_files",
]

#: Columns of the campaign's progress bars (rich).
PROGRESS_COLUMNS = (
    TextColumn("{task.description}"),
    BarColumn(),
    MofNCompleteColumn(),
    TimeRemainingColumn(),
)


def spot_pngs(bench: BenchConfig, draw: FrameDraw) -> list[tuple[str, bytes]]:
    """PNG previews of frame ``draw``: the rendered irradiance and the DN frame (bias removed),
    the ROI magnified and the analytic spot marked; (title, PNG bytes) pairs."""
    import cv2
    import numpy as np

    from avubench.bench.output.preview import preview_image
    from avubench.bench.studies.launch import truth_bench
    from avubench.scenes.detector import detect_frame
    from avubench.scenes.render import render_frame

    tb = truth_bench(bench, draw)
    truth = tb.instrument(draw.true_gimbal)
    frame = render_frame(truth, tb.render_settings(), seed=draw.seed)
    r = frame.roi
    roi = (r.x0, r.y0, r.width, r.height)
    dn = detect_frame(truth, frame.irradiance, draw.seed).dn.astype(np.float64)
    dn -= float(np.median(dn))
    out = []
    for title, img in (("rendered irradiance", frame.irradiance), ("DN frame, as the detector reads it", dn)):
        ok, buf = cv2.imencode(".png", preview_image(img, roi, frame.spots))
        if ok:
            out.append((f"{title} (first frame; green cross: analytic spot)", buf.tobytes()))
    return out


def budget_with_progress(bench: BenchConfig, method: str, bar: Any = None) -> dict[str, Any]:
    """The error budget (:func:`bench.budget.error_budget`), advancing a task of the rich ``bar``."""
    from avubench.bench.studies.budget import error_budget

    if bar is None:
        return error_budget(bench, method)
    task = bar.add_task("budget", total=None)
    return error_budget(bench, method, progress=lambda i, n: bar.update(task, completed=i, total=n))


def write_budget_files(out: Path, budget: dict[str, Any]) -> None:
    """budget_frames.csv (taken out of ``budget``), budget.csv and sensitivities.csv into ``out``."""
    from avubench.bench.output.tables_io import write_rows_csv
    from avubench.bench.studies.budget import budget_rows, sensitivity_rows

    write_rows_csv(budget.pop("frames"), out / "budget_frames.csv")
    write_rows_csv(budget_rows(budget), out / "budget.csv")
    write_rows_csv(sensitivity_rows(budget["sensitivities"]), out / "sensitivities.csv")


def run_campaign(
    bench: BenchConfig,
    launches: int,
    out_dir: str | Path,
    method: str = "mle",
    with_budget: bool = True,
    bar: Any = None,
) -> dict[str, Any]:
    """Run the campaign and write its files (module docstring); returns what ``campaign.json`` holds.

    ``bar`` is a rich ``Progress`` to advance (``None``: no progress shown).
    """
    from avubench.bench.output.files import ensure_dir, write_json
    from avubench.bench.output.report import campaign_report
    from avubench.bench.output.tables_io import write_rows_csv
    from avubench.bench.studies.launch import launch_statistics, plan_launch, run_frame

    if launches < 1:
        raise ValueError(f"--launches must be at least 1; got {launches}")
    out = ensure_dir(out_dir)
    plans = [plan_launch(bench, k) for k in range(launches)]
    task = bar.add_task("campaign", total=sum(map(len, plans))) if bar is not None else None
    rows = []
    for plan in plans:
        for d in plan:
            rows.append(run_frame(bench, d, method))
            if bar is not None:
                bar.advance(task)
    budget = budget_with_progress(bench, method, bar) if with_budget else None
    write_rows_csv(rows, out / "frames.csv")
    stats = {**launch_statistics(rows, bench.campaign.ue_arcsec), "machine": machine_description()}
    if budget is not None:
        write_budget_files(out, budget)
        stats["budget"] = budget
    campaign_report(out / "report.html", stats, rows, spot_pngs(bench, plans[0][0]), budget)
    write_json(out / "campaign.json", stats)
    return stats


def print_campaign(stats: dict[str, Any], out_dir: str | Path) -> None:
    """The campaign's σ within and between launches and bias, beside the seed's table (у.е.)."""
    ue = stats["ue_arcsec"]
    table = []
    for name in ("paper", "exact"):
        for ang in ("alpha", "gamma"):
            st = stats[name][ang]
            table.append((f"{name} {ang}", st["within_ue"], st["between_ue"], st["bias_ue"]))
    for inst, v in stats["seed_table_ue"].items():
        table.append((f"seed, instrument {inst}: α", v["within_alpha"], v["between_alpha"], float("nan")))
        table.append((f"seed, instrument {inst}: γ", v["within_gamma"], v["between_gamma"], float("nan")))
    print_rows(
        f"{stats['launches']} launches, {stats['frames']} frames (1 у.е. = {ue:g}″), tables in {out_dir}",
        ("", "σ within a launch, у.е.", "σ launch to launch, у.е.", "bias, у.е."),
        table,
    )


def print_budget(budget: dict[str, Any]) -> None:
    """The budget (exact solver) and the sensitivities at the operating point, as tables (arcsec)."""
    from avubench.bench.studies.budget import headline, saturated_runs, sensitivity_rows

    table = []
    for e in budget["sources"]:
        if not e["run"]:
            table.append((e["label"], e["note"], "", "", ""))
            continue
        key = "rms" if e["source"] in ("floor", "all") else "contribution"
        val, lin = headline(e)["exact"], e["linear_sigma_arcsec"]
        lin_txt = f"{lin['exact']['alpha']:.3f} / {lin['exact']['gamma']:.3f}" if lin else ""
        table.append((e["label"], key, val["alpha"], val["gamma"], lin_txt))
    pr = budget["protocol"]
    print_rows(
        f"error budget, exact solver, arcsec ({pr['runs']} runs of {pr['frames_per_run']} frames)",
        ("source", "", "α", "γ", "linear σ α / γ"),
        table,
    )
    hit = saturated_runs(budget)
    if hit:
        print(f"saturated frames in: {', '.join(hit)}")
    sens = budget["sensitivities"]
    cols = ("d_alpha_autodiff", "d_alpha_finite_difference", "d_gamma_autodiff", "d_gamma_finite_difference")
    rows = [
        (r["parameter"], r["unit"], *(r[f"{c}_arcsec_per_unit"] for c in cols))
        for r in sensitivity_rows(sens)
        if r["solver"] == "exact"
    ]
    how = f"autodiff on {sens['backend']}" if sens["backend"] else str(sens["autodiff_note"])
    print_rows(
        f"sensitivities at the bench's attitude, exact solver, arcsec per unit ({how})",
        ("parameter", "unit", "∂α/∂p autodiff", "∂α/∂p fin. diff.", "∂γ/∂p autodiff", "∂γ/∂p fin. diff."),
        rows,
    )
