"""The campaign job: launches of the paper's protocol, and the error budget if asked.

:func:`run_campaign` runs ``launches`` launches (:mod:`bench.launch`), frame by frame, then the
error budget (:mod:`bench.budget`) if asked, and returns a :class:`CampaignResult`; nothing is
written but, with ``frames_dir``, the DN frames. :meth:`CampaignResult.save` writes into a folder:

- ``frames.csv`` (every frame), ``campaign.json`` (the statistics, the paper's table, the budget);
- ``table.toml``: the measured σ table (exact solver) that ``avubench fit-table`` reads
  (:meth:`LaunchStatistics.table_toml`);
- with the budget: ``budget.csv``, ``budget_frames.csv``, ``sensitivities.csv`` (the budget's
  tables, :meth:`BudgetResult.table_files`);
- ``report.html``, the self-contained report (:meth:`CampaignResult.report_html`).

With ``frames_dir`` the campaign writes there, as it runs, ``frames/`` (every DN frame, 16-bit
PNG), ``launch.csv`` and ``bench.toml``: a launch folder that ``avubench replay`` reads
(:mod:`bench.studies.launch_folder`). ``avubench campaign`` and ``avubench demo`` both run it; its
tables (:meth:`LaunchStatistics.table`, :meth:`BudgetResult.table`) the CLI prints and the report
renders. Angles in arcsec, or у.е. where named.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from avubench.bench.config import BenchConfig
from avubench.bench.limits import check_count
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.studies.budget import BudgetResult
from avubench.bench.studies.launch import LaunchStatistics
from avubench.bench.studies.uncertainty import MountingResult, uncertainty_json, uncertainty_tables
from avubench.pipeline.plugins import Plugin

__all__ = ["CampaignResult", "run_campaign"]


@dataclass(frozen=True)
class CampaignResult(Result):
    """A campaign: the launches' statistics, every frame's row, the budget (unless skipped), the
    machine, the first frame's previews for the report ((title, PNG bytes) pairs) and the
    protocol's frames per launch (for ``table.toml``); ``frames_dir``: the launch folder its frames
    were written into (``None``: none were), which :meth:`files` carries."""

    statistics: LaunchStatistics
    rows: tuple[dict[str, Any], ...]
    budget: BudgetResult | None
    machine: str
    frames_per_launch: int
    previews: tuple[tuple[str, bytes], ...] = ()
    #: α̂, γ̂ with their GUM uncertainty, by solver (:mod:`avubench.bench.studies.uncertainty`).
    results: dict[str, MountingResult] = field(default_factory=dict)
    frames_dir: str | None = None

    def to_json(self) -> dict[str, Any]:
        """``campaign.json``: the statistics, the paper's table, the result α̂, γ̂ ± U (exact solver:
        ``result``; by solver: ``results``) and its ``uncertainty_budget``, the machine and the budget."""
        out = {**self.statistics.to_json(), **uncertainty_json(self.results), "machine": self.machine}
        return out | ({"budget": self.budget.to_json()} if self.budget is not None else {})

    def tables(self) -> list[Table]:
        """The statistics beside the paper's table, the result and its uncertainty budget, then the
        budget's tables (where it ran)."""
        return [
            self.statistics.table(),
            *uncertainty_tables(self.results),
            *(self.budget.tables() if self.budget is not None else []),
        ]

    def files(self) -> dict[str, Any]:
        """``frames.csv``, the budget's CSV tables, ``report.html``, ``campaign.json``, ``table.toml``;
        with ``frames_dir``, its launch folder (``frames/``, ``launch.csv``, ``bench.toml``: moved in
        from inside the folder saved into, copied from elsewhere)."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.tables_io import csv_text
        from avubench.bench.studies.launch_folder import BENCH_TOML, LAUNCH_CSV

        carried = {}
        if self.frames_dir is not None:
            carried = {n: Path(self.frames_dir) / n for n in ("frames", LAUNCH_CSV, BENCH_TOML)}
        return {
            **carried,
            "frames.csv": csv_text(list(self.rows)),
            **(self.budget.table_files() if self.budget is not None else {}),
            "report.html": self.report_html(),
            "campaign.json": json_text(self.to_json()) + "\n",
            "table.toml": self.statistics.table_toml(self.frames_per_launch),
        }

    def report_html(self) -> str:
        """The campaign's report: the statistics beside the paper's table, the first frame's spot
        (zoomed, :func:`avubench.bench.output.preview.spot_previews`), α and γ over the frames of
        each launch, the distributions of their errors, and the error budget with its sensitivities."""
        from avubench.bench.output.report import html_table, img_html, page_html, previews_html
        from avubench.bench.studies.launch_plots import launch_figures

        stats, rows, budget = self.statistics, self.rows, self.budget
        ue = stats.ue_arcsec
        parts = [
            f"<h1>avubench campaign</h1><p>{stats.launches} launches, {stats.frames} frames; "
            f"1 у.е. = {ue:g}″; machine: {html.escape(self.machine)}</p>",
            html_table(stats.table(), "Stability, у.е."),
            *(html_table(t) for t in uncertainty_tables(self.results)),
        ]
        parts.append(previews_html("The spot", self.previews))
        for title, uri in launch_figures(rows):
            parts.append(img_html(title, uri))
        if budget is not None:
            parts += budget.report_parts()
        return page_html("avubench campaign", parts)


def run_campaign(
    bench: BenchConfig,
    launches: int,
    method: str | Plugin = "mle",
    budget: bool = False,
    progress: Progress | None = None,
    frames_dir: str | Path | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> CampaignResult:
    """Run the campaign (module docstring) and return it; :meth:`CampaignResult.save` writes its files.

    ``budget``: also run the error budget (about 20 short runs). ``frames_dir``: write the DN
    frames, ``launch.csv`` and ``bench.toml`` there (a launch folder). ``progress`` hears of each
    frame, stage ``"campaign"``, then of the budget's (``"budget"``). Each launch and each budget
    run is one task on ``workers`` local processes (1: one after another in this process) or at
    ``scheduler`` (:mod:`avubench.bench.studies.cluster`); the results are the same.
    """
    from avubench.bench.output.files import ensure_dir
    from avubench.bench.studies.budget import error_budget
    from avubench.bench.studies.cluster import Tasks
    from avubench.bench.studies.launch import launch_statistics, plan_launch, run_launch
    from avubench.bench.studies.launch_folder import write_launch_folder
    from avubench.bench.studies.uncertainty import mounting_results

    check_count("launches", launches)
    if frames_dir is not None:  # a launch folder's files go into a campaign's folder only
        from avubench.bench.output.folders import check_folder
        from avubench.bench.studies.launch_folder import BENCH_TOML, LAUNCH_CSV

        check_folder(frames_dir, "campaign", replace=False, ignore=("frames", LAUNCH_CSV, BENCH_TOML))
    plans = [plan_launch(bench, k) for k in range(launches)]
    step = counter(progress, "campaign", sum(map(len, plans)))

    def done(run: Any) -> None:
        for _ in run.rows:
            step()

    with Tasks(workers, scheduler) as tasks:
        save_to = None
        if frames_dir is not None:
            save_to = str(
                ensure_dir(Path(frames_dir) / "frames").parent.resolve()
            )  # absolute, for any worker
        jobs = [(bench, plan, method, save_to, k == 0) for k, plan in enumerate(plans)]  # previews: frame 0
        per_launch = tasks.map(run_launch, jobs, done)
        result_budget = error_budget(bench, method, progress, tasks) if budget else None
    rows = [r for run in per_launch for r in run.rows]
    if frames_dir is not None:
        write_launch_folder(frames_dir, bench, [d for plan in plans for d in plan])
    c = bench.campaign
    return CampaignResult(
        launch_statistics(rows, c.ue_arcsec),
        tuple(rows),
        result_budget,
        machine_description(),
        c.segments * c.frames_per_segment,
        per_launch[0].previews,
        mounting_results(rows, bench, result_budget.sensitivities if result_budget else None),
        None if frames_dir is None else str(Path(frames_dir).absolute()),
    )
