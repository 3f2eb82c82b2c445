"""The analytic chain as reports: predict a spot, the paper solver's method error (METHOD.md §5–§7).

Each function returns a frozen result (:class:`Prediction`, :class:`MethodErrorStudy`) whose
``to_json()`` keys carry their units and whose ``tables()`` the CLI prints.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.truth import truth_record
from avubench.optics.forward import predict_spot
from avubench.optics.geometry import design_attitude
from avubench.optics.solvers import method_error
from avubench.optics.units import ARCSEC, DEG, to_arcsec
from avubench.pipeline.solve import gimbal_deg

__all__ = ["STUDY_OFFSETS_ARCSEC", "MethodErrorStudy", "Prediction", "method_error_study", "predict"]


def _kv(title: str, values: dict[str, Any]) -> Table:
    return Table.of(title, ("quantity", "value"), list(values.items()))


@dataclass(frozen=True)
class Prediction(Result):
    """The design autocollimation attitude and the gimbal angles used (deg), the offset between them
    and the paper solver's method error there (arcsec), and the truth record with the predicted spot."""

    design_attitude: dict[str, float]
    gimbal: dict[str, float]
    gimbal_offset_from_design_arcsec: dict[str, float]
    paper_method_error_arcsec: dict[str, float]
    truth: dict[str, Any]

    def tables(self) -> list[Table]:
        """The four parts as key–value tables (what ``avubench predict`` prints)."""
        return [
            _kv("design autocollimation attitude", self.design_attitude),
            _kv("gimbal angles used", {**self.gimbal, **self.gimbal_offset_from_design_arcsec}),
            _kv("paper solver's method error at this state", self.paper_method_error_arcsec),
            _kv("truth record", self.truth),
        ]

    def files(self) -> dict[str, Any]:
        """``predict.json`` (``avubench predict`` writes no file; its ``--json`` prints this)."""
        from avubench.bench.output.files import json_text

        return {"predict.json": json_text(self.to_json()) + "\n"}


@dataclass(frozen=True)
class MethodErrorStudy(Result):
    """The paper solver's method error over ``draws`` random nominal geometries drawn with ``seed``:
    per offset of :data:`STUDY_OFFSETS_ARCSEC`, the quantiles of max(|Δα|, |Δγ|) and every
    geometry's value, arcsec."""

    draws: int
    seed: int
    cases: dict[str, dict[str, Any]]

    def tables(self) -> list[Table]:
        """The quantiles per offset (what ``avubench method-error`` prints)."""
        cols = ("min", "q25", "median", "q75", "max")
        rows = [(label, *(c[k] for k in cols)) for label, c in self.cases.items()]
        return [
            Table.of(
                f"paper solver's method error max(|Δα|, |Δγ|), arcsec, over {self.draws} nominal geometries"
                f" (seed {self.seed}; A ∈ [0°, 90°], h ∈ [−60°, 60°], β ∈ [−180°, 180°];"
                " other angles from the bench)",
                ("offset from design", *cols),
                rows,
            )
        ]

    def files(self) -> dict[str, Any]:
        """``method_error.json`` (``avubench method-error`` writes no file; its ``--json`` prints this)."""
        from avubench.bench.output.files import json_text

        return {"method_error.json": json_text(self.to_json()) + "\n"}


def predict(bench: BenchConfig) -> Prediction:
    """Design attitude, gimbal angles used, the paper solver's method error and the truth record."""
    geom = bench.geometry()
    design = bench.design_gimbal()
    g = bench.gimbal_angles()
    spot = predict_spot(geom, g, bench.camera_model(), bench.reticle_m())
    d_alpha, d_gamma = method_error(geom, g)
    return Prediction(
        design_attitude=gimbal_deg(design),
        gimbal=gimbal_deg(g),
        gimbal_offset_from_design_arcsec={
            "phi_arcsec": to_arcsec(g.phi - design.phi),
            "psi_arcsec": to_arcsec(g.psi - design.psi),
            "theta_arcsec": to_arcsec(g.theta - design.theta),
        },
        paper_method_error_arcsec={"alpha_arcsec": to_arcsec(d_alpha), "gamma_arcsec": to_arcsec(d_gamma)},
        truth=truth_record(bench, g, spot),
    )


#: Gimbal offsets from the design attitude (φ, ψ, θ), arcsec, of the method-error study.
STUDY_OFFSETS_ARCSEC: dict[str, tuple[float, float, float]] = {
    "design": (0.0, 0.0, 0.0),
    "300″ on φ, ψ, θ": (300.0, 300.0, 300.0),
    "1000″ on φ, ψ, θ": (1000.0, 1000.0, 1000.0),
    "300″ on φ": (300.0, 0.0, 0.0),
    "300″ on ψ": (0.0, 300.0, 0.0),
    "300″ on θ": (0.0, 0.0, 300.0),
}


def method_error_study(bench: BenchConfig, draws: int = 200, seed: int = 20261213) -> MethodErrorStudy:
    """The paper solver's method error over random nominal geometries (METHOD.md §6).

    Draws ``draws`` nominal mountings A ∈ [0°, 90°], h ∈ [−60°, 60°], β ∈ [−180°, 180°] from
    ``numpy.random.default_rng(seed)``; every other angle is the bench's. For each offset of
    :data:`STUDY_OFFSETS_ARCSEC` it reports quantiles of ``max(|Δα|, |Δγ|)``, arcsec, and the
    per-geometry errors themselves.
    """
    from avubench.bench.limits import check_count

    check_count("draws", draws, limit="method_error_draws")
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
    return MethodErrorStudy(draws, seed, cases)
