"""The comparison: the autocollimation method against the legacy star-simulator stand (METHOD.md §9).

The same ПО, camera and sensor, on the same bench: ``launches`` launches of the paper's protocol
(:mod:`avubench.bench.studies.launch`), every frame rendered and measured, against ``draws`` draws
of the stand's simulators' alignment (:mod:`avubench.bench.studies.legacy`). Autocollimation's
errors are per launch (its result is the launch mean), the stand's per draw; the roll β is
not observable by autocollimation at one attitude; beside the stand's β stands self-calibration's
σ(β_f), predicted from the Fisher information of its plan (:func:`selfcal_beta_sigma`).
:func:`run_compare` returns a :class:`CompareResult`, whose ``save(dir)`` writes
``autocollimation_frames.csv``, ``legacy_stand_draws.csv``, ``compare.json`` and the
self-contained ``compare.html``. Arcseconds, and у.е. where named.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.limits import check_count
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table, interval_text
from avubench.bench.studies.launch import (
    LaunchStatistics,
    launch_means,
    launch_statistics,
    plan_launch,
    run_frame,
)
from avubench.bench.studies.legacy import ErrorStatistics, StandResult, stand_monte_carlo
from avubench.pipeline.plugins import Plugin

__all__ = ["CompareResult", "run_compare", "selfcal_beta_sigma"]

ANGLES = ("alpha", "gamma", "beta")


@dataclass(frozen=True)
class CompareResult(Result):
    """Both methods' errors against truth: autocollimation per launch (exact solver, and the paper
    solver's beside it), the stand per draw; ``rows`` and ``stand.rows`` are their frames and draws."""

    launches: int
    errors: dict[str, ErrorStatistics]
    errors_paper_solver: dict[str, ErrorStatistics]
    statistics: LaunchStatistics
    stand: StandResult
    ue_arcsec: float
    machine: str
    rows: tuple[dict[str, Any], ...]
    instruments: int = 1
    #: self-calibration's σ of β_f on this bench, predicted from the Fisher information of its plan
    #: (:func:`avubench.bench.studies.selfcal.plan_selfcal`), arcsec: nothing is rendered for it.
    selfcal_beta_f_sigma_arcsec: float | None = None

    def to_json(self) -> dict[str, Any]:
        """``compare.json``: ``autocollimation``, ``legacy_stand``, ``ue_arcsec`` and ``machine``."""
        return {
            "autocollimation": {
                "launches": self.launches,
                "instruments": self.instruments,
                "errors": {a: e.to_json() for a, e in self.errors.items()} | {"beta": None},
                "errors_paper_solver": {a: e.to_json() for a, e in self.errors_paper_solver.items()},
                "statistics": self.statistics.to_json(),
                "sees_beta": False,
            },
            "legacy_stand": {
                "draws": self.stand.draws,
                "errors": {a: e.to_json() for a, e in self.stand.errors.items()},
                "sees_beta": True,
            },
            "selfcal": {"beta_f_sigma_arcsec": self.selfcal_beta_f_sigma_arcsec, "predicted": True},
            "ue_arcsec": self.ue_arcsec,
            "machine": self.machine,
        }

    def table(self) -> Table:
        """RMS, mean, σ with its 95 % interval (χ², :meth:`ErrorStatistics.ci95_arcsec`), max |error|
        and the limiting error |mean| + 3σ of both methods per angle, у.е."""
        ue = self.ue_arcsec
        rows: list[tuple[Any, ...]] = []
        per = f"per launch, {self.instruments} instrument{'s' if self.instruments > 1 else ''}"
        for name, errors in (
            (f"autocollimation (exact solver, {per})", self.errors),
            ("legacy stand (per draw)", self.stand.errors),
        ):
            for ang in ANGLES:
                e = errors.get(ang)
                if e is None:
                    rows.append((name, ang, None, None, None, None, None, None, "not observable"))
                else:
                    ci = interval_text(e.ci95_arcsec(), ue)
                    rows.append((name, ang, e.rms_arcsec / ue, e.mean_arcsec / ue, e.sigma_arcsec / ue, ci,
                                 e.max_abs_arcsec / ue, e.limit_arcsec / ue, ""))  # fmt: skip
        if self.selfcal_beta_f_sigma_arcsec is not None:
            fisher = "σ(β_f) predicted from the Fisher information, not rendered"
            sigma = self.selfcal_beta_f_sigma_arcsec / ue
            rows.append(
                ("self-calibration (avubench selfcal)", "beta", None, None, sigma, None, None, None, fisher)
            )
        shared = self.instruments > 1 and self.launches > 1
        n_auto, n_stand = self.errors["alpha"].sigma_dof + 1, self.stand.errors["alpha"].sigma_dof + 1
        note = (
            "95 % intervals of σ by χ² with n − 1 degrees of freedom, each error taken as an independent "
            f"draw: autocollimation's {n_auto} launches, {n_auto - 1} dof"
            + (" (a launch shares its instrument's fixed errors with the others of that instrument, "
               "so the interval is too narrow where those dominate)" if shared else "")
            + f"; the stand's {n_stand} draws, {n_stand - 1} dof"
        )  # fmt: skip
        return Table.of(
            f"error against truth, у.е. (1 у.е. = {ue:g}″; limiting error = |mean| + 3σ; "
            "the paper quotes a limiting error of 10…20 у.е. for the stand)",
            ("method", "angle", "RMS", "mean", "σ", "σ's 95 % interval", "max |error|", "limiting", "note"),
            rows,
            note=note,
        )

    def tables(self) -> list[Table]:
        """:meth:`table`."""
        return [self.table()]

    def files(self) -> dict[str, Any]:
        """The autocollimation frames' and the stand's draws' CSV, ``compare.json``, ``compare.html``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.tables_io import csv_text

        return {
            "autocollimation_frames.csv": csv_text(list(self.rows)),
            "legacy_stand_draws.csv": csv_text(list(self.stand.rows)),
            "compare.json": json_text(self.to_json()) + "\n",
            "compare.html": self.report_html(),
        }

    def report_html(self) -> str:
        """The comparison's page: its table, and the errors of the autocollimation frames and launches
        and of the stand's draws side by side. Errors against truth, у.е."""
        from avubench.bench.output.report import figure_uri, html_table, img_html, page_html, pyplot

        result = self
        plt = pyplot()
        ue = result.ue_arcsec
        auto_rows, stand_rows = result.rows, result.stand.rows
        fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
        for ax, (ang, sym) in zip(axes, (("alpha", "α"), ("gamma", "γ"), ("beta", "β")), strict=True):
            data, labels, colours = [], [], []
            if ang != "beta":
                frames = np.array([r[f"exact_{ang}_error_arcsec"] for r in auto_rows], dtype=float) / ue
                data += [
                    frames[np.isfinite(frames)],
                    launch_means(list(auto_rows), f"exact_{ang}_error_arcsec") / ue,
                ]
                labels += ["autocoll.\nframes", "autocoll.\nlaunches"]
                colours += ["C0", "C0"]
            else:
                ax.text(0.27, 0.5, "autocollimation:\nnot observable", transform=ax.transAxes, ha="center",
                        va="center", fontsize=8, color="C0")  # fmt: skip
            data.append(np.array([r[f"{ang}_error_arcsec"] for r in stand_rows], dtype=float) / ue)
            labels.append("legacy\nstand")
            colours.append("C1")
            pos = np.arange(len(data)) + (1 if ang == "beta" else 0)
            parts_ = ax.violinplot(data, positions=pos, showmedians=True, widths=0.8)
            for body, c in zip(parts_["bodies"], colours, strict=True):
                body.set_facecolor(c)
                body.set_alpha(0.6)
            for key in ("cmedians", "cmins", "cmaxes", "cbars"):
                parts_[key].set_color("k")
                parts_[key].set_linewidth(0.8)
            for k, (d, c) in enumerate(zip(data, colours, strict=True)):
                ax.plot(pos[k] + np.random.default_rng(k).uniform(-0.12, 0.12, len(d)), d, ".", ms=3, color=c)
            ax.set_xticks(pos, labels, fontsize=8)
            ax.set_xlim(-0.6, 2.6)
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set_title(f"{sym} error (own scale)")
        axes[0].set_ylabel(f"error against truth, у.е. (1 у.е. = {ue:g}″)")
        parts = [
            "<h1>avubench: autocollimation against the legacy stand</h1>",
            f"<p>The same ПО, camera and sensor. Autocollimation: {result.launches} launches of the paper's "
            f"protocol; the legacy stand: {result.stand.draws} draws of its simulators' alignment. "
            f"1 у.е. = {ue:g}″; machine: {html.escape(result.machine)}</p>",
            html_table(result.table(), "Errors against truth, у.е."),
            img_html("error distributions side by side", figure_uri(fig)),
        ]
        return page_html("avubench compare", parts)


def selfcal_beta_sigma(bench: BenchConfig) -> float | None:
    """Self-calibration's expected σ of β_f (arcsec) on ``bench``: its ``[selfcal]`` plan, β_f added to
    what it estimates if need be, from the Fisher information at the nominal values (cheap: the lit
    field and the Jacobian of the analytic chain, no frame rendered); ``None`` where β_f is not
    identifiable there."""
    from avubench.bench.studies.selfcal import plan_selfcal

    est = bench.selfcal.estimate
    if "beta_f" not in est:
        bench = bench.with_values({"selfcal.estimate": [*est, "beta_f"]})
    return plan_selfcal(bench).expected.sigma["beta_f"]


def run_compare(
    bench: BenchConfig,
    launches: int = 3,
    draws: int | None = None,
    method: str | Plugin = "mle",
    progress: Progress | None = None,
    instruments: int = 1,
) -> CompareResult:
    """Run both methods on ``bench`` (module docstring); nothing is written (:meth:`CompareResult.save`).

    ``instruments`` autocollimation trials of ``launches`` launches each: every instrument has its
    own fixed errors (passport, bores, sensors' zero, scale, harmonic), so the errors over all
    their launches are the method's accuracy, as the stand's ``draws`` (default ``legacy.draws``)
    are its."""

    check_count("launches", launches)
    check_count("instruments", instruments)
    if draws is not None:
        check_count("draws", draws, limit="compare_draws")
    plans = [d for i in range(instruments) for k in range(launches) for d in plan_launch(bench, k, i)]
    step = counter(progress, "autocollimation", len(plans))
    rows = []
    for d in plans:
        rows.append(run_frame(bench, d, method))
        step()
    stand = stand_monte_carlo(bench, draws, method, progress)

    def launch_errors(solver: str) -> dict[str, ErrorStatistics]:
        return {a: ErrorStatistics.of(launch_means(rows, f"{solver}_{a}_error_arcsec")) for a in ANGLES[:2]}

    return CompareResult(
        launches=launches,
        errors=launch_errors("exact"),
        errors_paper_solver=launch_errors("paper"),
        statistics=launch_statistics([r for r in rows if r["instrument"] == 0], bench.campaign.ue_arcsec),
        stand=stand,
        ue_arcsec=bench.campaign.ue_arcsec,
        machine=machine_description(),
        rows=tuple(rows),
        instruments=instruments,
        selfcal_beta_f_sigma_arcsec=selfcal_beta_sigma(bench),
    )
