"""The measured mounting α̂, γ̂ with its GUM uncertainty (JCGM 100): a result a metrologist can sign.

:func:`mounting_result` takes the frame rows of a campaign or a replay (one instrument's launches,
:func:`avubench.bench.studies.launch.run_frame` or a replayed folder's rows) and the bench that
states the instrument's Type-B magnitudes, and returns a :class:`MountingResult`:

- the value: the mean over the launches of each launch's mean (``{solver}_{angle}_arcsec``);
- Type A: the launches' scatter, ``s / √n`` with ``s`` the standard deviation of the ``n`` launch
  means (ddof 1), ``ν = n − 1``. It holds every error that changes from launch to launch or frame
  to frame (jitter, drift, re-stabilisation, thermal change, angle-sensor noise, the image's noise);
- Type B: each error fixed per instrument, which no number of launches averages away, as its
  standard uncertainty from the bench times its sensitivity coefficient ∂α̂/∂p (the budget's
  sensitivities, :func:`avubench.bench.studies.budget.sensitivities`, at the bench's attitude):
  the mirror's passport (``campaign.passport_sigma_arcsec``, ``passport_h_sigma_arcsec``), the
  knowledge of the bores ρψ, ρθ (``bore_knowledge_arcsec``), and per gimbal axis the angle
  sensors' zero (``sensor_zero_arcsec``), scale (``sensor_scale_ppm`` times the axis's reading)
  and harmonic error (``sensor_harmonic_arcsec``: an amplitude of random phase, so σ/√2), each with
  ν = ∞. A source the bench sets to 0 is listed with u = 0;
- combined: ``u_c = √Σ (c_i u_i)²`` (uncorrelated), ν_eff by Welch–Satterthwaite, ``k`` the
  Student-t quantile at 95 % and ``U = k·u_c`` (:func:`avubench.bench.statistics.expanded`).

The camera's focal length and principal point, the reticle's position and the mounting's roll β_f
enter the solvers too (:data:`avubench.optics.sensitivity.PARAMETERS`), but the bench states no
uncertainty for them (it takes them as calibrated): they are not in the budget, and the budget
says so (:data:`NOT_STATED`). Angles in arcsec.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.records import Record
from avubench.bench.output.table import Column, Table
from avubench.bench.statistics import Contribution, Expanded, expanded
from avubench.optics.units import ARCSEC

__all__ = [
    "NOT_STATED",
    "MountingResult",
    "UncertaintyRow",
    "mounting_result",
    "mounting_results",
    "type_b_inputs",
    "uncertainty_json",
    "uncertainty_tables",
]

ANGLES = ("alpha", "gamma")
_AXES = ("phi", "psi", "theta")
_SYMBOL = {"alpha": "α", "gamma": "γ", "phi": "φ", "psi": "ψ", "theta": "θ"}

#: The inputs of the solvers that the bench takes as exactly known: not in the budget.
NOT_STATED = (
    "focal length, principal point and reticle position (the bench takes the camera as calibrated)",
    "the mounting's roll β_f (the exact solver assumes 0; a self-calibration measures it)",
)


@dataclass(frozen=True)
class UncertaintyRow(Record):
    """One row of the uncertainty budget: a source, its type (A or B), its standard uncertainty
    ``u`` in ``unit``, its sensitivity coefficients (arcsec of α̂, γ̂ per ``unit``), its
    contributions ``|c|·u`` (arcsec) and its degrees of freedom (``None``: ∞)."""

    source: str
    type: str
    u: float
    unit: str
    sensitivity_alpha: float
    sensitivity_gamma: float
    contribution_alpha_arcsec: float
    contribution_gamma_arcsec: float
    dof: float | None


def type_b_inputs(bench: BenchConfig) -> list[tuple[str, str, float]]:
    """The Type-B inputs of ``bench``: (source, parameter of
    :data:`avubench.optics.sensitivity.PARAMETERS`, standard uncertainty in its unit, arcsec)."""
    c = bench.campaign
    g = bench.gimbal_angles()
    out = [
        ("mirror passport A_KE", "passport_A", c.passport_sigma_arcsec),
        ("mirror passport h_KE", "passport_h", bench.resolved("campaign.passport_h_sigma_arcsec")),
        ("bore knowledge ρψ", "bore_rho_psi", c.bore_knowledge_arcsec),
        ("bore knowledge ρθ", "bore_rho_theta", c.bore_knowledge_arcsec),
    ]
    for axis in _AXES:
        reading = abs(getattr(g, axis)) / ARCSEC  # the axis's reading, arcsec
        out += [
            (f"angle-sensor zero, {_SYMBOL[axis]}", f"reading_{axis}", c.sensor_zero_arcsec),
            (f"angle-sensor scale, {_SYMBOL[axis]}", f"reading_{axis}", c.sensor_scale_ppm * 1e-6 * reading),
            (
                f"angle-sensor harmonic, {_SYMBOL[axis]}",
                f"reading_{axis}",
                c.sensor_harmonic_arcsec / math.sqrt(2),
            ),
        ]
    return out


@dataclass(frozen=True)
class MountingResult:
    """α̂, γ̂ of one solver with their GUM uncertainty (module docstring): ``alpha``, ``gamma``
    (:class:`~avubench.bench.statistics.Expanded`, arcsec; ``None`` where fewer than two launches
    leave the Type-A part unknown), the ``budget`` rows, and the launch count."""

    solver: str
    launches: int
    alpha: Expanded | None
    gamma: Expanded | None
    budget: tuple[UncertaintyRow, ...]
    values_arcsec: tuple[float, float]
    note: str = ""

    def to_json(self) -> dict[str, Any]:
        """``{"alpha_arcsec": {value, u, U, k, dof}, "gamma_arcsec": …, "solver", "launches", "level",
        "note"}``; without a Type A (one launch) u, U, k and dof are ``null``."""
        out: dict[str, Any] = {}
        for ang, e, v in zip(ANGLES, (self.alpha, self.gamma), self.values_arcsec, strict=True):
            none = {"value": v, "u": None, "U": None, "k": None, "dof": None}
            out[f"{ang}_arcsec"] = e.to_json() if e is not None else none
        return out | {"solver": self.solver, "launches": self.launches, "level": 0.95, "note": self.note}

    def statement(self) -> str:
        """The result in one sentence, arcsec: ``α̂ = 60.430″ ± 5.149″ (k = 2.03), γ̂ = … ± … (k = …):
        U = k·u_c at 95 % coverage (GUM), exact solver, 2 launches``; without a U (one launch), the
        values and why (:attr:`note`)."""
        said = []
        for ang, e, v in zip(ANGLES, (self.alpha, self.gamma), self.values_arcsec, strict=True):
            sym = f"{_SYMBOL[ang]}̂"
            said.append(
                f"{sym} = {v:.3f}″" if e is None else f"{sym} = {e.value:.3f}″ ± {e.U:.3f}″ (k = {e.k:.2f})"
            )
        known = [e for e in (self.alpha, self.gamma) if e is not None]
        how = f"U = k·u_c at {known[0].level * 100:g} % coverage (GUM)" if known else f"no U: {self.note}"
        launches = f"{self.launches} launch" + ("" if self.launches == 1 else "es")
        return f"{', '.join(said)}: {how}, {self.solver} solver, {launches}"

    def budget_json(self) -> list[dict[str, Any]]:
        """``uncertainty_budget``: one object per row (:class:`UncertaintyRow`'s fields)."""
        return [r.to_json() for r in self.budget]

    def table(self) -> Table:
        """The result: α̂, γ̂ ± U with u, k and ν_eff (—: unknown with one launch)."""
        rows = []
        for ang, e, v in zip(ANGLES, (self.alpha, self.gamma), self.values_arcsec, strict=True):
            if e is None:
                rows.append((f"{_SYMBOL[ang]}̂", v, math.nan, math.nan, math.nan, "—"))
            else:
                dof = f"{e.dof:.1f}" if math.isfinite(e.dof) else "∞"
                rows.append((f"{_SYMBOL[ang]}̂", e.value, e.u, e.U, e.k, dof))
        return Table(
            f"Result, {self.solver} solver: the mounting α̂, γ̂ ± U (95 %), {self.launches} launches",
            (
                Column(""),
                Column("value", "arcsec"),
                Column("u", "arcsec"),
                Column("U", "arcsec"),
                Column("k"),
                Column("ν_eff"),
            ),
            tuple(rows),
            note=self.note,
        )

    def budget_table(self) -> Table:
        """The uncertainty budget: each source's u, sensitivities and contributions."""
        rows = tuple(
            (
                r.source,
                r.type,
                r.u,
                r.unit,
                r.sensitivity_alpha,
                r.sensitivity_gamma,
                r.contribution_alpha_arcsec,
                r.contribution_gamma_arcsec,
                "∞" if r.dof is None else f"{r.dof:g}",
            )
            for r in self.budget
        )
        return Table(
            f"Uncertainty budget, {self.solver} solver (GUM)",
            (
                Column("source"),
                Column("type"),
                Column("u"),
                Column("unit"),
                Column("∂α̂/∂x", "″ per unit"),
                Column("∂γ̂/∂x", "″ per unit"),
                Column("to α̂", "arcsec"),
                Column("to γ̂", "arcsec"),
                Column("ν"),
            ),
            rows,
            note="Not in the budget, the bench stating no uncertainty for them: "
            + "; ".join(NOT_STATED)
            + ".",
        )


def mounting_result(
    rows: list[dict[str, Any]], bench: BenchConfig, solver: str = "exact", jacobian: Any = None
) -> MountingResult:
    """α̂, γ̂ of ``solver`` from ``rows`` with their uncertainty (module docstring). ``jacobian``:
    the sensitivities (:func:`avubench.bench.studies.budget.sensitivities`; computed at the
    bench's attitude when not given)."""
    from avubench.bench.studies.budget import sensitivities
    from avubench.bench.studies.launch import launch_means

    jac = (jacobian if jacobian is not None else sensitivities(bench))[solver].best
    means = {ang: launch_means(rows, f"{solver}_{ang}_arcsec") for ang in ANGLES}
    means = {ang: m[np.isfinite(m)] for ang, m in means.items()}
    n = min(len(m) for m in means.values())
    values = tuple(float(np.mean(means[a])) if len(means[a]) else math.nan for a in ANGLES)
    budget = []
    if n >= 2:  # Type A: the scatter of the launch means, one row per angle (it is α̂'s or γ̂'s own)
        for ang in ANGLES:
            u = float(np.std(means[ang], ddof=1)) / math.sqrt(len(means[ang]))
            c = (1.0, 0.0) if ang == "alpha" else (0.0, 1.0)
            budget.append(
                UncertaintyRow(
                    f"launch-to-launch scatter of {_SYMBOL[ang]}̂ (s/√n)",
                    "A",
                    u,
                    "arcsec",
                    *c,
                    c[0] * u,
                    c[1] * u,
                    float(len(means[ang]) - 1),
                )
            )
    for source, param, u in type_b_inputs(bench):
        ca, cg = jac["alpha"][param], jac["gamma"][param]
        budget.append(UncertaintyRow(source, "B", u, "arcsec", ca, cg, abs(ca) * u, abs(cg) * u, None))
    results: list[Expanded | None] = []
    for k, ang in enumerate(ANGLES):
        if n < 2 or not math.isfinite(values[k]):
            results.append(None)
            continue
        parts = [
            Contribution(
                r.source,
                r.u,
                r.sensitivity_alpha if ang == "alpha" else r.sensitivity_gamma,
                math.inf if r.dof is None else r.dof,
                r.type,
            )
            for r in budget
        ]
        results.append(expanded(values[k], parts))
    note = "" if n >= 2 else f"{n} launch: the launch-to-launch scatter (Type A) is unknown, so no U"
    return MountingResult(solver, n, results[0], results[1], tuple(budget), values, note)  # type: ignore[arg-type]


def mounting_results(
    rows: list[dict[str, Any]], bench: BenchConfig, jacobian: Any = None
) -> dict[str, MountingResult]:
    """:func:`mounting_result` of both solvers (``"paper"``, ``"exact"``), the sensitivities computed
    once (``jacobian``: already computed, e.g. by the budget at the same bench)."""
    from avubench.bench.studies.budget import sensitivities

    jac = jacobian if jacobian is not None else sensitivities(bench)
    return {solver: mounting_result(rows, bench, solver, jac) for solver in ("paper", "exact")}


def uncertainty_json(results: dict[str, MountingResult]) -> dict[str, Any]:
    """The JSON keys of a study's result: ``result`` (the exact solver's, the one to sign),
    ``uncertainty_budget`` (its rows) and ``results`` (by solver); nothing without results."""
    if not results:
        return {}
    main = results["exact"]
    return {
        "result": main.to_json(),
        "uncertainty_budget": main.budget_json(),
        "results": {s: r.to_json() | {"uncertainty_budget": r.budget_json()} for s, r in results.items()},
    }


def uncertainty_tables(results: dict[str, MountingResult]) -> list[Table]:
    """The exact solver's result and budget tables, then the paper solver's result."""
    if not results:
        return []
    out = [results["exact"].table(), results["exact"].budget_table()]
    return out + [r.table() for s, r in results.items() if s != "exact"]
