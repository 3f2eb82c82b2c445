"""The analytic chain as reports: predict a spot, solve α/γ from one (METHOD.md §5–§7).

Each function returns a plain JSON-ready dict whose keys carry their units; the CLI
prints it as a table or as JSON.
"""

from __future__ import annotations

from typing import Any

from bench.config import BenchConfig
from bench.truth import truth_record
from optics.forward import normal_from_spot, predict_spot
from optics.geometry import GimbalAngles
from optics.solvers import SOLVERS, method_error, solve
from optics.units import ARCSEC, to_arcsec, to_deg

__all__ = ["gimbal_deg", "predict", "solve_spot"]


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
