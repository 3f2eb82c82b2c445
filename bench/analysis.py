"""The analytic chain as reports: predict a spot, solve α/γ from one (METHOD.md §5–§7).

Each function returns a plain JSON-ready dict whose keys carry their units; the CLI
prints it as a table or as JSON.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from bench.config import BenchConfig
from bench.truth import truth_record
from optics.forward import normal_from_spot, predict_spot
from optics.geometry import GimbalAngles, design_attitude
from optics.solvers import SOLVERS, method_error, solve
from optics.units import ARCSEC, DEG, to_arcsec, to_deg

__all__ = ["STUDY_OFFSETS_ARCSEC", "gimbal_deg", "method_error_study", "predict", "solve_spot"]


def gimbal_deg(g: GimbalAngles) -> dict[str, float]:
    """Gimbal angles (rad) as ``{phi_deg, psi_deg, theta_deg}``."""
    return {"phi_deg": to_deg(g.phi), "psi_deg": to_deg(g.psi), "theta_deg": to_deg(g.theta)}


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


def solve_spot(
    bench: BenchConfig,
    spot_px: tuple[float, float],
    solvers: tuple[str, ...] = SOLVERS,
    beta_f_arcsec: float = 0.0,
    gimbal: GimbalAngles | None = None,
) -> dict[str, Any]:
    """α, γ from a measured spot ``(x_px, y_px)`` (column, row) and gimbal readings (rad).

    The readings default to the bench's own. The exact solver assumes β_f =
    ``beta_f_arcsec``. Errors are against the bench's truth.
    """
    if not all(math.isfinite(v) for v in spot_px):
        raise ValueError(f"spot position must be finite numbers; got {tuple(spot_px)}")
    geom = bench.geometry()
    g = bench.gimbal_angles() if gimbal is None else gimbal
    n = normal_from_spot(bench.camera_model(), spot_px, bench.reticle_m())
    out: dict[str, Any] = {
        "spot_x_px": float(spot_px[0]),
        "spot_y_px": float(spot_px[1]),
        "gimbal": gimbal_deg(g),
        "truth_alpha_arcsec": bench.mounting.alpha_arcsec,
        "truth_gamma_arcsec": bench.mounting.gamma_arcsec,
        "solutions": {},
    }
    for name in solvers:
        sol = solve(name, geom, g, n, beta_f_arcsec * ARCSEC)  # type: ignore[arg-type]
        alpha, gamma = to_arcsec(sol.alpha), to_arcsec(sol.gamma)
        out["solutions"][name] = {
            "phi_pzs_arcsec": to_arcsec(sol.phi_pzs),
            "psi_pzs_arcsec": to_arcsec(sol.psi_pzs),
            "alpha_arcsec": alpha,
            "gamma_arcsec": gamma,
            "alpha_error_arcsec": alpha - bench.mounting.alpha_arcsec,
            "gamma_error_arcsec": gamma - bench.mounting.gamma_arcsec,
        }
    return out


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
