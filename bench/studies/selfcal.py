"""Self-calibration on the bench: attitudes designed, every frame rendered and measured, parameters fitted.

:func:`plan_selfcal` designs the attitudes (:data:`[selfcal]` of the bench file): a raster of
``raster_size`` × ``raster_size`` steps of ``raster_step_arcsec`` on φ and ψ about each of
``family_points`` points of the family of autocollimation attitudes (θ turned by
``family_step_deg``, φ and ψ re-solved to keep the spot where it is at the design attitude:
:func:`avubench.optics.selfcal.family_attitude`), or, with ``optimise``, the D-optimal choice of
``attitudes`` per family point from a ``candidate_size``² grid over the raster's extent. An attitude
is kept when its readings are inside the gimbal limits, its spot on the CCD and the share of the
beam that comes back (:func:`avubench.scenes.lit.returned_fraction_at`) at least
``min_lit_fraction``. There the clipping of the defocused beam moves the spot's centroid off its
chief ray by up to 0.2 px on the default bench; the plan predicts that shift from the known geometry
(:func:`avubench.scenes.lit.vignetting_shift_px`) and the fit takes it off the measured centroids.
The plan's expected σ comes from the Fisher information at the nominal
values, before anything is rendered.

:func:`run_selfcal` then renders, detects and measures ``frames_per_attitude`` frames at each
attitude through the campaign's frame (:func:`avubench.bench.studies.launch.run_frame`: the
platform's jitter, the angle sensors' noise and quantisation, the source's flicker, all of
``[campaign]``; the readings carry the ``[selfcal]`` zero offsets), fits the ``estimate``
parameters by :func:`avubench.optics.selfcal.fit` from the nominal values, and returns a
:class:`SelfcalResult`, whose ``save(dir)`` writes ``selfcal.json``, ``selfcal_frames.csv`` and
``selfcal.html``. Angles in arcsec, spots in px.
"""

from __future__ import annotations

import dataclasses
import html
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.result import Result
from avubench.bench.output.table import Column, Table
from avubench.bench.studies.selfcal_uncertainty import (
    SelfcalUncertainty,
    attitude_systematics,
    selfcal_uncertainty,
)
from avubench.optics.geometry import GimbalAngles
from avubench.optics.selfcal import (
    PARAMETERS,
    Identifiability,
    SelfcalFit,
    SelfcalModel,
    d_optimal,
    family_attitude,
    fisher_information,
    fit,
    frame_covariances,
    identifiability,
)
from avubench.optics.units import ARCSEC, DEG, UM
from avubench.pipeline.plugins import Plugin

__all__ = [
    "SelfcalPlan", "SelfcalResult", "check_determined", "plan_selfcal", "run_selfcal", "selfcal_model",
    "truth_of",
]  # fmt: skip


def selfcal_model(bench: BenchConfig) -> SelfcalModel:
    """What the estimator knows of ``bench``: its geometry with α, γ, β_f at 0 (the nominal mounting),
    the passport and bore errors as the bench states them, the camera and reticle."""
    known = dataclasses.replace(bench.geometry(), alpha=0.0, gamma=0.0, beta_f=0.0)
    return SelfcalModel(known, bench.camera_model(), bench.reticle_m(), bench.selfcal.estimate)


def truth_of(bench: BenchConfig) -> dict[str, float]:
    """The bench's true value of each of :data:`PARAMETERS`, in its unit (the bench is the truth)."""
    m, g, s, cam = bench.mounting, bench.gimbal, bench.selfcal, bench.camera_model()
    cx, cy = cam.c_px
    return {
        "alpha": m.alpha_arcsec, "gamma": m.gamma_arcsec, "beta_f": m.beta_f_arcsec,
        "rho_psi": g.rho_psi_arcsec, "rho_theta": g.rho_theta_arcsec,
        "zero_phi": s.zero_phi_arcsec, "zero_psi": s.zero_psi_arcsec, "zero_theta": s.zero_theta_arcsec,
        "focal_length": cam.focal_length_m / UM, "cx": cx, "cy": cy,
    }  # fmt: skip


def reading_noise_arcsec(bench: BenchConfig) -> list[float]:
    """The angle sensors' noise σ of φ, ψ, θ, arcsec: ``campaign.sensor_noise_arcsec``, ψ's own
    ``sensor_noise_psi_arcsec`` where the bench sets it (as the campaign draws them)."""
    c = bench.campaign
    return [c.sensor_noise_arcsec, bench.resolved("campaign.sensor_noise_psi_arcsec"), c.sensor_noise_arcsec]


def reading_sigma_rad(bench: BenchConfig) -> list[float]:
    """The angle sensors' σ per axis (φ, ψ, θ), rad: the noise and the quantisation's ``q/√12`` together."""
    q = bench.campaign.sensor_quantum_arcsec / math.sqrt(12.0)
    return [math.hypot(n, q) * ARCSEC for n in reading_noise_arcsec(bench)]


def _limits(bench: BenchConfig) -> dict[str, float]:
    s = bench.selfcal
    return {
        "arcsec": s.identifiable_sigma_arcsec,
        "um": s.identifiable_sigma_um,
        "px": s.identifiable_sigma_px,
    }


def _named(
    bench: BenchConfig, info: Identifiability, sigma: dict[str, float | None]
) -> tuple[list[str], list[str]]:
    """Identifiable: estimable and its σ within ``identifiable_sigma_*`` of its unit; else not."""
    lim = _limits(bench)
    ok = [n for n in info.identifiable if (sigma[n] or math.inf) <= lim[PARAMETERS[n].unit]]
    return ok, [n for n in sigma if n not in ok]


@dataclass(frozen=True)
class Attitude:
    """A planned attitude: readings (rad), offsets from the design (arcsec), expected spot (px), lit share,
    and the shift (px) of the spot's centroid that the clipping of the defocused beam makes there
    (:func:`avubench.scenes.lit.vignetting_shift_px`, from the known geometry)."""

    index: int
    family: int
    readings: GimbalAngles
    offset_arcsec: tuple[float, float, float]
    spot_px: tuple[float, float]
    lit_fraction: float
    shift_px: tuple[float, float]

    def row(self) -> dict[str, Any]:
        """The attitude as a CSV/JSON row."""
        return {
            "attitude": self.index, "family": self.family,
            "d_phi_arcsec": self.offset_arcsec[0], "d_psi_arcsec": self.offset_arcsec[1],
            "d_theta_arcsec": self.offset_arcsec[2],
            "expected_x_px": self.spot_px[0], "expected_y_px": self.spot_px[1],
            "lit_fraction": self.lit_fraction,
            "vignetting_shift_x_px": self.shift_px[0], "vignetting_shift_y_px": self.shift_px[1],
        }  # fmt: skip


@dataclass(frozen=True)
class SelfcalPlan:
    """The attitudes, the candidates rejected (and why), and the expected identifiability."""

    attitudes: tuple[Attitude, ...]
    rejected: dict[str, int]
    frames_per_attitude: int
    expected: Identifiability
    identifiable: tuple[str, ...]
    unidentifiable: tuple[str, ...]
    optimised: bool

    def to_json(self) -> dict[str, Any]:
        """The attitudes' rows, the rejections, and the expected σ and identifiability."""
        return {
            "attitudes": [a.row() for a in self.attitudes],
            "rejected": self.rejected,
            "frames_per_attitude": self.frames_per_attitude,
            "optimised": self.optimised,
            "expected": self.expected.to_json(),
            "identifiable": list(self.identifiable),
            "unidentifiable": list(self.unidentifiable),
        }

    def table(self) -> Table:
        """The expected σ of each parameter, before anything is rendered."""
        rows = [
            (PARAMETERS[n].key, PARAMETERS[n].doc, s if s is not None else None,
             "yes" if n in self.identifiable else "no")
            for n, s in self.expected.sigma.items()
        ]  # fmt: skip
        n = len(self.attitudes)
        return Table.of(
            f"expected σ: {n} attitudes × {self.frames_per_attitude} frames"
            f"{' (D-optimal)' if self.optimised else ''}, Fisher information at the nominal values",
            ("parameter", "meaning", Column("σ", "own unit"), "identifiable"),
            rows,
            note=f"rank {self.expected.rank}, condition number {self.expected.condition_number:.3g} "
            f"(Fisher information scaled to unit diagonal); rejected candidates: {self.rejected or 'none'}",
        )


def _candidates(
    bench: BenchConfig, model: SelfcalModel
) -> list[tuple[int, GimbalAngles, tuple[float, float, float]]]:
    s = bench.selfcal
    design = bench.design_gimbal()
    n = s.candidate_size if s.optimise else s.raster_size
    half = (s.raster_size - 1) / 2.0 * s.raster_step_arcsec
    steps = np.linspace(-half, half, n) if n > 1 else np.zeros(1)
    out = []
    for k in range(s.family_points):
        d_theta = (k - (s.family_points - 1) / 2.0) * s.family_step_deg * DEG
        centre = family_attitude(model, design, d_theta) if d_theta else design
        for dp in steps:
            for ds in steps:
                g = centre.offset(float(dp) * ARCSEC, float(ds) * ARCSEC, 0.0)
                off = (
                    (g.phi - design.phi) / ARCSEC,
                    (g.psi - design.psi) / ARCSEC,
                    (g.theta - design.theta) / ARCSEC,
                )
                out.append((k, g, off))
    return out


def plan_selfcal(bench: BenchConfig) -> SelfcalPlan:
    """The attitudes and their expected σ (module docstring); no frame is rendered."""
    from avubench.scenes.lit import returned_fraction_at, vignetting_shift_px

    s = bench.selfcal
    model = selfcal_model(bench)
    x0 = model.nominal()
    nominal_inst = bench.with_values(
        {"mounting.alpha_arcsec": 0.0, "mounting.gamma_arcsec": 0.0, "mounting.beta_f_arcsec": 0.0}
    ).instrument()
    cam = model.camera
    rejected: dict[str, int] = {}
    kept: list[Attitude] = []
    for fam, g, off in _candidates(bench, model):
        spot = tuple(float(v) for v in model.spots(x0, [g])[0])
        why = None
        if abs(g.phi) > s.phi_limit_deg * DEG or abs(g.psi) > s.psi_limit_deg * DEG:
            why = "gimbal limit"
        elif not cam.in_frame(spot, margin_px=20.0):
            why = "spot off the CCD"
        lit = returned_fraction_at(nominal_inst, g) if why is None else 0.0
        if why is None and lit < s.min_lit_fraction:
            why = "not lit"
        if why is not None:
            rejected[why] = rejected.get(why, 0) + 1
            continue
        shift = vignetting_shift_px(nominal_inst, g)
        kept.append(Attitude(len(kept), fam, g, off, spot, lit, shift))  # type: ignore[arg-type]
    if not kept:
        raise ValueError("selfcal: no candidate attitude is inside the gimbal limits, on the CCD and lit")
    sig = reading_sigma_rad(bench)

    def info_of(atts: list[Attitude]) -> list[np.ndarray]:
        reads = [a.readings for a in atts]
        J = model.jacobian(x0, reads)
        cov = frame_covariances(model, x0, reads, s.centroid_sigma_px, sig)
        return [
            s.frames_per_attitude * fisher_information(J[i : i + 1], cov[i : i + 1]) for i in range(len(atts))
        ]

    per = info_of(kept)
    if s.optimise:
        chosen: list[int] = []
        for fam in sorted({a.family for a in kept}):
            idx = [i for i, a in enumerate(kept) if a.family == fam]
            pick = d_optimal([per[i] for i in idx], min(s.attitudes, len(idx)))
            chosen += [idx[p] for p in pick]
        kept = [dataclasses.replace(kept[i], index=k) for k, i in enumerate(chosen)]
        per = [per[i] for i in chosen]
    info = identifiability(model.names, np.sum(per, axis=0))
    ok, bad = _named(bench, info, info.sigma)
    return SelfcalPlan(tuple(kept), rejected, s.frames_per_attitude, info, tuple(ok), tuple(bad), s.optimise)


@dataclass(frozen=True)
class SelfcalResult(Result):
    """The plan, the fit, the truth, the frames' rows, the autodiff check and the machine."""

    plan: SelfcalPlan
    fit: SelfcalFit
    truth: dict[str, float]
    rows: tuple[dict[str, Any], ...]
    failed_frames: int
    identifiable: tuple[str, ...]
    unidentifiable: tuple[str, ...]
    sensitivities: str
    machine: str
    uncertainty: SelfcalUncertainty

    def to_json(self) -> dict[str, Any]:
        """``selfcal.json``: the fit's estimates against the truth, ``result`` (each estimate
        corrected for the centroid's systematic, ``corrections``, with its whole error, ``{value,
        u, U, k, dof}``), ``uncertainty_budget``, the fit's figures and the plan."""
        f, sigma = self.fit, self.fit.sigma
        est = {
            PARAMETERS[n].key: {"value": float(v), "sigma": sigma[n], "truth": self.truth[n],
                                "start": float(s0),
                                "z": (float(v) - self.truth[n]) / sigma[n] if sigma[n] else None}
            for n, v, s0 in zip(f.names, f.values, f.start, strict=True)
        }  # fmt: skip
        unc = self.uncertainty.to_json()
        return {
            "estimates": est,
            "result": unc["result"],
            "corrections": unc["corrections"],
            "uncertainty_budget": unc["uncertainty_budget"],
            "systematic_px": unc["systematic_px"],
            "systematic_missing": unc["systematic_missing"],
            "attitudes": len(self.plan.attitudes),
            "frames": len(self.rows) - self.failed_frames,
            "condition_number": f.info.condition_number,
            "correlations": f.info.correlations,
            "identifiable": list(self.identifiable),
            "unidentifiable": list(self.unidentifiable),
            "rank": f.info.rank,
            "null_combinations": list(f.info.null_combinations),
            "chi2": f.chi2,
            "dof": f.dof,
            "chi2_reduced": f.chi2_reduced,
            "failed_frames": self.failed_frames,
            "converged": f.success,
            "sensitivities": self.sensitivities,
            "plan": self.plan.to_json(),
            "machine": self.machine,
        }

    def table(self) -> Table:
        """Estimate, σ, truth and (estimate − truth)/σ per parameter."""
        sigma = self.fit.sigma
        rows = []
        for n, v in zip(self.fit.names, self.fit.values, strict=True):
            s = sigma[n]
            z = (v - self.truth[n]) / s if s else None
            rows.append((PARAMETERS[n].key, float(v), s, self.truth[n], z,
                         "yes" if n in self.identifiable else "no"))  # fmt: skip
        return Table.of(
            f"self-calibration: {len(self.plan.attitudes)} attitudes, "
            f"{len(self.rows) - self.failed_frames} frames",
            ("parameter", "estimate", "σ", "truth", "z = (est − truth)/σ", "identifiable"),
            rows,
            note=f"χ²/dof = {self.fit.chi2_reduced:.3f} ({self.fit.dof} dof); condition number "
            f"{self.fit.info.condition_number:.3g}; {self.sensitivities}",
        )

    def tables(self) -> list[Table]:
        """:meth:`table`, the result with its whole error and its budget."""
        return [self.table(), self.uncertainty.table(), self.uncertainty.budget_table()]

    def files(self) -> dict[str, Any]:
        """``selfcal_frames.csv``, ``selfcal.html`` and ``selfcal.json``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.tables_io import csv_text

        return {
            "selfcal_frames.csv": csv_text(list(self.rows)),
            "selfcal.html": self.report_html(),
            "selfcal.json": json_text(self.to_json()) + "\n",
        }

    def report_html(self) -> str:
        """The self-calibration report: the estimates beside the truth, the expected σ of the plan, the
        attitudes' spots on the CCD with their lit share, the frames' normalised residuals, and the
        covariance ellipses of the estimates."""
        from avubench.bench.output.report import figure_uri, html_table, img_html, page_html, pyplot

        result = self
        plt = pyplot()
        plan, fit, rows = result.plan, result.fit, result.rows
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
        ax = axes[0]
        xs = np.array([a.spot_px[0] for a in plan.attitudes])
        ys = np.array([a.spot_px[1] for a in plan.attitudes])
        sc = ax.scatter(
            xs, ys, c=[a.lit_fraction for a in plan.attitudes], cmap="viridis", vmin=0, vmax=1, s=60
        )
        fig.colorbar(sc, ax=ax, label="share of the beam returned")
        mx = np.array([r["x_px"] for r in rows], dtype=float)
        my = np.array([r["y_px"] for r in rows], dtype=float)
        ax.plot(mx, my, "k.", ms=2, label="measured spots")
        ax.set_xlabel("x_px (column)")
        ax.set_ylabel("y_px (row)")
        ax.invert_yaxis()
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=8)
        ax.set_title("attitudes: expected spots on the CCD")
        ax = axes[1]
        zx = np.array([r["normalised_x"] for r in rows], dtype=float)
        zy = np.array([r["normalised_y"] for r in rows], dtype=float)
        ax.plot(zx, ".", ms=3, label="whitened residual 1")
        ax.plot(zy, ".", ms=3, label="whitened residual 2")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel("frame")
        ax.set_ylabel("residual / σ")
        ax.legend(fontsize=8)
        ax.set_title(f"residuals (χ²/dof = {fit.chi2_reduced:.3f})")
        parts = [
            "<h1>avubench: self-calibration</h1>",
            f"<p>{len(plan.attitudes)} attitudes × {plan.frames_per_attitude} frames, each rendered, read by "
            f"the detector and measured by the pipeline; {result.failed_frames} frames failed. "
            f"{html.escape(result.sensitivities)}. Machine: {html.escape(result.machine)}</p>",
            html_table(result.table(), "Estimates against truth"),
            html_table(result.uncertainty.table()),
            html_table(result.uncertainty.budget_table()),
            html_table(plan.table(), "The plan's expected σ (before rendering)"),
            img_html("attitudes and residuals", figure_uri(fig)),
        ]
        names = fit.names
        pairs = [(i, j) for i in range(len(names)) for j in range(i + 1, len(names))][:3]
        sigma = fit.sigma
        pairs = [(i, j) for i, j in pairs if sigma[names[i]] is not None and sigma[names[j]] is not None]
        if pairs:
            fig, axes = plt.subplots(1, len(pairs), figsize=(3.6 * len(pairs), 3.4), squeeze=False)
            for ax, (i, j) in zip(axes[0], pairs, strict=True):
                idx = [i, j]
                m = fit.values[idx]
                cov = fit.covariance[np.ix_(idx, idx)]
                for k, ls in ((1.0, "-"), (2.0, "--"), (3.0, ":")):
                    _ellipse(ax, m, cov, k, color="C0", ls=ls, lw=1)
                ax.plot(*m, "C0o", ms=4, label="estimate")
                ax.plot(result.truth[names[i]], result.truth[names[j]], "rx", ms=8, label="truth")
                ax.set_xlabel(PARAMETERS[names[i]].key)
                ax.set_ylabel(PARAMETERS[names[j]].key)
                ax.legend(fontsize=7)
            parts.append(img_html("covariance ellipses (1, 2, 3 σ) about the estimates", figure_uri(fig)))
        return page_html("avubench selfcal", parts)


def _ellipse(ax: Any, mean: np.ndarray, cov: np.ndarray, k: float, **kw: Any) -> None:
    """The ``k``-σ ellipse of 2 × 2 covariance ``cov`` about ``mean`` on ``ax``."""
    lam, V = np.linalg.eigh(cov)
    t = np.linspace(0.0, 2.0 * math.pi, 100)
    pts = V @ (k * np.sqrt(np.clip(lam, 0.0, None))[:, None] * np.vstack([np.cos(t), np.sin(t)]))
    ax.plot(mean[0] + pts[0], mean[1] + pts[1], **kw)


def _frame_draws(bench: BenchConfig, plan: SelfcalPlan) -> list[Any]:
    """The frames at each attitude: jitter, sensor noise + zero offsets, quantisation, flicker, seed."""
    from avubench.bench.studies.launch import FrameDraw, _quantise

    c, s, m, k = bench.campaign, bench.selfcal, bench.mounting, bench.mirror
    zero = np.array([s.zero_phi_arcsec, s.zero_psi_arcsec, s.zero_theta_arcsec]) * ARCSEC
    q = c.sensor_quantum_arcsec * ARCSEC
    draws = []
    for a in plan.attitudes:
        rng = np.random.default_rng([s.seed, a.index])
        for f in range(s.frames_per_attitude):
            true = a.readings.offset(*(rng.normal(0.0, c.jitter_arcsec, 3) * ARCSEC))
            noise = rng.normal(0.0, reading_noise_arcsec(bench), 3) * ARCSEC + zero
            read = GimbalAngles(
                *(_quantise(t + e, q) for t, e in zip((true.phi, true.psi, true.theta), noise, strict=True))
            )
            flicker = max(0.0, 1.0 + float(rng.normal(0.0, c.flicker_percent / 100.0)))
            seed = int(rng.integers(0, 2**31 - 1))
            draws.append(FrameDraw(0, a.index, f, f * c.frame_period_s, true, read, flicker,
                                   m.alpha_arcsec, m.gamma_arcsec, k.ke_A_arcsec, k.ke_h_arcsec,
                                   seed))  # fmt: skip
    return draws


def _autodiff_check(model: SelfcalModel, fit: SelfcalFit, readings: list[GimbalAngles]) -> str:
    """How the sensitivities were taken, and the largest |autodiff − finite difference|, px per unit,
    at the solution of ``fit`` (its finite-difference Jacobian, taken there once)."""
    from avubench.optics.selfcal import jacobian_autodiff
    from avubench.scenes.variant import autodiff_backend

    backend = autodiff_backend()
    if backend is None or model.camera.has_distortion:
        return "sensitivities by central finite differences (no drjit autodiff here, or lens distortion)"
    diff = float(np.max(np.abs(jacobian_autodiff(model, fit.values, readings, backend) - fit.jacobian)))
    return (
        f"sensitivities by central finite differences, checked against drjit autodiff ({backend}, "
        f"float64, forward mode): largest difference {diff:.2g} px per unit"
    )


def check_determined(plan: SelfcalPlan) -> None:
    """A ``ValueError`` (one line) naming the parameters ``plan``'s attitudes cannot determine: its
    Fisher information is rank-deficient, i.e. its condition number (scaled to unit diagonal)
    exceeds ``1 / NULL_RATIO`` (:func:`avubench.optics.selfcal.identifiability`). What ``--plan-only``
    reports is what decides: the run's fit, at noisy readings, would show a rank the plan has not."""
    info = plan.expected
    if info.rank == len(info.sigma):
        return
    names = ", ".join(PARAMETERS[n].key for n in info.unidentifiable)
    raise ValueError(
        f"selfcal: the plan's {len(plan.attitudes)} attitudes cannot determine {names} (rank {info.rank} "
        f"of {len(info.sigma)}, condition number {info.condition_number:.3g}); add attitudes "
        "(selfcal.raster_size, selfcal.family_points) or estimate fewer parameters (selfcal.estimate)"
    )


def run_selfcal(
    bench: BenchConfig,
    method: str | Plugin = "mle",
    progress: Progress | None = None,
) -> SelfcalResult:
    """Plan, render and measure every frame, and fit (module docstring); nothing is written
    (:meth:`SelfcalResult.save`: ``selfcal.json``, ``selfcal_frames.csv``, ``selfcal.html``)."""
    from avubench.bench.studies.launch import run_frame

    plan = plan_selfcal(bench)
    check_determined(plan)  # before any frame is rendered
    draws = _frame_draws(bench, plan)
    step = counter(progress, "selfcal", len(draws))
    rows = []
    for d in draws:
        r = run_frame(bench, d, method)
        rows.append({"attitude": d.segment, "frame": d.frame, "seed": d.seed,
                     "reading_phi_deg": d.readings.phi / DEG, "reading_psi_deg": d.readings.psi / DEG,
                     "reading_theta_deg": d.readings.theta / DEG,
                     "flags": r["flags"], "x_px": r["x_px"], "y_px": r["y_px"],
                     "vignetting_shift_x_px": plan.attitudes[d.segment].shift_px[0],
                     "vignetting_shift_y_px": plan.attitudes[d.segment].shift_px[1]})  # fmt: skip
        step()
    good = [i for i, r in enumerate(rows) if math.isfinite(r["x_px"]) and math.isfinite(r["y_px"])]
    if len(good) < 2:
        raise ValueError(f"selfcal: only {len(good)} of {len(rows)} frames were measured; nothing to fit")
    model = selfcal_model(bench)
    readings = [draws[i].readings for i in good]
    shift = {a.index: a.shift_px for a in plan.attitudes}
    # The centroid less the shift the known geometry's clipping predicts: the model's chief ray.
    measured = np.array([[rows[i]["x_px"], rows[i]["y_px"]] for i in good]) - np.array(
        [shift[draws[i].segment] for i in good]
    )
    s = bench.selfcal
    result_fit = fit(model, readings, measured, s.centroid_sigma_px, reading_sigma_rad(bench))
    fitted = model.spots(result_fit.values, readings)
    for k, i in enumerate(good):
        rows[i] |= {"fit_x_px": fitted[k, 0], "fit_y_px": fitted[k, 1],
                    "residual_x_px": result_fit.residuals_px[k, 0],
                    "residual_y_px": result_fit.residuals_px[k, 1],
                    "normalised_x": result_fit.normalised[k, 0],
                    "normalised_y": result_fit.normalised[k, 1]}  # fmt: skip
    for i in set(range(len(rows))) - set(good):
        rows[i] |= {k: math.nan for k in ("fit_x_px", "fit_y_px", "residual_x_px", "residual_y_px",
                                          "normalised_x", "normalised_y")}  # fmt: skip
    ok, bad = _named(bench, result_fit.info, result_fit.sigma)
    systematic = attitude_systematics(
        bench, model, result_fit.values, [a.readings for a in plan.attitudes],
        [a.shift_px for a in plan.attitudes], method,
    )  # fmt: skip
    unc = selfcal_uncertainty(
        bench, model, result_fit, readings, [draws[i].segment for i in good], systematic
    )
    return SelfcalResult(
        plan, result_fit, truth_of(bench), tuple(rows), len(rows) - len(good), tuple(ok), tuple(bad),
        _autodiff_check(model, result_fit, readings), machine_description(), unc,
    )  # fmt: skip
