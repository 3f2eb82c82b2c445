"""The analytic chain as reports: predict a spot, solve α/γ from one (METHOD.md §5–§7).

Each function returns a plain JSON-ready dict whose keys carry their units; the CLI
prints it as a table or as JSON.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.truth import truth_record
from avubench.optics.forward import predict_spot
from avubench.optics.geometry import design_attitude
from avubench.optics.solvers import method_error
from avubench.optics.units import ARCSEC, DEG, to_arcsec
from avubench.pipeline.solve import gimbal_deg

__all__ = ["STUDY_OFFSETS_ARCSEC", "method_error_study", "predict"]


def predict(bench: BenchConfig) -> dict[str, Any]:
    """Design attitude, gimbal angles used, the paper solver's method error and the truth record."""
    geom = bench.geometry()
    design = bench.design_gimbal()
    g = bench.gimbal_angles()
    spot = predict_spot(geom, g, bench.camera_model(), bench.reticle_m())
    d_alpha, d_gamma = method_error(geom, g)
    return {
        "design_attitude": gimbal_deg(design),
        "gimbal": gimbal_deg(g),
        "gimbal_offset_from_design_arcsec": {
            "phi_arcsec": to_arcsec(g.phi - design.phi),
            "psi_arcsec": to_arcsec(g.psi - design.psi),
            "theta_arcsec": to_arcsec(g.theta - design.theta),
        },
        "paper_method_error_arcsec": {
            "alpha_arcsec": to_arcsec(d_alpha),
            "gamma_arcsec": to_arcsec(d_gamma),
        },
        "truth": truth_record(bench, g, spot),
    }


#: Gimbal offsets from the design attitude (φ, ψ, θ), arcsec, of the method-error study.
STUDY_OFFSETS_ARCSEC: dict[str, tuple[float, float, float]] = {
    "design": (0.0, 0.0, 0.0),
    "300″ on φ, ψ, θ": (300.0, 300.0, 300.0),
    "1000″ on φ, ψ, θ": (1000.0, 1000.0, 1000.0),
    "300″ on φ": (300.0, 0.0, 0.0),
    "300″ on ψ": (0.0, 300.0, 0.0),
    "300″ on θ": (0.0, 0.0, 300.0),
}


def method_error_study(bench: BenchConfig, draws: int = 200, seed: int = 20261213) -> dict[str, Any]:
    """The paper solver's method error over random nominal geometries (METHOD.md §6).

    Draws ``draws`` nominal mountings A ∈ [0°, 90°], h ∈ [−60°, 60°], β ∈ [−180°, 180°] from
    ``numpy.random.default_rng(seed)``; every other angle is the bench's. For each offset of
    :data:`STUDY_OFFSETS_ARCSEC` it reports quantiles of ``max(|Δα|, |Δγ|)``, arcsec, and the
    per-geometry errors themselves.
    """
    rng = np.random.default_rng(seed)
    base = bench.geometry()
    geoms = [
        dataclasses.replace(
            base,
            nominal_A=float(rng.uniform(0.0, 90.0)) * DEG,
            nominal_h=float(rng.uniform(-60.0, 60.0)) * DEG,
            nominal_beta=float(rng.uniform(-180.0, 180.0)) * DEG,
        )
        for _ in range(draws)
    ]
    designs = [design_attitude(g) for g in geoms]
    cases: dict[str, Any] = {}
    for label, off in STUDY_OFFSETS_ARCSEC.items():
        d = [o * ARCSEC for o in off]
        errs = np.array(
            [
                max(abs(to_arcsec(e)) for e in method_error(g, g0.offset(*d)))
                for g, g0 in zip(geoms, designs, strict=True)
            ]
        )
        q = np.percentile(errs, [0, 25, 50, 75, 100])
        cases[label] = {
            "offset_arcsec": list(off),
            **{k: float(v) for k, v in zip(("min", "q25", "median", "q75", "max"), q, strict=True)},
            "errors_arcsec": errs.tolist(),
        }
    return {"draws": draws, "seed": seed, "cases": cases}
