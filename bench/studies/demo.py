"""``avubench demo``: the main job on a bench, end to end.

At the bench's attitude and at two attitudes off the design autocollimation attitude, it
renders the CCD frame with Mitsuba 3 and turns it into a DN frame through the detector models,
and solves α, γ with both solvers (METHOD.md §5–§7) from three spots:

- the analytic spot, which shows the paper solver's method error off the design attitude,
  and the exact solver without it;
- the centre of mass of the rendered irradiance: the optics' own effects (the S-curve of a
  sharp spot, vignetting with defocus);
- the image pipeline's Poisson maximum-likelihood centroid of the DN frame: the detector's
  noise and patterns on top.

Then it runs a short campaign of the paper's protocol (:data:`DEMO_LAUNCHES` launches, shortened
by :data:`DEMO_CAMPAIGN`) with its error budget
(:func:`avubench.bench.studies.campaign.run_campaign`). It returns a :class:`DemoResult`, whose
tables the CLI prints; its ``save(dir)`` writes each frame's files and the campaign's into
``campaign/`` (its report ``campaign/report.html``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress
from avubench.bench.output.records import Record
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.studies.campaign import CampaignResult, run_campaign
from avubench.bench.studies.render_job import RenderResult, run_render
from avubench.optics.units import ARCSEC
from avubench.pipeline.measure import measure
from avubench.pipeline.solve import SpotSolution, gimbal_deg, solve_spot

__all__ = ["DEMO_CAMPAIGN", "DEMO_LAUNCHES", "DEMO_OFFSETS_ARCSEC", "DemoCase", "DemoResult", "run_demo"]

#: Offsets from the design attitude, arcsec on φ, ψ and θ at once, that show the
#: paper solver's method error (METHOD.md §6).
DEMO_OFFSETS_ARCSEC = (300.0, 1000.0)

#: The demo's campaign: launches, and the bench values that shorten the protocol and the budget.
DEMO_LAUNCHES = 2
DEMO_CAMPAIGN = {"campaign.frames_per_segment": 5, "budget.launches": 2, "budget.frames_per_segment": 3}

#: The three spots α, γ are solved from, by their JSON names.
SPOTS = ("from_analytic_spot", "from_rendered_centroid", "from_dn_frame")


@dataclass(frozen=True)
class DemoCase(Record):
    """One attitude of the demo: its frame's files, the spots found, and α, γ solved from each."""

    case: str
    gimbal: dict[str, float]
    files: dict[str, str]
    analytic_spot_px: tuple[float, float]
    rendered_centroid_px: tuple[float, float]
    render_seconds: float
    mitsuba_variant: str
    from_analytic_spot: SpotSolution
    from_rendered_centroid: SpotSolution
    dn_centroid_px: tuple[float, float] | None
    dn_flags: tuple[str, ...]
    from_dn_frame: SpotSolution | None


@dataclass(frozen=True)
class DemoResult(Result):
    """The demo: its cases, its short campaign, where its files are saved (``out_dir``,
    ``campaign_report``: empty until :meth:`located`), the machine, the truth, and each case's
    rendered frame (``renders``, not in the JSON)."""

    JSON_SKIP: ClassVar[tuple[str, ...]] = ("renders",)

    campaign: CampaignResult
    campaign_report: str
    bench: str
    out_dir: str
    machine: str
    design_attitude: dict[str, float]
    truth_alpha_arcsec: float
    truth_gamma_arcsec: float
    cases: tuple[DemoCase, ...]
    renders: tuple[RenderResult, ...] = field(default=(), repr=False)

    def located(self, folder: str | Path) -> DemoResult:
        """The same demo, saying that its files are in ``folder`` (``out_dir``, ``campaign_report``)."""
        out = Path(folder)
        return dataclasses.replace(
            self, out_dir=str(out), campaign_report=str(out / "campaign" / "report.html")
        )

    def tables(self) -> list[Table]:
        """The frames, the solutions, then the campaign's tables."""
        return [self.frames_table(), self.solutions_table(), *self.campaign.tables()]

    def files(self) -> dict[str, Any]:
        """Each case's frame files (:meth:`RenderResult.files`) and the campaign's in ``campaign/``."""
        out: dict[str, Any] = {}
        for r in self.renders:
            out |= r.files()
        return out | {"campaign": self.campaign.files()}

    def frames_table(self) -> Table:
        """Each frame's analytic spot and its rendered centre of mass minus it, px; render time, s."""
        rows = []
        for c in self.cases:
            (ax, ay), (rx, ry) = c.analytic_spot_px, c.rendered_centroid_px
            rows.append((c.case, c.files["irradiance_exr"], ax, ay, rx - ax, ry - ay, c.render_seconds))
        return Table.of(
            f"rendered frames (Mitsuba {self.cases[0].mitsuba_variant}):"
            " centre of mass minus analytic spot, px",
            ("attitude", "frame", "analytic x_px", "analytic y_px", "Δx", "Δy", "render s"),
            rows,
        )

    def solutions_table(self) -> Table:
        """α, γ errors against truth by both solvers from each spot of each case, arcsec."""
        rows = []
        for c in self.cases:
            for name in SPOTS:
                sol: SpotSolution | None = getattr(c, name)
                if sol is None:
                    continue
                p, e = sol.solutions["paper"], sol.solutions["exact"]
                rows.append((c.case, name.replace("from_", "").replace("_", " "), p.alpha_error_arcsec,
                             p.gamma_error_arcsec, e.alpha_error_arcsec, e.gamma_error_arcsec))  # fmt: skip
        return Table.of(
            "α/γ solved from the spot, errors against truth, arcsec",
            ("attitude", "spot", "paper Δα", "paper Δγ", "exact Δα", "exact Δγ"),
            rows,
        )


def run_demo(bench: BenchConfig, progress: Progress | None = None) -> DemoResult:
    """Render the demo's frames and run its campaign (module docstring); nothing is written
    (:meth:`DemoResult.save`; :meth:`DemoResult.located` says where)."""
    design = bench.design_gimbal()
    attitudes = [("bench attitude", bench.gimbal_angles())] + [
        (f"design + {o:g}″ on φ, ψ, θ", design.offset(o * ARCSEC, o * ARCSEC, o * ARCSEC))
        for o in DEMO_OFFSETS_ARCSEC
    ]
    cases, renders = [], []
    for k, (label, g) in enumerate(attitudes):
        rec = run_render(bench, f"frame_{k:04d}", gimbal=g, seed=bench.render.seed + k)
        renders.append(rec)
        truth, rend = rec.truth, rec.render
        analytic = (truth["spot_x_px"], truth["spot_y_px"])
        measured = (rend["centroid_x_px"], rend["centroid_y_px"])
        inst = bench.instrument(g)
        m = measure(rec.dn.astype(np.float64), inst, "mle", analytic)
        cases.append(
            DemoCase(
                case=label,
                gimbal=gimbal_deg(g),
                files=rec.file_names,
                analytic_spot_px=analytic,
                rendered_centroid_px=measured,
                render_seconds=rec.timing["render_s"],
                mitsuba_variant=rend["mitsuba_variant"],
                from_analytic_spot=solve_spot(inst, analytic),
                from_rendered_centroid=solve_spot(inst, measured),
                dn_centroid_px=(m.centroid.x, m.centroid.y) if m.centroid else None,
                dn_flags=tuple(m.flags),
                from_dn_frame=m.solution,
            )
        )
    short = bench.with_values(DEMO_CAMPAIGN)
    campaign = run_campaign(short, DEMO_LAUNCHES, budget=True, progress=progress)
    return DemoResult(
        campaign=campaign,
        campaign_report="",
        bench=bench.origin,
        out_dir="",
        machine=machine_description(),
        design_attitude=gimbal_deg(design),
        truth_alpha_arcsec=bench.mounting.alpha_arcsec,
        truth_gamma_arcsec=bench.mounting.gamma_arcsec,
        cases=tuple(cases),
        renders=tuple(renders),
    )
