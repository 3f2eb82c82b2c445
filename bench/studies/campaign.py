"""The campaign job: launches of the seed's protocol, the error budget, their files and tables.

:func:`run_campaign` runs ``launches`` launches (:mod:`bench.launch`), frame by frame, then the
error budget (:mod:`bench.budget`) unless told not to, and writes into its folder:

- ``frames.csv`` (every frame), ``campaign.json`` (the statistics, the seed's table, the budget);
- ``table.toml``: the measured σ table (exact solver) that ``avubench fit-table`` reads;
- ``budget.csv``, ``budget_frames.csv``, ``sensitivities.csv`` (the budget's tables);
- ``report.html``, the self-contained report (:func:`bench.report.campaign_report`);
- with ``save_frames``: ``frames/`` (every DN frame, 16-bit PNG), ``launch.csv`` and ``bench.toml``,
  a launch folder that ``avubench replay`` reads (:mod:`bench.studies.launch_folder`).

``avubench campaign`` and ``avubench demo`` both run it; it returns a :class:`CampaignResult`,
whose tables (:meth:`LaunchStatistics.table`, :meth:`BudgetResult.table`) the CLI prints and the
report renders. Angles in arcsec, or у.е. where named.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from avubench.bench.config import BenchConfig
from avubench.bench.limits import check_count
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress, counter
from avubench.bench.studies.budget import BudgetResult
from avubench.bench.studies.launch import FrameDraw, LaunchStatistics
from avubench.pipeline.plugins import Plugin

__all__ = ["CampaignResult", "run_campaign", "spot_pngs", "table_toml", "write_budget_files"]


@dataclass(frozen=True)
class CampaignResult:
    """A campaign: the launches' statistics, every frame's row, the budget (unless skipped), the machine."""

    statistics: LaunchStatistics
    rows: tuple[dict[str, Any], ...]
    budget: BudgetResult | None
    machine: str

    def to_json(self) -> dict[str, Any]:
        """``campaign.json``: the statistics, the seed's table, the machine and the budget."""
        out = {**self.statistics.to_json(), "machine": self.machine}
        return out | ({"budget": self.budget.to_json()} if self.budget is not None else {})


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


#: The budget's files in a campaign's folder.
BUDGET_FILES = ("budget_frames.csv", "budget.csv", "sensitivities.csv")


def write_budget_files(out: Path, budget: BudgetResult) -> None:
    """budget_frames.csv, budget.csv and sensitivities.csv into ``out``."""
    from avubench.bench.output.tables_io import write_rows_csv

    write_rows_csv(list(budget.frames), out / "budget_frames.csv")
    write_rows_csv(budget.rows(), out / "budget.csv")
    write_rows_csv(budget.sensitivities.rows(), out / "sensitivities.csv")


def run_campaign(
    bench: BenchConfig,
    launches: int,
    out_dir: str | Path,
    method: str | Plugin = "mle",
    with_budget: bool = True,
    progress: Progress | None = None,
    save_frames: bool = False,
    workers: int = 1,
    scheduler: str | None = None,
) -> CampaignResult:
    """Run the campaign and write its files (module docstring).

    ``progress`` hears of each frame, stage ``"campaign"``, then of the budget's (``"budget"``).
    Each launch and each budget run is one task on ``workers`` local processes (1: one after
    another in this process) or at ``scheduler`` (:mod:`avubench.bench.studies.cluster`); the
    results are the same.
    """
    from avubench.bench.output.files import ensure_dir, write_json, write_text
    from avubench.bench.output.report import campaign_report
    from avubench.bench.output.tables_io import write_rows_csv
    from avubench.bench.studies.budget import error_budget
    from avubench.bench.studies.cluster import Tasks
    from avubench.bench.studies.launch import launch_statistics, plan_launch, run_frames
    from avubench.bench.studies.launch_folder import write_launch_folder

    check_count("launches", launches)
    plans = [plan_launch(bench, k) for k in range(launches)]
    step = counter(progress, "campaign", sum(map(len, plans)))

    def done(launch_rows: list[dict[str, Any]]) -> None:
        for _ in launch_rows:
            step()

    with Tasks(workers, scheduler) as tasks:
        out = ensure_dir(out_dir)
        if save_frames:
            ensure_dir(out / "frames")
        save_to = str(out.resolve()) if save_frames else None  # an absolute path, for any worker
        per_launch = tasks.map(run_frames, [(bench, plan, method, save_to) for plan in plans], done)
        budget = error_budget(bench, method, progress, tasks) if with_budget else None
    rows = [r for launch_rows in per_launch for r in launch_rows]
    if save_frames:
        write_launch_folder(out, bench, [d for plan in plans for d in plan])
    write_rows_csv(rows, out / "frames.csv")
    result = CampaignResult(
        launch_statistics(rows, bench.campaign.ue_arcsec), tuple(rows), budget, machine_description()
    )
    if budget is not None:
        write_budget_files(out, budget)
    else:  # an earlier campaign's budget in this folder would stand beside a report without one
        for name in BUDGET_FILES:
            (out / name).unlink(missing_ok=True)
    campaign_report(out / "report.html", result, spot_pngs(bench, plans[0][0]))
    write_json(out / "campaign.json", result.to_json())
    write_text(out / "table.toml", table_toml(result.statistics, bench))
    return result


def table_toml(stats: LaunchStatistics, bench: BenchConfig, name: str = "campaign") -> str:
    """The campaign's measured σ table (exact solver, у.е.) in ``avubench fit-table``'s input format:
    ``ue_arcsec``, the protocol's counts, one ``[[instrument]]``; the segment-level σ within a
    launch beside it (``within_segment_*``, which fit-table does not read)."""
    ex = stats["exact"]
    c = bench.campaign
    lines = [
        "# avubench campaign: the measured σ table, exact solver, у.е. (avubench fit-table reads it)",
        f"ue_arcsec = {stats.ue_arcsec!r}",
        f"launches = {stats.launches}",
        f"frames_per_launch = {c.segments * c.frames_per_segment}",
        "",
        "[[instrument]]",
        f'name = "{name}"',
    ]
    for kind in ("within", "between", "within_segment"):
        for ang in ("alpha", "gamma"):
            v = getattr(ex[ang], f"{kind}_ue")
            lines.append(f"{kind}_{ang} = {v!r}" if v == v else f"# {kind}_{ang}: not defined here")
    return "\n".join(lines) + "\n"
