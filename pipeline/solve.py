"""Spot → mirror normal → α, γ by each solver, with errors against the instrument's truth.

The last stage of the pipeline: the spot's pixel position (METHOD.md §7) gives the mirror
normal in the PO frame (:func:`avubench.optics.forward.normal_from_spot`), and each solver
of :mod:`avubench.optics.solvers` turns it, with the gimbal readings, into φ_PZS, ψ_PZS and
α, γ. Results are typed; :meth:`SpotSolution.to_dict` gives the JSON form, angles in arcsec.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from avubench.optics.forward import normal_from_spot
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.optics.solvers import SOLVERS, solve
from avubench.optics.units import ARCSEC, to_arcsec, to_deg

__all__ = ["SolverResult", "SpotSolution", "gimbal_deg", "solve_spot"]


def gimbal_deg(g: GimbalAngles) -> dict[str, float]:
    """Gimbal angles (rad) as ``{phi_deg, psi_deg, theta_deg}``."""
    return {"phi_deg": to_deg(g.phi), "psi_deg": to_deg(g.psi), "theta_deg": to_deg(g.theta)}


@dataclass(frozen=True)
class SolverResult:
    """One solver's answer, arcsec: φ_PZS, ψ_PZS, α, γ and the errors of α, γ against the truth."""

    phi_pzs_arcsec: float
    psi_pzs_arcsec: float
    alpha_arcsec: float
    gamma_arcsec: float
    alpha_error_arcsec: float
    gamma_error_arcsec: float

    def to_dict(self) -> dict[str, float]:
        """JSON-ready fields, in the order above."""
        return dict(vars(self))


@dataclass(frozen=True)
class SpotSolution:
    """α, γ from one spot: the spot (px), the readings (rad), the truth (arcsec), each solver's result."""

    spot_px: tuple[float, float]
    gimbal: GimbalAngles
    truth_alpha_arcsec: float
    truth_gamma_arcsec: float
    solutions: dict[str, SolverResult]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields: ``spot_x_px``, ``spot_y_px``, ``gimbal`` (deg), the truth, ``solutions``."""
        return {
            "spot_x_px": float(self.spot_px[0]),
            "spot_y_px": float(self.spot_px[1]),
            "gimbal": gimbal_deg(self.gimbal),
            "truth_alpha_arcsec": self.truth_alpha_arcsec,
            "truth_gamma_arcsec": self.truth_gamma_arcsec,
            "solutions": {name: s.to_dict() for name, s in self.solutions.items()},
        }


def solve_spot(
    inst: Instrument,
    spot_px: tuple[float, float],
    solvers: tuple[str, ...] = SOLVERS,
    beta_f_arcsec: float = 0.0,
    gimbal: GimbalAngles | None = None,
) -> SpotSolution:
    """α, γ from a measured spot ``(x_px, y_px)`` (column, row) and gimbal readings (rad).

    The readings default to the instrument's own. The exact solver assumes β_f =
    ``beta_f_arcsec``. Errors are against the instrument's truth (``inst.geometry``). A spot that
    is not a finite position on the CCD raises :class:`ValueError`.
    """
    if not all(math.isfinite(v) for v in spot_px):
        raise ValueError(f"spot position must be finite numbers; got {tuple(spot_px)}")
    w, h = inst.camera.width_px, inst.camera.height_px
    if not inst.camera.in_frame(spot_px):
        raise ValueError(
            f"the spot ({spot_px[0]:g}, {spot_px[1]:g}) px is off the {w}×{h} CCD"
            f" (x from -0.5 to {w - 0.5:g}, y from -0.5 to {h - 0.5:g})"
        )
    geom = inst.geometry
    g = inst.gimbal if gimbal is None else gimbal
    n = normal_from_spot(inst.camera, spot_px, inst.reticle_m)
    truth_alpha, truth_gamma = to_arcsec(geom.alpha), to_arcsec(geom.gamma)
    results = {}
    for name in solvers:
        sol = solve(name, geom, g, n, beta_f_arcsec * ARCSEC)  # type: ignore[arg-type]
        alpha, gamma = to_arcsec(sol.alpha), to_arcsec(sol.gamma)
        results[name] = SolverResult(
            to_arcsec(sol.phi_pzs),
            to_arcsec(sol.psi_pzs),
            alpha,
            gamma,
            alpha - truth_alpha,
            gamma - truth_gamma,
        )
    return SpotSolution((float(spot_px[0]), float(spot_px[1])), g, truth_alpha, truth_gamma, results)
