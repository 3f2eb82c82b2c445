"""Self-calibration: the mounting (α, γ, β_f) and the bench's errors from spots at many attitudes.

At one attitude the spot gives two numbers, the direction of the mirror normal in the ПО frame,
and autocollimation solves α, γ with β_f assumed (METHOD.md §5–§6). Put the spot off the centre
of the field at several attitudes and the roll β_f turns it about the line of sight: with enough
attitudes, the spots fix β_f too, and perhaps more of the chain. This module is that model and its
estimator, pure functions on numpy (drjit for the autodiff check):

- :class:`SelfcalModel`: what the estimator knows (the nominal mounting A, h, β, the mirror
  passport, the bore errors as assumed, the camera, the reticle) and which parameters of
  :data:`PARAMETERS` it estimates. :meth:`SelfcalModel.spots` is the spot ``(x_px, y_px)``
  (column, row; METHOD.md §7) of :func:`avubench.optics.forward.predict_spot` at the gimbal
  readings less the angle-sensor zero offsets, for a parameter vector in the parameters' units;
- :func:`frame_covariances`: each frame's 2 × 2 spot covariance, px², the centroid's σ plus the
  readings' noise carried through the spot's response to φ, ψ, θ;
- :func:`fit`: weighted nonlinear least squares (``scipy.optimize.least_squares``) from the
  nominal values, never the truth; its :class:`SelfcalFit` holds the covariance from the
  Jacobian (scaled by the reduced χ² where it is above 1), correlations and the identifiability of
  each parameter;
- :func:`identifiability`: the Fisher information's rank, condition number and unobservable
  combinations, named by parameter; :func:`d_optimal` chooses attitudes greedily for the largest
  ``det`` of the Fisher information.

Sensitivities are central finite differences on numpy (:meth:`SelfcalModel.jacobian`), checked
against drjit's forward-mode autodiff of the same chain (:func:`jacobian_autodiff`).
Angles in rad inside; the parameter vectors in arcsec, µm and px (:data:`PARAMETERS`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.optics.camera import Camera
from avubench.optics.forward import predict_spot
from avubench.optics.geometry import Geometry, GimbalAngles
from avubench.optics.units import ARCSEC, UM

__all__ = [
    "PARAMETERS",
    "Identifiability",
    "SelfcalFit",
    "SelfcalModel",
    "SelfcalParameter",
    "d_optimal",
    "estimate_shift",
    "family_attitude",
    "fisher_information",
    "fit",
    "frame_covariances",
    "identifiability",
    "jacobian_autodiff",
    "whitening",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SelfcalParameter:
    """A parameter self-calibration can estimate: its name, unit, the JSON key and meaning."""

    name: str
    unit: str
    doc: str

    @property
    def key(self) -> str:
        """Its key in ``selfcal.json``: ``name_unit`` (``alpha_arcsec``, ``focal_length_um``)."""
        return f"{self.name}_{self.unit}"


#: Everything :class:`SelfcalModel` can estimate, in its unit.
PARAMETERS: dict[str, SelfcalParameter] = {
    p.name: p
    for p in (
        SelfcalParameter("alpha", "arcsec", "mounting deviation α (C_FAK)"),
        SelfcalParameter("gamma", "arcsec", "mounting deviation γ (C_FAK)"),
        SelfcalParameter("beta_f", "arcsec", "mounting roll β_f about the line of sight (C_FAK)"),
        SelfcalParameter("rho_psi", "arcsec", "intermediate-ring bore non-perpendicularity ρψ"),
        SelfcalParameter("rho_theta", "arcsec", "outer-ring bore non-perpendicularity ρθ"),
        SelfcalParameter("zero_phi", "arcsec", "zero offset of the φ angle sensor (reading − true)"),
        SelfcalParameter("zero_psi", "arcsec", "zero offset of the ψ angle sensor (reading − true)"),
        SelfcalParameter("zero_theta", "arcsec", "zero offset of the θ angle sensor (reading − true)"),
        SelfcalParameter("focal_length", "um", "focal length f of the objective"),
        SelfcalParameter("cx", "px", "principal point, column"),
        SelfcalParameter("cy", "px", "principal point, row"),
    )
}

_ANGLES = ("alpha", "gamma", "beta_f", "rho_psi", "rho_theta")
_ZEROS = ("zero_phi", "zero_psi", "zero_theta")
#: Central-difference steps, in each parameter's unit (the model is smooth on this scale).
_STEP = {"focal_length": 1.0, "cx": 0.01, "cy": 0.01}
_DEFAULT_STEP = 1.0  # arcsec


@dataclass(frozen=True)
class SelfcalModel:
    """What the estimator knows, and the parameters it estimates.

    known
        the chain's angles as the instrument knows them, rad: nominal mounting, passport, bore
        errors as assumed; its α, γ, β_f are ignored (the nominal start is 0).
    camera, reticle_m
        the camera as designed and the reticle point (m, PZS axes).
    names
        the estimated parameters, names of :data:`PARAMETERS`; the others stay at the known values
        (α, γ, β_f and the zero offsets at 0).
    """

    known: Geometry
    camera: Camera
    reticle_m: tuple[float, float]
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        unknown = [n for n in self.names if n not in PARAMETERS]
        if unknown or not self.names or len(set(self.names)) != len(self.names):
            raise ValueError(
                f"selfcal parameters must be distinct names among {', '.join(PARAMETERS)}; "
                f"got {list(self.names)}"
            )

    @property
    def parameters(self) -> tuple[SelfcalParameter, ...]:
        """The estimated parameters, in order."""
        return tuple(PARAMETERS[n] for n in self.names)

    def nominal(self) -> Array:
        """The start of the fit, in the parameters' units: 0 for the angles and zero offsets (the
        bore errors as well: a perpendicular gimbal), the camera's design focal length and principal point."""
        cx, cy = self.camera.c_px
        design = {"focal_length": self.camera.focal_length_m / UM, "cx": cx, "cy": cy}
        return np.array([design.get(n, 0.0) for n in self.names])

    def values(self, x: Sequence[float]) -> dict[str, float]:
        """Every parameter of :data:`PARAMETERS` at ``x`` (estimated ones from it, the rest as known)."""
        k, (cx, cy) = self.known, self.camera.c_px
        out = {
            "alpha": 0.0, "gamma": 0.0, "beta_f": 0.0,
            "rho_psi": k.rho_psi / ARCSEC, "rho_theta": k.rho_theta / ARCSEC,
            "zero_phi": 0.0, "zero_psi": 0.0, "zero_theta": 0.0,
            "focal_length": self.camera.focal_length_m / UM, "cx": cx, "cy": cy,
        }  # fmt: skip
        out.update({n: float(v) for n, v in zip(self.names, x, strict=True)})
        return out

    def state(self, x: Sequence[float]) -> tuple[Geometry, Camera, tuple[float, float, float]]:
        """The geometry (rad), camera and zero offsets (rad, φ, ψ, θ) of parameter vector ``x``."""
        v = self.values(x)
        geom = dataclasses.replace(self.known, **{n: v[n] * ARCSEC for n in _ANGLES})
        cam = dataclasses.replace(
            self.camera, focal_length_m=v["focal_length"] * UM, cx_px=v["cx"], cy_px=v["cy"]
        )
        return geom, cam, tuple(v[n] * ARCSEC for n in _ZEROS)  # type: ignore[return-value]

    def spots(self, x: Sequence[float], readings: Sequence[GimbalAngles]) -> Array:
        """``(N, 2)`` spots (column, row) px at gimbal ``readings`` (rad) for parameters ``x``:
        :func:`predict_spot` at the true angles ``reading − zero offset``."""
        geom, cam, z = self.state(x)
        return np.array(
            [predict_spot(geom, g.offset(-z[0], -z[1], -z[2]), cam, self.reticle_m).spot_px for g in readings]
        )

    def jacobian(self, x: Sequence[float], readings: Sequence[GimbalAngles]) -> Array:
        """``(N, 2, P)`` ∂spot/∂parameter, px per unit, by central differences (numpy)."""
        x = np.asarray(x, dtype=float)
        J = np.empty((len(readings), 2, len(x)))
        for k, name in enumerate(self.names):
            h = _STEP.get(name, _DEFAULT_STEP)
            e = np.zeros_like(x)
            e[k] = h
            J[:, :, k] = (self.spots(x + e, readings) - self.spots(x - e, readings)) / (2.0 * h)
        return J

    def reading_jacobian(self, x: Sequence[float], readings: Sequence[GimbalAngles]) -> Array:
        """``(N, 2, 3)`` ∂spot/∂(φ, ψ, θ) reading, px per rad, by central differences of 1″."""
        geom, cam, z = self.state(x)
        out = np.empty((len(readings), 2, 3))
        for i, g in enumerate(readings):
            t = g.offset(-z[0], -z[1], -z[2])
            for k in range(3):
                d = [0.0, 0.0, 0.0]
                d[k] = ARCSEC
                hi = predict_spot(geom, t.offset(*d), cam, self.reticle_m).spot_px
                lo = predict_spot(geom, t.offset(*(-v for v in d)), cam, self.reticle_m).spot_px
                out[i, :, k] = (np.array(hi) - np.array(lo)) / (2.0 * ARCSEC)
        return out


def frame_covariances(
    model: SelfcalModel,
    x: Sequence[float],
    readings: Sequence[GimbalAngles],
    centroid_sigma_px: float,
    reading_sigma_rad: Sequence[float],
) -> Array:
    """``(N, 2, 2)`` covariance of each frame's spot, px²: ``σ_c² I + J_g diag(σ_g²) J_gᵀ``, the centroid
    noise plus the angle-sensor noise (σ per axis φ, ψ, θ, rad) carried through ∂spot/∂reading."""
    Jg = model.reading_jacobian(x, readings)
    s2 = np.asarray(reading_sigma_rad, dtype=float) ** 2
    return centroid_sigma_px**2 * np.eye(2)[None] + np.einsum("nik,k,njk->nij", Jg, s2, Jg)


def whitening(cov: Array) -> Array:
    """``(N, 2, 2)`` matrices ``W`` with ``W Σ Wᵀ = I`` for each frame's covariance ``Σ`` (inverse
    Cholesky)."""
    return np.linalg.inv(np.linalg.cholesky(cov))


def fisher_information(J: Array, cov: Array) -> Array:
    """``(P, P)`` Fisher information ``Σ_n J_nᵀ Σ_n⁻¹ J_n`` of frames with spot Jacobians ``J`` ``(N, 2, P)``
    and covariances ``cov`` ``(N, 2, 2)``; in the parameters' units⁻²."""
    return np.einsum("nip,nij,njq->pq", J, np.linalg.inv(cov), J)


@dataclass(frozen=True)
class Identifiability:
    """What a Fisher information says about its parameters.

    rank, condition_number
        of the Fisher information scaled to unit diagonal (scale-free: the parameters' units drop out).
    sigma
        the expected σ of each parameter (its unit), ``None`` where it is not identifiable.
    correlations
        correlation coefficients of the estimable parameters' covariance, by pair ``"a|b"``.
    identifiable, unidentifiable
        parameter names: estimable (orthogonal to every null direction), or not.
    null_combinations
        each unobservable direction in parameter space (units of the parameters), normalised to its
        largest coefficient, names with |coefficient| ≥ 0.01: moving the parameters along it leaves
        every spot where it was.
    """

    rank: int
    condition_number: float
    sigma: dict[str, float | None]
    correlations: dict[str, float]
    identifiable: tuple[str, ...]
    unidentifiable: tuple[str, ...]
    null_combinations: tuple[dict[str, float], ...]
    covariance: Array

    def to_json(self) -> dict[str, object]:
        """The fields but the covariance matrix."""
        return {
            "rank": self.rank,
            "condition_number": self.condition_number,
            "sigma": self.sigma,
            "correlations": self.correlations,
            "identifiable": list(self.identifiable),
            "unidentifiable": list(self.unidentifiable),
            "null_combinations": list(self.null_combinations),
        }


#: Eigenvalues of the unit-diagonal Fisher information below this share of the largest are null:
#: a direction 10⁵ times worse determined than the best is taken as not seen at all.
NULL_RATIO = 1e-10


def identifiability(names: Sequence[str], F: Array, null_ratio: float = NULL_RATIO) -> Identifiability:
    """Rank, condition number, σ, correlations and null directions of Fisher information ``F``.

    ``F`` is scaled to unit diagonal, ``S = D^{-1/2} F D^{-1/2}``; its eigenvalues below
    ``null_ratio`` × the largest span the null space. A parameter is identifiable when its unit
    vector is orthogonal to that space (to 1e-6); its σ is then ``√(F⁺)_ii``, the pseudo-inverse
    over the other eigenvectors.
    """
    names = tuple(names)
    d = np.sqrt(np.clip(np.diag(F), 1e-300, None))
    S = F / np.outer(d, d)
    lam, V = np.linalg.eigh(S)
    top = float(lam[-1])
    null = lam < null_ratio * top
    rank = int((~null).sum())
    cond = float(top / lam[0]) if lam[0] > 0 else math.inf
    inv = (V[:, ~null] / lam[~null]) @ V[:, ~null].T
    cov = inv / np.outer(d, d)
    leak = np.sum(V[:, null] ** 2, axis=1) if null.any() else np.zeros(len(names))
    ok = leak < 1e-6
    sigma = {n: (float(math.sqrt(cov[i, i])) if ok[i] else None) for i, n in enumerate(names)}
    corr = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if ok[i] and ok[j]:
                corr[f"{names[i]}|{names[j]}"] = float(cov[i, j] / math.sqrt(cov[i, i] * cov[j, j]))
    combos = [
        {names[i]: float(c) for i, c in enumerate(row) if abs(c) >= 0.01}
        for row in _echelon((V[:, null] / d[:, None]).T)  # back to the parameters' units
    ]
    return Identifiability(
        rank,
        cond,
        sigma,
        corr,
        tuple(n for i, n in enumerate(names) if ok[i]),
        tuple(n for i, n in enumerate(names) if not ok[i]),
        tuple(combos),
        cov,
    )


def _echelon(N: Array) -> Array:
    """The rows of ``N`` ``(k, P)`` (a basis of a subspace) brought to reduced row-echelon form, pivots
    taken from the last column backwards: each row has a 1 on its own pivot parameter and 0 on the
    others' pivots, so it reads "this parameter, traded against these"."""
    A = np.array(N, dtype=float)
    used: list[int] = []
    for r in range(A.shape[0]):
        tol = 1e-8 * float(np.abs(A[r:]).max())
        c = next(c for c in range(A.shape[1] - 1, -1, -1) if c not in used and np.abs(A[r:, c]).max() > tol)
        p = r + int(np.argmax(np.abs(A[r:, c])))
        A[[r, p]] = A[[p, r]]
        A[r] /= A[r, c]
        for q in range(A.shape[0]):
            if q != r:
                A[q] -= A[q, c] * A[r]
        used.append(c)
    return A


@dataclass(frozen=True)
class SelfcalFit:
    """The least-squares result, in the parameters' units (:data:`PARAMETERS`).

    values, covariance
        the estimates and their covariance: ``(JᵀWJ)⁺`` at the solution, times the reduced χ² where
        that is above 1 (the data say the weights' noise is too small: the scale factor; never
        below 1, where the stated noise model is kept).
    chi2, dof
        the weighted residuals' χ² and its degrees of freedom ``2N − rank``.
    residuals_px
        ``(N, 2)`` measured − fitted spots, px; ``normalised`` the whitened residuals (σ = 1).
    jacobian, frame_covariance
        at the solution: ``(N, 2, P)`` ∂spot/∂parameter and ``(N, 2, 2)`` each frame's spot
        covariance (:func:`frame_covariances`), what the Fisher information was taken from.
    """

    names: tuple[str, ...]
    start: Array
    values: Array
    covariance: Array
    chi2: float
    dof: int
    residuals_px: Array
    normalised: Array
    info: Identifiability
    nfev: int
    success: bool
    jacobian: Array = dataclasses.field(repr=False)
    frame_covariance: Array = dataclasses.field(repr=False)

    def shift(self, dspots_px: Array) -> Array:
        """:func:`estimate_shift` of this fit: how far its estimates move when every frame's measured
        spot moves by ``dspots_px`` ``(N, 2)`` px, in the parameters' units."""
        return estimate_shift(self.jacobian, self.frame_covariance, self.info.covariance, dspots_px)

    @property
    def chi2_reduced(self) -> float:
        """χ² per degree of freedom (1 when the weights are right)."""
        return self.chi2 / self.dof if self.dof > 0 else math.nan

    @property
    def scale(self) -> float:
        """The σ's scale factor ``√max(1, χ²/dof)``."""
        return math.sqrt(max(self.chi2_reduced, 1.0)) if self.dof > 0 else 1.0

    @property
    def sigma(self) -> dict[str, float | None]:
        """σ of each parameter, times :attr:`scale` (``None`` where not identifiable)."""
        return {n: (v * self.scale if v is not None else None) for n, v in self.info.sigma.items()}


def fit(
    model: SelfcalModel,
    readings: Sequence[GimbalAngles],
    measured_px: Array,
    centroid_sigma_px: float,
    reading_sigma_rad: Sequence[float],
    x0: Sequence[float] | None = None,
) -> SelfcalFit:
    """Weighted nonlinear least squares on the measured spots ``(N, 2)`` px at gimbal ``readings`` (rad).

    Starts at ``x0`` (default :meth:`SelfcalModel.nominal`: never the truth). Each frame is weighted
    by the inverse of :func:`frame_covariances` taken at the start (the spot's response to the
    readings changes by parts in 10⁴ between the start and the solution); the residuals are
    whitened by :func:`whitening`; the covariance is taken again at the solution.
    Levenberg–Marquardt (``lm``) with the Jacobian by central differences, ``x_scale="jac"``.
    Parameters along a null direction of the Fisher information end wherever the damped steps take
    them along it; they are reported unidentifiable (σ ``None``).
    """
    from scipy.optimize import least_squares

    measured = np.asarray(measured_px, dtype=float)
    if measured.shape != (len(readings), 2) or not np.all(np.isfinite(measured)):
        raise ValueError(f"measured spots must be finite, one (x, y) per reading; got shape {measured.shape}")
    start = model.nominal() if x0 is None else np.asarray(x0, dtype=float)
    W = whitening(frame_covariances(model, start, readings, centroid_sigma_px, reading_sigma_rad))

    def resid(p: Array) -> Array:
        return np.einsum("nij,nj->ni", W, measured - model.spots(p, readings)).ravel()

    def jac(p: Array) -> Array:
        return -np.einsum("nij,njp->nip", W, model.jacobian(p, readings)).reshape(-1, len(p))

    sol = least_squares(resid, start, jac=jac, method="lm", x_scale="jac", xtol=1e-10, ftol=1e-10, gtol=1e-10)
    x, nfev, success = sol.x, int(sol.nfev), bool(sol.success)
    cov = frame_covariances(model, x, readings, centroid_sigma_px, reading_sigma_rad)
    J = model.jacobian(x, readings)
    info = identifiability(model.names, fisher_information(J, cov))
    r = measured - model.spots(x, readings)
    z = np.einsum("nij,nj->ni", whitening(cov), r)
    chi2 = float(np.sum(z**2))
    dof = 2 * len(readings) - info.rank
    return SelfcalFit(
        model.names, start, x, info.covariance * max(chi2 / dof if dof > 0 else 1.0, 1.0),
        chi2, dof, r, z, info,
        nfev, success, J, cov,
    )  # fmt: skip


def estimate_shift(J: Array, cov: Array, F_pinv: Array, dspots_px: Array) -> Array:
    """``(P,)`` the change of the weighted least-squares estimate when every frame's measured spot
    moves by ``dspots_px`` ``(N, 2)`` px, to first order: ``F⁺ Σ_n J_nᵀ Σ_n⁻¹ δs_n``, with the
    spot Jacobians ``J`` ``(N, 2, P)`` and covariances ``cov`` ``(N, 2, 2)`` of the fit and ``F⁺``
    the pseudo-inverse of its Fisher information (:attr:`Identifiability.covariance`). In the
    parameters' units. An error the model can absorb into an estimated parameter moves only
    that one; one along a null direction moves nothing."""
    g = np.einsum("nip,nij,nj->p", J, np.linalg.inv(cov), np.asarray(dspots_px, dtype=float))
    return F_pinv @ g


def d_optimal(contributions: Sequence[Array], count: int, ridge: float = 1e-9) -> list[int]:
    """Greedy D-optimal choice of ``count`` candidates (without repeats) from their Fisher
    informations ``(P, P)``: each step adds the one that most raises ``log det(Σ F + εI)``, with
    ``ε`` = ``ridge`` × the largest diagonal element over all candidates (so that the first picks,
    while the sum is still singular, are made on the directions they do add)."""
    if not 1 <= count <= len(contributions):
        raise ValueError(f"choose between 1 and {len(contributions)} attitudes; got {count}")
    Fs = np.asarray(contributions, dtype=float)
    d = np.sqrt(np.clip(np.max([np.diag(F) for F in Fs], axis=0), 1e-300, None))
    Fs = Fs / np.outer(d, d)[None]  # unit-free: the parameters' units do not weigh the choice
    total = ridge * np.eye(Fs.shape[1])
    chosen: list[int] = []
    for _ in range(count):
        best, best_val = -1, -math.inf
        for i in range(len(Fs)):
            if i in chosen:
                continue
            val = float(np.linalg.slogdet(total + Fs[i])[1])
            if val > best_val:
                best, best_val = i, val
        chosen.append(best)
        total = total + Fs[best]
    return chosen


def family_attitude(
    model: SelfcalModel, design: GimbalAngles, d_theta: float, x: Sequence[float] | None = None
) -> GimbalAngles:
    """The autocollimation attitude (rad) with θ turned ``d_theta`` (rad) from ``design``: φ, ψ re-solved
    by Newton's method so that the model's spot (at parameters ``x``, default nominal) lands where it
    does at ``design``. Turning the outer ring carries the platform about the mirror's normal."""
    p = model.nominal() if x is None else np.asarray(x, dtype=float)
    target = model.spots(p, [design])[0]
    g = design.offset(0.0, 0.0, d_theta)
    for _ in range(20):
        s = model.spots(p, [g])[0]
        J = model.reading_jacobian(p, [g])[0][:, :2]
        step = np.linalg.solve(J, target - s)
        g = g.offset(float(step[0]), float(step[1]), 0.0)
        if float(np.max(np.abs(step))) < 1e-13:
            break
    return g


def jacobian_autodiff(
    model: SelfcalModel, x: Sequence[float], readings: Sequence[GimbalAngles], backend: str = "drjit.llvm.ad"
) -> Array:
    """``(N, 2, P)`` ∂spot/∂parameter (px per unit) by drjit forward-mode autodiff, float64, all frames
    in one wide array: the same chain (:func:`predict_spot`) on drjit's types. The principal point
    enters the spot additively with coefficient 1 (:meth:`Camera.direction_to_pixel`; the source's
    direction does not depend on it), so its columns are added as such. No lens distortion."""
    import drjit as dr

    from avubench.optics.arrays import drjit_namespace

    if model.camera.has_distortion:
        raise ValueError("autodiff: lens distortion runs through OpenCV, on numpy only")
    xp = drjit_namespace(backend)
    x = np.asarray(x, dtype=float)
    n = len(readings)
    J = np.zeros((n, 2, len(x)))
    for k, name in enumerate(model.names):
        if name in ("cx", "cy"):
            J[:, 0 if name == "cx" else 1, k] = 1.0
            continue
        v = {p: xp.Float(val) for p, val in model.values(x).items()}
        dr.enable_grad(v[name])
        fields = {f.name: xp.Float(getattr(model.known, f.name)) for f in dataclasses.fields(Geometry)}
        geom = Geometry(**(fields | {a: v[a] * ARCSEC for a in _ANGLES}))
        c = model.values(x)
        cam = dataclasses.replace(
            model.camera, focal_length_m=v["focal_length"] * UM, cx_px=c["cx"], cy_px=c["cy"]
        )
        g = GimbalAngles(
            xp.Float([r.phi for r in readings]) - v["zero_phi"] * ARCSEC,
            xp.Float([r.psi for r in readings]) - v["zero_psi"] * ARCSEC,
            xp.Float([r.theta for r in readings]) - v["zero_theta"] * ARCSEC,
        )
        ret = (xp.Float(model.reticle_m[0]), xp.Float(model.reticle_m[1]))
        sx, sy = predict_spot(geom, g, cam, ret).spot_px
        dr.forward(v[name])
        J[:, 0, k] = np.asarray(dr.grad(sx), dtype=float)
        J[:, 1, k] = np.asarray(dr.grad(sy), dtype=float)
    return J
