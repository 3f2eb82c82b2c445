"""The comparison: the autocollimation method against the legacy star-simulator stand (METHOD.md §9).

The same ПО, camera and sensor, on the same bench: ``launches`` launches of the seed's protocol
(:mod:`avubench.bench.studies.launch`), every frame rendered and measured, against ``draws`` draws
of the stand's simulators' alignment (:mod:`avubench.bench.studies.legacy`). Autocollimation's
errors are per launch (its result is the launch mean), the stand's per draw; the roll β is
not observable by autocollimation at one attitude; beside the stand's β stands self-calibration's
σ(β_f), predicted from the Fisher information of its plan (:func:`selfcal_beta_sigma`).
:func:`run_compare` writes into its folder
``autocollimation_frames.csv``, ``legacy_stand_draws.csv``, ``compare.json`` and the
self-contained ``compare.html``. Arcseconds, and у.е. where named.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from avubench.bench.config import BenchConfig
from avubench.bench.limits import check_count
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.table import Table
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
class CompareResult:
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
        """RMS, mean, max |error| and the limiting error |mean| + 3σ of both methods per angle, у.е."""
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
                    rows.append((name, ang, None, None, None, None, "not observable"))
                else:
                    vals = (e.rms_arcsec, e.mean_arcsec, e.max_abs_arcsec, e.limit_arcsec)
                    rows.append((name, ang, *(v / ue for v in vals), ""))
        if self.selfcal_beta_f_sigma_arcsec is not None:
            note = "σ(β_f) predicted from the Fisher information, not rendered"
            sigma = self.selfcal_beta_f_sigma_arcsec / ue
            rows.append(("self-calibration (avubench selfcal)", "beta", sigma, None, None, None, note))
        return Table.of(
            f"error against truth, у.е. (1 у.е. = {ue:g}″; limiting error = |mean| + 3σ; "
            "the seed quotes a limiting error of 10…20 у.е. for the stand)",
            ("method", "angle", "RMS", "mean", "max |error|", "limiting", "note"),
            rows,
        )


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
    out_dir: str | Path,
    launches: int = 3,
    draws: int | None = None,
    method: str | Plugin = "mle",
    progress: Progress | None = None,
    instruments: int = 1,
) -> CompareResult:
    """Run both methods on ``bench`` and write the comparison's files into ``out_dir`` (module docstring).

    ``instruments`` autocollimation trials of ``launches`` launches each: every instrument has its
    own fixed errors (passport, bores, sensors' zero, scale, harmonic), so the errors over all
    their launches are the method's accuracy, as the stand's draws are its."""
    from avubench.bench.output.files import ensure_dir, write_json
    from avubench.bench.output.report import compare_report
    from avubench.bench.output.tables_io import write_rows_csv

    check_count("launches", launches)
    check_count("instruments", instruments)
    if draws is not None:
        check_count("compare_draws", draws)
    out = ensure_dir(out_dir)
    plans = [d for i in range(instruments) for k in range(launches) for d in plan_launch(bench, k, i)]
    step = counter(progress, "autocollimation", len(plans))
    rows = []
    for d in plans:
        rows.append(run_frame(bench, d, method))
        step()
    stand = stand_monte_carlo(bench, draws, method, progress)
    write_rows_csv(rows, out / "autocollimation_frames.csv")
    write_rows_csv(list(stand.rows), out / "legacy_stand_draws.csv")

    def launch_errors(solver: str) -> dict[str, ErrorStatistics]:
        return {a: ErrorStatistics.of(launch_means(rows, f"{solver}_{a}_error_arcsec")) for a in ANGLES[:2]}

    result = CompareResult(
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
    write_json(out / "compare.json", result.to_json())
    compare_report(out / "compare.html", result)
    return result
