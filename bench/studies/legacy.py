"""The legacy star-simulator stand (METHOD.md §9), with the same ПО, camera and sensor.

The ТГС sits on the stand's mounting seats, so the stand knows directions in the platform
frame ГСП. Its simulators (collimators) present stars at the nominal directions
``s_i = C_NOMᵀ · normalize(tan r·cos φ_i, tan r·sin φ_i, 1)``: one on the nominal line of
sight (r = 0) and the rest on a ring of radius ``legacy.ring_radius_deg``. Each simulator is
really off its nominal direction by its alignment error (a small rotation of σ
``alignment_sigma_arcsec`` per axis, fixed for one stand: one draw of the stand is one Monte
Carlo trial, as one instrument is for autocollimation's fixed errors). The ПО renders each real star
(:func:`scenes.star.render_star`) through its actual mounting ``C_FAK·C_NOM``, the detector
reads it ``measurements`` times, the pipeline measures each, and the mean directions are fitted
to the nominal ones by Wahba's problem (SVD): ``C_PO_GSP``, whence ``C_FAK = C_PO_GSP·C_NOMᵀ``
and α, γ and β. A Monte Carlo over draws of the stand gives its error distribution.

Behind a prescription (``camera.objective``) each star is traced through it, as the bench's
return is (:func:`scenes.star.render_star`: the lens's distortion, aberrations, vignetting and
Fresnel loss are on the star images). The stand turns centroids into directions by the camera
model (a pinhole of the derived EFL, plus the OpenCV distortion coefficients, which stay 0
behind a prescription): the lens's distortion is not calibrated out. On a ring centred on the line
of sight it shrinks every ring star's radius alike (barrel), which no rotation fits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.bench.config import BenchConfig
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.records import Record
from avubench.optics.chain import fak_angles
from avubench.optics.units import ARCSEC, DEG, to_arcsec

__all__ = ["ErrorStatistics", "StandResult", "nominal_stars", "stand_draw", "stand_monte_carlo", "wahba"]


def _small_rotation(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation matrix (active) of rotation vector ``v`` (rad), by Rodrigues."""
    angle = float(np.linalg.norm(v))
    if angle == 0.0:
        return np.eye(3)
    k = v / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def nominal_stars(bench: BenchConfig) -> NDArray[np.float64]:
    """``(n, 3)`` unit directions of the simulators in the ГСП frame, as the stand believes them."""
    lg = bench.legacy
    r = lg.ring_radius_deg * DEG
    dirs = [np.array([0.0, 0.0, 1.0])]
    for i in range(lg.stars - 1):
        phi = 2 * math.pi * i / (lg.stars - 1)
        dirs.append(np.array([math.tan(r) * math.cos(phi), math.tan(r) * math.sin(phi), 1.0]))
    C_NOM = bench.geometry().C_NOM()
    return np.array([C_NOM.T @ (d / np.linalg.norm(d)) for d in dirs])


def wahba(measured: NDArray[np.float64], reference: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation ``C`` minimising ``Σ |m_i − C r_i|²`` (SVD solution of Wahba's problem)."""
    B = measured.T @ reference
    U, _, Vt = np.linalg.svd(B)
    d = np.sign(np.linalg.det(U) * np.linalg.det(Vt))
    return U @ np.diag([1.0, 1.0, d]) @ Vt


def stand_draw(bench: BenchConfig, draw: int, method: str = "mle") -> dict[str, Any]:
    """One draw of the stand: α, γ, β and their errors (arcsec) against the bench's truth."""
    from avubench.pipeline.measure import measure
    from avubench.scenes.detector import detect_frame
    from avubench.scenes.star import render_star

    lg = bench.legacy
    rng = np.random.default_rng([lg.seed, draw])
    geom, cam = bench.geometry(), bench.camera_model()
    C_PO_GSP = geom.C_FAK() @ geom.C_NOM()
    nominal = nominal_stars(bench)
    inst, settings = bench.instrument(), bench.render_settings()
    measured, flags = [], []
    for i, s_nom in enumerate(nominal):
        # The stand looks for each star where its nominal direction and the nominal mounting put
        # it, never where the truth does.
        expected = tuple(float(v) for v in cam.direction_to_pixel(geom.C_NOM() @ s_nom))
        s_true = _small_rotation(rng.normal(0.0, lg.alignment_sigma_arcsec, 3) * ARCSEC) @ s_nom
        s_PO = C_PO_GSP @ s_true
        seed = int(rng.integers(0, 2**31 - 1))
        frame = render_star(
            inst, settings, s_PO, lg.star_irradiance_nw_per_m2 * 1e-9, lg.star_radius_arcsec, seed
        )
        dirs = []
        for k in range(lg.measurements):
            dn = detect_frame(inst, frame.irradiance, seed + 1 + k).dn
            m = measure(dn, inst, method, expected, solve=False)
            flags.extend(m.flags)
            if m.centroid is not None and math.isfinite(m.centroid.x):
                dirs.append(cam.pixel_to_direction((m.centroid.x, m.centroid.y)))
        if not dirs:
            raise ValueError(f"legacy stand: star {i} was not found in any of its frames")
        mean = np.mean(dirs, axis=0)
        measured.append(mean / np.linalg.norm(mean))
    C_est = wahba(np.array(measured), nominal)
    C_FAK_est = C_est @ geom.C_NOM().T
    alpha, gamma = fak_angles(C_FAK_est)
    beta = math.atan2(-C_FAK_est[1, 0], C_FAK_est[1, 1])
    m = bench.mounting
    out = {
        "draw": draw,
        "alpha_arcsec": to_arcsec(alpha),
        "gamma_arcsec": to_arcsec(gamma),
        "beta_arcsec": to_arcsec(beta),
    }
    out |= {
        "alpha_error_arcsec": out["alpha_arcsec"] - m.alpha_arcsec,
        "gamma_error_arcsec": out["gamma_arcsec"] - m.gamma_arcsec,
        "beta_error_arcsec": out["beta_arcsec"] - m.beta_f_arcsec,
        "flags": ",".join(sorted(set(flags))),
    }
    return out


@dataclass(frozen=True)
class ErrorStatistics(Record):
    """Errors against truth of a set of estimates, arcsec: RMS, mean, largest |error|, the
    *limiting* error ``|mean| + 3·σ`` (the bound that 99.7 % of a normal error distribution stays
    within, the paper's kind of figure: its stand's "limiting error 10…20 у.е."), and σ itself, the
    sample standard deviation of the errors (ddof 1; 0 for one error) with its degrees of freedom
    ``sigma_dof`` (errors − 1) and its 95 % interval (:meth:`ci95_arcsec`, χ² with that dof, the
    errors taken as independent draws)."""

    rms_arcsec: float
    mean_arcsec: float
    max_abs_arcsec: float
    limit_arcsec: float
    sigma_arcsec: float = math.nan
    sigma_dof: int = 0

    @classmethod
    def of(cls, errors: Sequence[float] | NDArray[np.float64]) -> ErrorStatistics:
        """The statistics of ``errors`` (arcsec)."""
        e = np.asarray(errors, dtype=float)
        sd = float(np.std(e, ddof=1)) if e.size > 1 else 0.0
        mean = float(e.mean())
        rms, worst = float(np.sqrt(np.mean(e**2))), float(np.abs(e).max())
        return cls(rms, mean, worst, abs(mean) + 3.0 * sd, sd, int(e.size) - 1)

    def ci95_arcsec(self) -> list[float] | None:
        """σ's 95 % interval ``[lo, hi]``, arcsec, by χ² with ``sigma_dof`` degrees of freedom
        (:func:`avubench.bench.statistics.sigma_ci95`); ``None`` with fewer than two errors."""
        from avubench.bench.statistics import sigma_ci95

        if self.sigma_dof < 1 or not math.isfinite(self.sigma_arcsec):
            return None
        return list(sigma_ci95(self.sigma_arcsec, self.sigma_dof))

    def to_json(self) -> dict[str, Any]:
        """The fields, then ``sigma_ci95_arcsec`` (:meth:`ci95_arcsec`)."""
        return super().to_json() | {"sigma_ci95_arcsec": self.ci95_arcsec()}


@dataclass(frozen=True)
class StandResult:
    """The stand's Monte Carlo: its draws' rows and the error statistics of α, γ and β."""

    draws: int
    rows: tuple[dict[str, Any], ...]
    errors: dict[str, ErrorStatistics]


def stand_monte_carlo(
    bench: BenchConfig, draws: int | None = None, method: str = "mle", progress: Progress | None = None
) -> StandResult:
    """``draws`` stand draws (default ``legacy.draws``): the rows and the RMS, mean and max |error|."""
    n = bench.legacy.draws if draws is None else draws
    step = counter(progress, "legacy stand", n)
    rows = []
    for k in range(n):
        rows.append(stand_draw(bench, k, method))
        step()
    errors = {
        ang: ErrorStatistics.of([r[f"{ang}_error_arcsec"] for r in rows])
        for ang in ("alpha", "gamma", "beta")
    }
    return StandResult(n, tuple(rows), errors)
