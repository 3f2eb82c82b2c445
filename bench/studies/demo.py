"""``avubench demo``: the main job on a bench, end to end.

At the bench's attitude and at two attitudes off the design autocollimation attitude, it
renders the CCD frame with Mitsuba 3 and turns it into a DN frame through the detector models
(files in ``--out``), and solves α, γ with both solvers (METHOD.md §5–§7) from three spots:

- the analytic spot, which shows the paper solver's method error off the design attitude,
  and the exact solver without it;
- the centre of mass of the rendered irradiance: the optics' own effects (the S-curve of a
  sharp spot, vignetting with defocus);
- the image pipeline's Poisson maximum-likelihood centroid of the DN frame, read back from
  its EXR: the detector's noise and patterns on top.

Then it runs a short campaign of the seed's protocol (:data:`DEMO_LAUNCHES` launches, shortened
by :data:`DEMO_CAMPAIGN`) with its error budget, and writes its report to
``campaign/report.html`` in ``--out`` (:func:`avubench.bench.studies.campaign.run_campaign`).
It returns a :class:`DemoResult`, whose tables the CLI prints.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from avubench.bench.config import BenchConfig
from avubench.bench.output.files import ensure_dir
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress
from avubench.bench.output.records import Record
from avubench.bench.output.table import Table
from avubench.bench.studies.campaign import CampaignResult, run_campaign
from avubench.bench.studies.render_job import render_to_files
from avubench.optics.units import ARCSEC
from avubench.pipeline.images import load_image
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
class DemoResult(Record):
    """The demo: its cases, its short campaign, where its files are, the machine and the truth."""

    campaign: CampaignResult
    campaign_report: str
    bench: str
    out_dir: str
    machine: str
    design_attitude: dict[str, float]
    truth_alpha_arcsec: float
    truth_gamma_arcsec: float
    cases: tuple[DemoCase, ...]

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


def run_demo(bench: BenchConfig, out_dir: str | Path, progress: Progress | None = None) -> DemoResult:
    """Render the demo's frames and run its campaign into ``out_dir`` (module docstring)."""
    out = ensure_dir(out_dir)
    design = bench.design_gimbal()
    attitudes = [("bench attitude", bench.gimbal_angles())] + [
        (f"design + {o:g}″ on φ, ψ, θ", design.offset(o * ARCSEC, o * ARCSEC, o * ARCSEC))
        for o in DEMO_OFFSETS_ARCSEC
    ]
    cases = []
    for k, (label, g) in enumerate(attitudes):
        rec = render_to_files(bench, out, f"frame_{k:04d}", gimbal=g, seed=bench.render.seed + k)
        truth, rend = rec["truth"], rec["render"]
        analytic = (truth["spot_x_px"], truth["spot_y_px"])
        measured = (rend["centroid_x_px"], rend["centroid_y_px"])
        dn = load_image(out / rec["files"]["dn_exr"])
        inst = bench.instrument(g)
        m = measure(dn.data, inst, "mle", analytic)
        cases.append(
            DemoCase(
                case=label,
                gimbal=gimbal_deg(g),
                files=rec["files"],
                analytic_spot_px=analytic,
                rendered_centroid_px=measured,
                render_seconds=rec["timing"]["render_s"],
                mitsuba_variant=rend["mitsuba_variant"],
                from_analytic_spot=solve_spot(inst, analytic),
                from_rendered_centroid=solve_spot(inst, measured),
                dn_centroid_px=(m.centroid.x, m.centroid.y) if m.centroid else None,
                dn_flags=tuple(m.flags),
                from_dn_frame=m.solution,
            )
        )
    short = bench.with_values(DEMO_CAMPAIGN)
    campaign = run_campaign(short, DEMO_LAUNCHES, out / "campaign", progress=progress)
    return DemoResult(
        campaign=campaign,
        campaign_report=str(out / "campaign" / "report.html"),
        bench=bench.origin,
        out_dir=str(out),
        machine=machine_description(),
        design_attitude=gimbal_deg(design),
        truth_alpha_arcsec=bench.mounting.alpha_arcsec,
        truth_gamma_arcsec=bench.mounting.gamma_arcsec,
        cases=tuple(cases),
    )
