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
``campaign/report.html`` in ``--out`` (:func:`bench.campaign.run_campaign`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rich.progress import Progress

from avubench.bench.config import BenchConfig
from avubench.bench.output.files import ensure_dir
from avubench.bench.output.machine import machine_description
from avubench.bench.output.tables import print_kv, print_rows
from avubench.bench.studies.campaign import PROGRESS_COLUMNS, print_budget, print_campaign, run_campaign
from avubench.bench.studies.render_job import render_to_files
from avubench.optics.units import ARCSEC
from avubench.pipeline.images import load_image
from avubench.pipeline.measure import measure
from avubench.pipeline.solve import gimbal_deg, solve_spot

__all__ = ["DEMO_CAMPAIGN", "DEMO_LAUNCHES", "DEMO_OFFSETS_ARCSEC", "demo_report", "run_demo"]

#: Offsets from the design attitude, arcsec on φ, ψ and θ at once, that show the
#: paper solver's method error (METHOD.md §6).
DEMO_OFFSETS_ARCSEC = (300.0, 1000.0)

#: The demo's campaign: launches, and the bench keys that shorten the protocol and the budget.
DEMO_LAUNCHES = 2
DEMO_CAMPAIGN = ("campaign.frames_per_segment=5", "budget.launches=2", "budget.frames_per_segment=3")


def demo_report(bench: BenchConfig, out_dir: str | Path, bar: Any = None) -> dict[str, Any]:
    """Render the demo's frames and its campaign into ``out_dir``; its results as a JSON-ready dict.

    ``bar`` is a rich ``Progress`` for the campaign (``None``: none shown).
    """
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
        measured = (rend["centroid_x_px"], rend["centroid_y_px"])
        dn = load_image(out / rec["files"]["dn_exr"])
        inst = bench.instrument(g)
        m = measure(dn.data, inst, "mle", (truth["spot_x_px"], truth["spot_y_px"]))
        cases.append(
            {
                "case": label,
                "gimbal": gimbal_deg(g),
                "files": rec["files"],
                "analytic_spot_px": [truth["spot_x_px"], truth["spot_y_px"]],
                "rendered_centroid_px": list(measured),
                "render_seconds": rec["timing"]["render_s"],
                "mitsuba_variant": rend["mitsuba_variant"],
                "from_analytic_spot": solve_spot(inst, (truth["spot_x_px"], truth["spot_y_px"])).to_dict(),
                "from_rendered_centroid": solve_spot(inst, measured).to_dict(),
                "dn_centroid_px": [m.centroid.x, m.centroid.y] if m.centroid else None,
                "dn_flags": list(m.flags),
                "from_dn_frame": m.solution.to_dict() if m.solution else None,
            }
        )
    short = bench.with_overrides(list(DEMO_CAMPAIGN))
    campaign = run_campaign(short, DEMO_LAUNCHES, out / "campaign", bar=bar)
    return {
        "campaign": campaign,
        "campaign_report": str(out / "campaign" / "report.html"),
        "bench": bench.origin,
        "out_dir": str(out),
        "machine": machine_description(),
        "design_attitude": gimbal_deg(design),
        "truth_alpha_arcsec": bench.mounting.alpha_arcsec,
        "truth_gamma_arcsec": bench.mounting.gamma_arcsec,
        "cases": cases,
    }


def run_demo(bench: BenchConfig, out_dir: str | Path, as_json: bool = False) -> None:
    """Run the demo and print it as tables, or as JSON."""
    with Progress(*PROGRESS_COLUMNS, transient=True, disable=as_json) as bar:
        rep = demo_report(bench, out_dir, bar)
    if as_json:
        print(json.dumps(rep, indent=2, ensure_ascii=False))
        return
    print_kv(
        f"avubench demo — bench '{rep['bench']}', frames in {rep['out_dir']}",
        {
            "truth α, arcsec": rep["truth_alpha_arcsec"],
            "truth γ, arcsec": rep["truth_gamma_arcsec"],
            **{f"design {k}": v for k, v in rep["design_attitude"].items()},
        },
    )
    spots, errors = [], []
    for c in rep["cases"]:
        (ax, ay), (rx, ry) = c["analytic_spot_px"], c["rendered_centroid_px"]
        spots.append((c["case"], c["files"]["irradiance_exr"], ax, ay, rx - ax, ry - ay, c["render_seconds"]))
        for source in ("from_analytic_spot", "from_rendered_centroid", "from_dn_frame"):
            if c[source] is None:
                continue
            sol = c[source]["solutions"]
            errors.append(
                (
                    c["case"],
                    source.replace("from_", "").replace("_", " "),
                    sol["paper"]["alpha_error_arcsec"],
                    sol["paper"]["gamma_error_arcsec"],
                    sol["exact"]["alpha_error_arcsec"],
                    sol["exact"]["gamma_error_arcsec"],
                )
            )
    print_rows(
        f"rendered frames (Mitsuba {rep['cases'][0]['mitsuba_variant']}):"
        " centre of mass minus analytic spot, px",
        ("attitude", "frame", "analytic x_px", "analytic y_px", "Δx", "Δy", "render s"),
        spots,
    )
    print_rows(
        "α/γ solved from the spot, errors against truth, arcsec",
        ("attitude", "spot", "paper Δα", "paper Δγ", "exact Δα", "exact Δγ"),
        errors,
    )
    print_campaign(rep["campaign"], Path(rep["campaign_report"]).parent)
    print_budget(rep["campaign"]["budget"])
    print(f"campaign report: {rep['campaign_report']}")
    print(f"machine: {rep['machine']}")
