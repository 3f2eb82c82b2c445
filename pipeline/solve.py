"""Spot → mirror normal → α, γ by each solver, with errors against the instrument's truth.

The last stage of the pipeline: the spot's pixel position (METHOD.md §7) gives the mirror
normal in the ПО frame (:func:`avubench.optics.forward.normal_from_spot`), and each solver
of :mod:`avubench.optics.solvers` turns it, with the gimbal readings, into φ_PZS, ψ_PZS and
α, γ. Results are typed; :meth:`SpotSolution.to_dict` gives the JSON form, angles in arcsec.

The solvers take the spot for the chief ray's image, yet the returned beam's geometry moves the
light's centre off it (vignetting by the mirror's aperture and the pupil for a focal reticle, the
sharp image's offset for a conjugate one): 0.06 px at 1000″ off the design attitude on the default
bench, 26.8″ of α or γ per px. With ``correct_return_shift`` :func:`solve_spot` first takes off the
shift the known geometry predicts (:func:`predicted_return_shift_px`), as the self-calibration does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from avubench.optics.forward import normal_from_spot
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.optics.returns import vignetting_shift_px
from avubench.optics.solvers import SOLVERS, solve
from avubench.optics.units import ARCSEC, to_arcsec, to_deg

__all__ = [
    "SolverResult",
    "SpotSolution",
    "UnpredictableShiftError",
    "gimbal_deg",
    "predicted_return_shift_px",
    "solve_spot",
]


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
    """α, γ from one spot: the spot (px, as measured), the readings (rad), the truth (arcsec), each
    solver's result, and the return shift (px) taken off the spot before solving (``None``: none)."""

    spot_px: tuple[float, float]
    gimbal: GimbalAngles
    truth_alpha_arcsec: float
    truth_gamma_arcsec: float
    solutions: dict[str, SolverResult]
    return_shift_px: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields: ``spot_x_px``, ``spot_y_px``, ``gimbal`` (deg), the truth, ``solutions``,
        and with the return shift corrected, ``return_shift_x_px``, ``return_shift_y_px`` (what was
        taken off the spot)."""
        return {
            "spot_x_px": float(self.spot_px[0]),
            "spot_y_px": float(self.spot_px[1]),
            "gimbal": gimbal_deg(self.gimbal),
            "truth_alpha_arcsec": self.truth_alpha_arcsec,
            "truth_gamma_arcsec": self.truth_gamma_arcsec,
            "solutions": {name: s.to_dict() for name, s in self.solutions.items()},
            **(
                {}
                if self.return_shift_px is None
                else {
                    "return_shift_x_px": self.return_shift_px[0],
                    "return_shift_y_px": self.return_shift_px[1],
                }
            ),
        }


class UnpredictableShiftError(ValueError):
    """No return shift can be predicted at these readings: none of the beam comes back."""


def predicted_return_shift_px(inst: Instrument, gimbal: GimbalAngles | None = None) -> tuple[float, float]:
    """The return's shift off the chief ray (px, column and row; METHOD.md §7) that the known
    geometry predicts at gimbal readings ``gimbal`` (rad; default the instrument's):
    :func:`avubench.optics.returns.vignetting_shift_px` with the mounting taken as nominal (α, γ,
    β_f = 0: what is being measured is not known), the passport, the bore errors, the mirror and the
    camera as the instrument has them. The self-calibration's plan predicts it the same way. NaN
    where nothing comes back."""
    known = inst.replace(geometry=replace(inst.geometry, alpha=0.0, gamma=0.0, beta_f=0.0))
    return vignetting_shift_px(known, inst.gimbal if gimbal is None else gimbal)


def solve_spot(
    inst: Instrument,
    spot_px: tuple[float, float],
    solvers: tuple[str, ...] = SOLVERS,
    beta_f_arcsec: float = 0.0,
    gimbal: GimbalAngles | None = None,
    correct_return_shift: bool = False,
) -> SpotSolution:
    """α, γ from a measured spot ``(x_px, y_px)`` (column, row) and gimbal readings (rad).

    The readings default to the instrument's own. The exact solver assumes β_f =
    ``beta_f_arcsec``. With ``correct_return_shift`` the predicted return shift
    (:func:`predicted_return_shift_px`) is taken off the spot before solving (module docstring;
    a shift that cannot be predicted, nothing coming back, raises :class:`UnpredictableShiftError`, a
    :class:`ValueError`). Errors are
    against the instrument's truth (``inst.geometry``). A spot that is not a finite position on the
    CCD raises :class:`ValueError`.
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
    shift = None
    chief = spot_px
    if correct_return_shift:
        shift = predicted_return_shift_px(inst, g)
        if not all(math.isfinite(v) for v in shift):
            raise UnpredictableShiftError(
                "no return shift can be predicted at these readings: none of the beam comes back"
            )
        chief = (spot_px[0] - shift[0], spot_px[1] - shift[1])
    n = normal_from_spot(inst.camera, chief, inst.reticle_m)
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
    return SpotSolution((float(spot_px[0]), float(spot_px[1])), g, truth_alpha, truth_gamma, results, shift)
