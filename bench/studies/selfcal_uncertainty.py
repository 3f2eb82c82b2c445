"""The self-calibration's whole error: each estimate with its GUM uncertainty (JCGM 100).

The fit's σ (:attr:`avubench.optics.selfcal.SelfcalFit.sigma`) is the noise's part alone: it treats
every frame's centroid as the chief ray's image plus white noise. Two more parts do not average
away over the frames of an attitude, and :func:`selfcal_uncertainty` adds them, each carried
through the weighted least squares (:meth:`avubench.optics.selfcal.SelfcalFit.shift`: how far the
estimate moves when the measured spots move):

- **the centroid's systematic error** at each attitude (:func:`attitude_systematics`): the
  centroid method on the attitude's noise-free mean frame (:func:`avubench.scenes.detector.expected_dn`
  of the render at the planned readings, PRNU and all, of the bench at the *fitted* values: the
  spots' sub-pixel phase is then known to thousandths of a pixel), less the chief ray's spot and
  the return shift the plan predicts (:func:`avubench.scenes.lit.vignetting_shift_px`). It holds
  the shift prediction's own error against the render and the method's pixel-phase bias (which
  follows the phase, so a render at the nominal mounting, pixels away, would not estimate it); it
  is the same for every seed, and χ² cannot see it. As GUM asks of a recognised systematic
  effect, the result is corrected for it (``corrections``); the correction comes from the bench's
  model of the optics, not from the stand's, so its standard uncertainty is taken as its whole
  size (u = |correction|);
- **what the bench fixes per instrument** (:func:`avubench.bench.studies.uncertainty.type_b_inputs`,
  the campaign's Type-B inputs): the mirror's passport, the knowledge of the bores, the angle
  sensors' zero, scale and harmonic error, each a standard uncertainty (arcsec) times the
  estimate's response to it. A parameter the self-calibration estimates absorbs its own error (a
  bore's knowledge does not matter where its ρ is estimated): the response says so by itself.

Each estimated parameter gets ``{value, u, U, k, dof}``, the value the fit's corrected
(Welch–Satterthwaite, 95 %,
:func:`avubench.bench.statistics.expanded`). Units: each parameter's own (:data:`PARAMETERS`);
spots px; angles arcsec.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import FROM_DERIVED, BenchConfig
from avubench.bench.output.table import Column, Table
from avubench.bench.statistics import Contribution, Expanded, expanded
from avubench.optics.geometry import GimbalAngles
from avubench.optics.selfcal import PARAMETERS, SelfcalFit, SelfcalModel
from avubench.optics.units import ARCSEC
from avubench.pipeline.plugins import Plugin

__all__ = ["BudgetRow", "SelfcalUncertainty", "attitude_systematics", "fitted_bench", "selfcal_uncertainty"]

_AXES = ("phi", "psi", "theta")


#: The bench keys of the parameters a self-calibration fits, and each parameter's value in the key's
#: unit (the zero offsets act on the readings instead; the principal point is an offset from the
#: CCD's centre).
_BENCH_KEYS = {
    "alpha": ("mounting.alpha_arcsec", 1.0), "gamma": ("mounting.gamma_arcsec", 1.0),
    "beta_f": ("mounting.beta_f_arcsec", 1.0), "rho_psi": ("gimbal.rho_psi_arcsec", 1.0),
    "rho_theta": ("gimbal.rho_theta_arcsec", 1.0), "focal_length": ("camera.focal_length_mm", 1e-3),
}  # fmt: skip


def fitted_bench(bench: BenchConfig, model: SelfcalModel, x: np.ndarray) -> BenchConfig:
    """``bench`` with the fitted values ``x`` of ``model``'s parameters (their units) put in.

    A key that the bench derives from its objective's prescription (``camera.focal_length_mm``
    behind ``camera.objective``: :data:`avubench.bench.config.DERIVED`) keeps the lens's value: a
    fitted focal length cannot be put into a prescription, and the frame rendered there is the lens's
    own. The fit's f then differs from the render's by its error (σ a few µm), which moves a spot
    by ``δf·t`` (t the field slope: a spot 100 px off the axis moves by 0.1 px per 50 µm of f)."""
    v = model.values(x)
    values = {key: v[n] * scale for n, (key, scale) in _BENCH_KEYS.items()
              if n in model.names and bench.origin_of(key) != FROM_DERIVED}  # fmt: skip
    cam = bench.camera
    if "cx" in model.names:
        values["camera.principal_offset_x_px"] = v["cx"] - (cam.width_px - 1) / 2.0
    if "cy" in model.names:
        values["camera.principal_offset_y_px"] = v["cy"] - (cam.height_px - 1) / 2.0
    return bench.with_values(values)


def attitude_systematics(
    bench: BenchConfig,
    model: SelfcalModel,
    x: np.ndarray,
    readings: list[GimbalAngles],
    shifts_px: list[tuple[float, float]],
    method: str | Plugin,
) -> np.ndarray:
    """``(A, 2)`` px: at each attitude's readings (rad), the centroid ``method`` gives on the
    noise-free mean frame of the bench at the fitted values ``x`` of ``model``, less that bench's
    chief-ray spot and the return shift the plan predicted, ``shifts_px`` (module docstring); NaN
    where the method finds nothing."""
    from avubench.optics.forward import predict_spot
    from avubench.pipeline.measure import measure
    from avubench.scenes.detector import expected_dn
    from avubench.scenes.render import render_frame

    fitted = fitted_bench(bench, model, x)
    inst, settings = fitted.instrument(), fitted.render_settings()
    z = model.state(x)[2]  # the fitted zero offsets (rad): the true angles are reading − zero
    out = np.full((len(readings), 2), math.nan)
    for i, (g, shift) in enumerate(zip(readings, shifts_px, strict=True)):
        true = g.offset(-z[0], -z[1], -z[2])
        frame = render_frame(inst, settings, true, seed=bench.selfcal.seed)
        chief = predict_spot(inst.geometry, true, inst.camera, inst.reticle_m).spot_px
        meas = measure(expected_dn(inst, frame.irradiance), inst, method, chief, solve=False)
        if meas.centroid is not None:
            out[i] = (meas.centroid.x - chief[0] - shift[0], meas.centroid.y - chief[1] - shift[1])
    return out


@dataclass(frozen=True)
class BudgetRow:
    """One source of the self-calibration's budget: its type, standard uncertainty ``u`` in
    ``unit``, each estimated parameter's sensitivity (its unit per ``unit``, by name) and
    contribution ``|c|·u`` (its unit), and the degrees of freedom (``None``: ∞)."""

    source: str
    type: str
    u: float
    unit: str
    sensitivity: dict[str, float]
    dof: float | None

    def contribution(self, name: str) -> float:
        """``|c|·u`` of parameter ``name``, in its unit."""
        return abs(self.sensitivity[name]) * self.u

    def to_json(self) -> dict[str, Any]:
        """``{source, type, u, unit, sensitivity_<name>…, contribution_<key>…, dof}``: the campaign's
        row (``sensitivity_alpha``, ``contribution_alpha_arcsec``) for each estimated parameter."""
        out: dict[str, Any] = {"source": self.source, "type": self.type, "u": self.u, "unit": self.unit}
        out |= {f"sensitivity_{n}": c for n, c in self.sensitivity.items()}
        out |= {f"contribution_{PARAMETERS[n].key}": self.contribution(n) for n in self.sensitivity}
        return out | {"dof": self.dof}


@dataclass(frozen=True)
class SelfcalUncertainty:
    """Each estimated parameter's result (``None`` where it is not identifiable) and the budget."""

    result: dict[str, Expanded | None]
    budget: tuple[BudgetRow, ...]
    systematic_px: tuple[tuple[float, float], ...]
    corrections: dict[str, float]
    #: The attitudes (indices into ``systematic_px``) whose noise-free frame gave the method no
    #: centroid: their systematic is unknown, their frames are not corrected for it, and it is not
    #: in the budget's RMS.
    systematic_missing: tuple[int, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """``result`` (``{key: {value, u, U, k, dof}}``, the fit corrected; ``null`` where not
        identifiable), ``corrections`` (added to the fit, by key), ``uncertainty_budget``,
        ``systematic_px`` (per attitude, x and y; ``null`` where unknown) and ``systematic_missing``
        (those attitudes' indices)."""
        return {
            "result": {PARAMETERS[n].key: (e.to_json() if e else None) for n, e in self.result.items()},
            "corrections": {PARAMETERS[n].key: c for n, c in self.corrections.items()},
            "uncertainty_budget": [r.to_json() for r in self.budget],
            "systematic_px": [[v if math.isfinite(v) else None for v in xy] for xy in self.systematic_px],
            "systematic_missing": list(self.systematic_missing),
        }

    def table(self) -> Table:
        """Each estimate ± U (95 %) with u, k and ν_eff."""
        rows = []
        for n, e in self.result.items():
            if e is None:
                rows.append((PARAMETERS[n].key, math.nan, math.nan, math.nan, math.nan, "not identifiable"))
            else:
                rows.append(
                    (
                        PARAMETERS[n].key,
                        e.value,
                        e.u,
                        e.U,
                        e.k,
                        f"{e.dof:.1f}" if math.isfinite(e.dof) else "∞",
                    )
                )
        return Table(
            "Result: each estimate ± U (95 %), the whole error",
            (
                Column("parameter"),
                Column("value", "own unit"),
                Column("u", "own unit"),
                Column("U", "own unit"),
                Column("k"),
                Column("ν_eff"),
            ),
            tuple(rows),
            note="value: the fit corrected for the centroid's systematic error at each attitude ("
            + ", ".join(f"{PARAMETERS[n].key} {c:+.4g}" for n, c in self.corrections.items())
            + "); u: the frames' noise (the fit's σ), that correction's own size and the bench's "
            "per-instrument errors, in quadrature (uncertainty budget)"
            + (
                f"; NOT corrected at {len(self.systematic_missing)} attitude(s) whose noise-free frame gave "
                "no centroid (systematic_missing)"
                if self.systematic_missing
                else ""
            ),
        )

    def budget_table(self) -> Table:
        """The budget: each source's u and its contribution to each estimate."""
        names = [n for n, e in self.result.items() if e is not None]
        rows = tuple(
            (
                r.source,
                r.type,
                r.u,
                r.unit,
                *(r.contribution(n) for n in names),
                "∞" if r.dof is None else f"{r.dof:g}",
            )
            for r in self.budget
        )
        cols = (
            Column("source"),
            Column("type"),
            Column("u"),
            Column("unit"),
            *(Column(f"to {PARAMETERS[n].key}", PARAMETERS[n].unit) for n in names),
            Column("ν"),
        )
        return Table("Uncertainty budget of the self-calibration (GUM)", cols, rows)


def _response(model: SelfcalModel, x: np.ndarray, readings: list[GimbalAngles], param: str) -> np.ndarray:
    """``(N, 2)`` px: how every frame's measured spot moves, against the model's, per arcsec by
    which the bench's value of ``param`` (a name of
    :func:`avubench.bench.studies.uncertainty.type_b_inputs`: ``passport_A``, ``passport_h``,
    ``bore_rho_psi``, ``bore_rho_theta``, ``reading_<axis>``) exceeds the truth: the campaign's sign
    (∂α̂/∂ the value the solver is given)."""
    base = model.spots(x, readings)
    if param.startswith("reading_"):
        # the reading exceeds the true angle: the spot is the one of reading − error
        d = [0.0, 0.0, 0.0]
        d[_AXES.index(param.removeprefix("reading_"))] = -ARCSEC
        return model.spots(x, [g.offset(*d) for g in readings]) - base
    field = {
        "passport_A": "ke_A",
        "passport_h": "ke_h",
        "bore_rho_psi": "rho_psi",
        "bore_rho_theta": "rho_theta",
    }[param]
    # the model is told a value 1″ above the truth; the spots stay the truth's
    told = dataclasses.replace(model.known, **{field: getattr(model.known, field) + ARCSEC})
    return base - dataclasses.replace(model, known=told).spots(x, readings)


def selfcal_uncertainty(
    bench: BenchConfig,
    model: SelfcalModel,
    fit: SelfcalFit,
    readings: list[GimbalAngles],
    attitude_of_frame: list[int],
    systematic_px: np.ndarray,
) -> SelfcalUncertainty:
    """The whole error of ``fit`` (module docstring), from its frames' ``readings`` (rad) and the
    attitude of each frame (an index into ``systematic_px``, :func:`attitude_systematics`); each
    source carried through the fit by :meth:`~avubench.optics.selfcal.SelfcalFit.shift`."""
    from avubench.bench.studies.uncertainty import type_b_inputs

    x = fit.values
    names = [n for n in fit.names if fit.info.sigma[n] is not None]
    index = {n: i for i, n in enumerate(fit.names)}

    def row(source: str, kind: str, u: float, unit: str, shift: np.ndarray, dof: float | None) -> BudgetRow:
        return BudgetRow(source, kind, u, unit, {n: float(shift[index[n]]) for n in names}, dof)

    noise = np.array([fit.info.sigma[n] or 0.0 for n in fit.names])
    rows = [
        row(
            "the frames' noise: the fit's σ (centroid and angle-sensor noise, × √max(1, χ²/ν))",
            "A",
            fit.scale,
            "× the noise model's σ",
            noise,
            float(fit.dof),
        )
    ]
    given = np.asarray(systematic_px, dtype=float).reshape(-1, 2)
    known = np.all(np.isfinite(given), axis=1)
    missing = tuple(int(i) for i in np.flatnonzero(~known))
    sys_px = np.where(known[:, None], given, 0.0)  # an unknown systematic: not corrected (flagged)
    u_sys = float(np.sqrt(np.mean(np.sum(sys_px[known] ** 2, axis=1)))) if known.any() else 0.0
    moved = fit.shift(sys_px[attitude_of_frame])
    rows.append(
        row(
            "centroid systematic at each attitude (noise-free frame − chief ray − predicted shift; "
            "u: its RMS over the attitudes)",
            "B",
            u_sys,
            "px",
            moved / u_sys if u_sys > 0 else np.zeros_like(moved),
            None,
        )
    )
    for source, param, u in type_b_inputs(bench):
        rows.append(
            row(
                source,
                "B",
                u,
                "arcsec",
                fit.shift(_response(model, x, readings, param)),
                None,
            )
        )
    result: dict[str, Expanded | None] = {n: None for n in fit.names}
    for n in names:
        parts = [
            Contribution(r.source, r.u, r.sensitivity[n], math.inf if r.dof is None else r.dof, r.type)
            for r in rows
        ]
        result[n] = expanded(float(x[index[n]] - moved[index[n]]), parts)
    corrections = {n: -float(moved[index[n]]) for n in names}
    return SelfcalUncertainty(
        result, tuple(rows), tuple((float(a), float(b)) for a, b in given), corrections, missing
    )
