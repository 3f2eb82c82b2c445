"""Sensitivities ∂(α̂, γ̂)/∂(parameter) of the solved mounting, by drjit autodiff and by finite differences.

The solved α̂, γ̂ are a function of what the solver is told and what it sees, at an operating
point (the true geometry, the true gimbal attitude, the camera and the reticle):

1. the true spot ``predict_spot(truth, gimbal, camera, reticle)`` (METHOD.md §7), plus a
   centroid error;
2. the normal from that spot through the camera *as the solver believes it* (focal length and
   reticle position, each with an error);
3. α̂, γ̂ by the paper or exact solver (METHOD.md §5–§6), from the angle-sensor *readings* (true
   angles plus an error), the mirror *passport* (true plus an error) and the *assumed* bore
   errors ρψ, ρθ (true plus an error).

:data:`PARAMETERS` names each error, in its own unit; the truth roll β_f (which autocollimation
does not observe) is one too. :func:`estimate` runs the whole chain once for a dict of errors, on
floats (numpy) or on drjit autodiff arrays: it is the same code either way (:mod:`optics.arrays`).
:func:`jacobian_autodiff` differentiates it with drjit (reverse mode, float64);
:func:`jacobian_finite_difference` checks it with central differences on numpy. Both return
arcseconds of α̂, γ̂ per unit of each parameter.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from avubench.optics.arrays import NUMPY, drjit_namespace, namespace
from avubench.optics.camera import Camera
from avubench.optics.forward import normal_from_spot, predict_spot
from avubench.optics.geometry import Geometry, GimbalAngles
from avubench.optics.solvers import SolverName, solve
from avubench.optics.units import ARCSEC, UM

__all__ = [
    "PARAMETERS",
    "OperatingPoint",
    "Parameter",
    "estimate",
    "jacobian_autodiff",
    "jacobian_finite_difference",
]


@dataclass(frozen=True)
class Parameter:
    """One error the solved mounting is sensitive to: its name, unit, SI factor and meaning."""

    name: str
    unit: str
    si: float
    doc: str


#: The errors of :func:`estimate`, each in its unit (``si`` converts it to rad or m).
PARAMETERS: tuple[Parameter, ...] = (
    Parameter("reading_phi", "arcsec", ARCSEC, "angle-sensor reading error of φ"),
    Parameter("reading_psi", "arcsec", ARCSEC, "angle-sensor reading error of ψ"),
    Parameter("reading_theta", "arcsec", ARCSEC, "angle-sensor reading error of θ"),
    Parameter("passport_A", "arcsec", ARCSEC, "mirror passport error of A_KE"),
    Parameter("passport_h", "arcsec", ARCSEC, "mirror passport error of h_KE"),
    Parameter("bore_rho_psi", "arcsec", ARCSEC, "error of the assumed bore error ρψ"),
    Parameter("bore_rho_theta", "arcsec", ARCSEC, "error of the assumed bore error ρθ"),
    Parameter("centroid_x", "px", 1.0, "spot centroid error along the columns"),
    Parameter("centroid_y", "px", 1.0, "spot centroid error along the rows"),
    Parameter("focal_length", "um", UM, "error of the assumed focal length"),
    Parameter("reticle_x", "um", UM, "error of the assumed reticle position, X_PZS"),
    Parameter("reticle_y", "um", UM, "error of the assumed reticle position, Y_PZS"),
    Parameter("roll_beta_f", "arcsec", ARCSEC, "true roll β_f of the mounting (the exact solver assumes 0)"),
)
_NAMES = tuple(p.name for p in PARAMETERS)


@dataclass(frozen=True)
class OperatingPoint:
    """Where the sensitivities are taken: truth geometry and gimbal attitude (rad), camera, reticle (m)."""

    geometry: Geometry
    gimbal: GimbalAngles
    camera: Camera
    reticle_m: tuple[float, float]


def estimate(op: OperatingPoint, errors: Mapping[str, Any], solver: SolverName) -> tuple[Any, Any]:
    """α̂, γ̂ (rad) solved at ``op`` with ``errors`` (name → value in its unit; missing ones are 0).

    The values may be floats or drjit arrays of one backend; the result is of the same kind.
    """
    unknown = set(errors) - set(_NAMES)
    if unknown:
        raise ValueError(f"unknown sensitivity parameters: {', '.join(sorted(unknown))}")
    d = {p.name: errors.get(p.name, 0.0) * p.si for p in PARAMETERS}
    lift = _lifter(errors.values())
    g0, t0 = op.geometry, op.gimbal
    truth = Geometry(
        *(lift(v) for v in (g0.nominal_A, g0.nominal_h, g0.nominal_beta, g0.alpha, g0.gamma)),
        beta_f=lift(g0.beta_f) + d["roll_beta_f"],
        ke_A=lift(g0.ke_A),
        ke_h=lift(g0.ke_h),
        rho_psi=lift(g0.rho_psi),
        rho_theta=lift(g0.rho_theta),
    )
    gimbal = GimbalAngles(lift(t0.phi), lift(t0.psi), lift(t0.theta))
    spot = predict_spot(truth, gimbal, op.camera, (lift(op.reticle_m[0]), lift(op.reticle_m[1]))).spot_px
    measured = (spot[0] + d["centroid_x"], spot[1] + d["centroid_y"])
    camera = dataclasses.replace(op.camera, focal_length_m=op.camera.focal_length_m + d["focal_length"])
    reticle = (lift(op.reticle_m[0]) + d["reticle_x"], lift(op.reticle_m[1]) + d["reticle_y"])
    n = normal_from_spot(camera, measured, reticle)
    known = dataclasses.replace(
        truth,
        ke_A=truth.ke_A + d["passport_A"],
        ke_h=truth.ke_h + d["passport_h"],
        rho_psi=truth.rho_psi + d["bore_rho_psi"],
        rho_theta=truth.rho_theta + d["bore_rho_theta"],
    )
    readings = GimbalAngles(
        gimbal.phi + d["reading_phi"], gimbal.psi + d["reading_psi"], gimbal.theta + d["reading_theta"]
    )
    sol = solve(solver, known, readings, n)
    return sol.alpha, sol.gamma


def _lifter(values: Any) -> Any:
    """A function turning floats into the array type of ``values`` (identity for numpy)."""
    xp = namespace(*values)
    return (lambda v: v) if xp is NUMPY else xp.Float


def jacobian_autodiff(
    op: OperatingPoint, solver: SolverName, backend: str = "drjit.llvm.ad"
) -> dict[str, dict[str, float]]:
    """∂α̂/∂p and ∂γ̂/∂p (arcsec per unit of p) at zero errors, by drjit reverse-mode autodiff.

    ``backend`` is the drjit module whose float64 autodiff types carry the computation
    (``drjit.llvm.ad`` needs a working libLLVM, ``drjit.cuda.ad`` a CUDA device). One reverse
    pass per output. Returns ``{"alpha": {name: value}, "gamma": {...}}``.
    """
    import drjit as dr

    xp = drjit_namespace(backend)
    out: dict[str, dict[str, float]] = {}
    for k, angle in enumerate(("alpha", "gamma")):
        errors = {name: xp.Float(0.0) for name in _NAMES}
        for v in errors.values():
            dr.enable_grad(v)
        result = estimate(op, errors, solver)[k] / ARCSEC
        dr.backward(result)
        out[angle] = {name: float(dr.grad(v)[0]) for name, v in errors.items()}
    return out


def jacobian_finite_difference(
    op: OperatingPoint, solver: SolverName, step: float = 1e-2
) -> dict[str, dict[str, float]]:
    """The same Jacobian as :func:`jacobian_autodiff`, by central differences of ``step`` units, numpy."""
    out: dict[str, dict[str, float]] = {"alpha": {}, "gamma": {}}
    for name in _NAMES:
        hi = estimate(op, {name: step}, solver)
        lo = estimate(op, {name: -step}, solver)
        for k, angle in enumerate(("alpha", "gamma")):
            out[angle][name] = float(hi[k] - lo[k]) / (2.0 * step) / ARCSEC
    return out
