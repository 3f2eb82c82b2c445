"""``avubench demo``: the main job on a bench.

For now the analytic chain end to end (METHOD.md §5–§7): the design autocollimation
attitude, the predicted spot at the bench's attitude and at two attitudes off it, α/γ
solved back from each spot by both solvers, and a check that the Mitsuba renderer runs.
"""

from __future__ import annotations

import json
from typing import Any

from bench.analysis import gimbal_deg, solve_spot
from bench.config import BenchConfig
from bench.machine import machine_description
from bench.tables import print_kv, print_rows
from optics.forward import predict_spot
from optics.units import ARCSEC

__all__ = ["demo_report", "run_demo"]

#: Offsets from the design attitude, arcsec on φ, ψ and θ at once, that show the
#: paper solver's method error (METHOD.md §6).
DEMO_OFFSETS_ARCSEC = (300.0, 1000.0)


def demo_report(bench: BenchConfig, render: bool = True) -> dict[str, Any]:
    """The demo's results as a JSON-ready dict."""
    geom, cam, ret = bench.geometry(), bench.camera_model(), bench.reticle_m()
    design = bench.design_gimbal()
    attitudes = [("bench attitude", bench.gimbal_angles())] + [
        (f"design + {o:g}″ on φ, ψ, θ", design.offset(o * ARCSEC, o * ARCSEC, o * ARCSEC))
        for o in DEMO_OFFSETS_ARCSEC
    ]
    cases = []
    for label, g in attitudes:
        spot = predict_spot(geom, g, cam, ret).spot_px
        sol = solve_spot(bench, spot, gimbal=g)
        cases.append({"case": label, "gimbal": gimbal_deg(g), **sol})
    report: dict[str, Any] = {
        "bench": bench.origin,
        "design_attitude": gimbal_deg(design),
        "truth_alpha_arcsec": bench.mounting.alpha_arcsec,
        "truth_gamma_arcsec": bench.mounting.gamma_arcsec,
        "cases": cases,
    }
    if render:
        from scenes.variant import render_check

        variant, seconds = render_check()
        report["renderer"] = {
            "variant": variant,
            "check_seconds": seconds,
            "machine": machine_description(),
        }
    return report


def run_demo(bench: BenchConfig, as_json: bool = False) -> None:
    """Print the demo as tables, or as JSON."""
    rep = demo_report(bench)
    if as_json:
        print(json.dumps(rep, indent=2, ensure_ascii=False))
        return
    print_kv(
        f"avubench demo — analytic autocollimation chain on bench '{rep['bench']}'",
        {
            "truth α, arcsec": rep["truth_alpha_arcsec"],
            "truth γ, arcsec": rep["truth_gamma_arcsec"],
            **{f"design {k}": v for k, v in rep["design_attitude"].items()},
        },
    )
    rows = []
    for c in rep["cases"]:
        p, e = c["solutions"]["paper"], c["solutions"]["exact"]
        rows.append(
            (
                c["case"],
                c["spot_x_px"],
                c["spot_y_px"],
                p["alpha_error_arcsec"],
                p["gamma_error_arcsec"],
                e["alpha_error_arcsec"],
                e["gamma_error_arcsec"],
            )
        )
    print_rows(
        "spot predicted, then α/γ solved back from it (errors against truth, arcsec)",
        ("attitude", "spot x_px", "spot y_px", "paper Δα", "paper Δγ", "exact Δα", "exact Δγ"),
        rows,
    )
    r = rep["renderer"]
    print(
        f"renderer: Mitsuba {r['variant']} ran its check frame in {r['check_seconds']:.2f} s"
        f" on {r['machine']}"
    )
