"""The error sources that explain a measured σ table (``avubench fit-table``; docs/CAMPAIGN.md).

A table (TOML: ``ue_arcsec``, optional ``launches`` and ``frames_per_launch``, one
``[[instrument]]`` per instrument with ``name``, ``within_alpha``, ``within_gamma``,
``between_alpha``, ``between_gamma`` in у.е.) is the paper's kind of result: σ within a launch
(frame level) and from launch to launch, exact solver. For each instrument, the magnitudes of
the :data:`FIT_SOURCES` named (bench keys, arcsec) are fitted to it by a variance model

    σ²_c = Σ_k A_ck m_k² + F_c,     c ∈ (within α, within γ, between α, between γ),

where ``A_ck`` comes from the autodiff sensitivities of the exact solver at the bench's attitude
(:func:`bench.studies.budget.sensitivities`): a per-frame source (angle-sensor noise, the
mounting's wander) feeds "within" by its sensitivity squared and "between" by that over the
frames of a launch; a per-launch source (the thermal change) feeds "between" only. ``F_c`` is
what the bench's other sources give (quantisation, q²/12 through the same sensitivities, and the
fit sources not fitted, at their bench values). The fit is non-negative least squares on
``m_k²``, each cell weighted by its σ²'s sampling uncertainty ``σ²·√(2/n)`` (n, the degrees of freedom:
launches × (frames − 1) within, launches − 1 between).
A source is *identifiable* when no direction of the model's null space
touches it; else it is reported with the sources it cannot be told from, and only their
combination (what they add to each cell) is identified: the bench written gets one split of
it, which the result names (:attr:`ModelFit.combinations`). Each measured σ comes with its 95 %
interval, χ² with its n (:func:`cell_dof`: the table's ``launches`` and ``frames_per_launch``,
assumed where its source does not state them); the fit says how many independent combinations
it set (the rank of the sources it left above 0), so how many degrees of freedom the measured
against the predicted σ test: none where it is *exactly determined* (as many as cells: then
predicted = measured by construction, a check of nothing). ``mc_launches`` > 0 refines the
fit once by a Monte Carlo campaign of that many launches through the whole chain (render,
detector, pipeline) at the fitted bench: the difference between the simulated and the modelled
σ² (the render's floor, segment-to-segment offsets) is added to ``F`` and the fit is repeated;
the simulated σ's come with their own intervals. Angles in arcsec, or у.е. where named.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.limits import check_count
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.result import Result
from avubench.bench.output.table import Column, Table, interval_text
from avubench.bench.studies.cluster import Tasks

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "CELLS",
    "DEFAULT_SOURCES",
    "FIT_SOURCES",
    "PAPER_TABLE_FILE",
    "FitResult",
    "InstrumentFit",
    "MeasuredTable",
    "ModelFit",
    "cell_dof",
    "fit_instrument",
    "read_table",
    "run_fit_table",
]

CELLS = ("within_alpha", "within_gamma", "between_alpha", "between_gamma")
#: The top-level keys of a table file.
TABLE_KEYS = ("ue_arcsec", "launches", "frames_per_launch", "instrument")
#: The paper's own table, shipped with the package.
PAPER_TABLE_FILE = Path(__file__).parents[1] / "paper_table.toml"
#: The sources fit-table can fit, bench key → meaning.
FIT_SOURCES = {
    "campaign.sensor_noise_arcsec": (
        "angle-sensor noise of φ, θ (and ψ where its own key is not fitted), per frame"
    ),
    "campaign.sensor_noise_psi_arcsec": "angle-sensor noise of ψ, per frame",
    "campaign.wander_alpha_arcsec": "wander of the mounting α on its seats, per frame",
    "campaign.wander_gamma_arcsec": "wander of the mounting γ on its seats, per frame",
    "campaign.thermal_arcsec": "thermal change of α (and γ where its own key is not fitted), per launch",
    "campaign.thermal_gamma_arcsec": "thermal change of γ, per launch",
}
DEFAULT_SOURCES = tuple(FIT_SOURCES)
_NULL_TOL = 1e-9


@dataclass(frozen=True)
class MeasuredTable:
    """A σ table: у.е. in arcsec, the protocol's counts, (name, cell → у.е.) per instrument."""

    ue_arcsec: float
    launches: int
    frames_per_launch: int
    instruments: tuple[tuple[str, dict[str, float]], ...]


def read_table(path: str | Path) -> MeasuredTable:
    """The table in ``path`` (module docstring); a ``ValueError`` with one line if it is not one."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{p}: cannot read the table ({e.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{p}: not TOML ({str(e).splitlines()[0]})") from None

    def positive(
        where: dict[str, Any], key: str, what: str, default: Any = None, integer: bool = False
    ) -> Any:
        v = where.get(key, default)
        ok = isinstance(v, int) if integer else isinstance(v, (int, float))
        if v is None or isinstance(v, bool) or not ok or not math.isfinite(v) or v <= 0:
            raise ValueError(
                f"{p}: {what}{key} must be a positive {'integer' if integer else 'number'}; got {v!r}"
            )
        return v

    def known(where: dict[str, Any], allowed: tuple[str, ...], what: str) -> None:
        for key in where:
            if key not in allowed:
                raise ValueError(f"{p}: unknown key {what}{key!r}; keys allowed: {', '.join(allowed)}")

    known(data, TABLE_KEYS, "")
    ue = float(positive(data, "ue_arcsec", ""))
    launches = positive(data, "launches", "", 10, integer=True)
    if launches < 2:
        raise ValueError(f"{p}: launches must be at least 2 (σ from launch to launch needs two)")
    frames = positive(data, "frames_per_launch", "", 75, integer=True)
    insts = data.get("instrument")
    if not isinstance(insts, list) or not insts:
        raise ValueError(f"{p}: no [[instrument]] tables")
    out, names = [], set()
    for i, inst in enumerate(insts):
        if not isinstance(inst, dict):
            raise ValueError(f"{p}: instrument {i + 1} must be a table ([[instrument]]); got {inst!r}")
        known(inst, ("name", *CELLS), f"in instrument {i + 1}: ")
        name = inst.get("name")
        if not isinstance(name, str) or not name or not all(ch.isalnum() or ch in "-_." for ch in name):
            raise ValueError(
                f"{p}: instrument {i + 1}: name must be letters, digits, '-', '_' or '.'; got {name!r}"
            )
        if name in names:
            raise ValueError(f"{p}: instrument name {name!r} given twice")
        names.add(name)
        out.append((name, {c: float(positive(inst, c, f"instrument {name!r}: ")) for c in CELLS}))
    return MeasuredTable(ue, launches, frames, tuple(out))


def _model(bench: BenchConfig, keys: tuple[str, ...], frames: int) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (4 × len(keys), arcsec² per arcsec² of each key) and ``F`` (4, arcsec²) (module docstring)."""
    from avubench.bench.studies.budget import sensitivities

    jac = sensitivities(bench)["exact"].best
    c = bench.campaign
    s2 = np.array(
        [[jac[a][f"reading_{ax}"] ** 2 for ax in ("phi", "psi", "theta")] for a in ("alpha", "gamma")]
    )
    psi_shared = "campaign.sensor_noise_psi_arcsec" not in keys and c.sensor_noise_psi_arcsec is None
    tg_shared = "campaign.thermal_gamma_arcsec" not in keys and c.thermal_gamma_arcsec is None

    def frame_level(within: np.ndarray) -> np.ndarray:
        return np.concatenate([within, within / frames])

    cols = {
        "campaign.sensor_noise_arcsec": frame_level(s2 @ np.array([1.0, float(psi_shared), 1.0])),
        "campaign.sensor_noise_psi_arcsec": frame_level(s2 @ np.array([0.0, 1.0, 0.0])),
        "campaign.wander_alpha_arcsec": frame_level(np.array([1.0, 0.0])),
        "campaign.wander_gamma_arcsec": frame_level(np.array([0.0, 1.0])),
        "campaign.thermal_arcsec": np.array([0.0, 0.0, 1.0, float(tg_shared)]),
        "campaign.thermal_gamma_arcsec": np.array([0.0, 0.0, 0.0, 1.0]),
    }
    shared = {"campaign.sensor_noise_psi_arcsec": psi_shared, "campaign.thermal_gamma_arcsec": tg_shared}
    fixed = frame_level(s2 @ np.full(3, c.sensor_quantum_arcsec**2 / 12.0))
    for k, col in cols.items():
        if k not in keys and not shared.get(k, False):
            fixed = fixed + max(_value(bench, k), 0.0) ** 2 * col
    return np.column_stack([cols[k] for k in keys]), fixed


def _value(bench: BenchConfig, key: str) -> float:
    return float(bench.resolved(key))


def cell_dof(launches: int, frames_per_launch: int) -> dict[str, int]:
    """The degrees of freedom of each measured σ (cell → dof) of ``launches`` launches of
    ``frames_per_launch`` frames: ``launches × (frames_per_launch − 1)`` within a launch,
    ``launches − 1`` from launch to launch."""
    within, between = launches * (frames_per_launch - 1), launches - 1
    return {c: within if c.startswith("within") else between for c in CELLS}


@dataclass(frozen=True)
class ModelFit:
    """The variance model fitted to one instrument's cells (:func:`fit_instrument`).

    ``sources``: key → ``{value, sigma, identifiable}`` (arcsec), or for a source the table cannot
    tell from others ``{value: None, sigma: None, identifiable: False, combined_with,
    combination_ue, bench_value}``; ``combinations``: each group of such sources (``sources``),
    the split of it the fitted bench uses (``bench_split_arcsec``, key → arcsec: one of many that
    fit as well) and what the group adds to each cell (``adds_ue``, у.е.); ``predicted``: σ per
    cell (arcsec, in :data:`CELLS` order); ``bench``: the fitted bench. ``parameters``: the
    independent combinations of the sources the fit sets (the rank of the columns of the sources
    left free, above 0, by the non-negative fit), so ``len(CELLS) − parameters`` degrees of freedom
    test the model (0: *exactly determined*, predicted = measured by construction); ``forced``:
    per cell, whether the fit reproduces it by construction whatever was measured (its leverage
    is 1); ``chi2``: Σ of the weighted residuals², each cell's σ² against its sampling σ."""

    sources: dict[str, dict[str, Any]]
    combinations: tuple[dict[str, Any], ...]
    predicted: np.ndarray
    bench: BenchConfig
    parameters: int
    forced: tuple[bool, ...]
    chi2: float

    @property
    def dof(self) -> int:
        """The degrees of freedom left to test the model: cells − :attr:`parameters`."""
        return len(CELLS) - self.parameters

    @property
    def exactly_determined(self) -> bool:
        """Whether the fit has as many independent combinations as cells (predicted = measured)."""
        return self.dof == 0


def _groups(sources: dict[str, dict[str, Any]]) -> list[list[str]]:
    """The groups of the sources not identifiable alone (each with those it cannot be told
    from, merged where they share one), in the sources' order."""
    groups: list[set[str]] = []
    for k, s in sources.items():
        if s["identifiable"]:
            continue
        g = {k, *s["combined_with"]}
        for other in [o for o in groups if o & g]:
            g |= other
            groups.remove(other)
        groups.append(g)
    order = list(sources)
    return sorted((sorted(g, key=order.index) for g in groups), key=lambda g: order.index(g[0]))


@dataclass(frozen=True)
class InstrumentFit:
    """One instrument's fit: its ``measured`` cells (у.е.), the model fitted to them (``fit``,
    :class:`ModelFit`), the table's ``ue_arcsec`` and the protocol counts its σ's assume
    (``launches`` launches of ``frames_per_launch`` frames, assumed where the table's source does not
    say them), and after a Monte Carlo refinement the ``simulated`` σ's (у.е.) with their 95 %
    intervals (``simulated_ci95_arcsec``, arcsec, χ² with the dof of the refinement's own launches).
    The predicted cells, the sources and the fitted bench are the fit's (:attr:`predicted`,
    :attr:`sources`, :attr:`bench`); each measured σ's dof and interval follow from the counts
    (:attr:`dof`, :attr:`measured_ci95_arcsec`)."""

    name: str
    measured: dict[str, float]
    fit: ModelFit
    ue_arcsec: float
    launches: int
    frames_per_launch: int
    simulated: dict[str, float] | None = None
    simulated_ci95_arcsec: dict[str, list[float] | None] | None = None

    @property
    def predicted(self) -> dict[str, float]:
        """The predicted σ per cell, у.е."""
        return {c: float(p) / self.ue_arcsec for c, p in zip(CELLS, self.fit.predicted, strict=True)}

    @property
    def sources(self) -> dict[str, dict[str, Any]]:
        """Each source's fit (:attr:`ModelFit.sources`)."""
        return self.fit.sources

    @property
    def bench(self) -> BenchConfig:
        """The fitted bench (the one ``bench_<name>.toml`` holds)."""
        return self.fit.bench

    @property
    def dof(self) -> dict[str, int]:
        """Each measured σ's degrees of freedom under the counts (:func:`cell_dof`)."""
        return cell_dof(self.launches, self.frames_per_launch)

    @property
    def measured_ci95_arcsec(self) -> dict[str, list[float]]:
        """Each measured σ's 95 % interval, arcsec, by χ² with its :attr:`dof`
        (:func:`avubench.bench.statistics.sigma_ci95`)."""
        from avubench.bench.statistics import sigma_ci95

        return {c: list(sigma_ci95(self.measured[c] * self.ue_arcsec, n)) for c, n in self.dof.items()}

    def predicted_inside(self) -> dict[str, bool]:
        """Whether each predicted σ lies inside the measured σ's 95 % interval."""
        return {
            c: bool(lo <= self.predicted[c] * self.ue_arcsec <= hi)
            for c, (lo, hi) in self.measured_ci95_arcsec.items()
        }

    def to_json(self) -> dict[str, Any]:
        """``name``, ``measured``, ``predicted`` (у.е.), ``sources``, ``combinations``, the counts the
        σ's assume (``launches``, ``frames_per_launch``, ``dof`` per cell), ``measured_ci95_arcsec``,
        ``predicted_inside``, ``fit`` (``parameters``, ``dof``, ``exactly_determined``,
        ``forced`` per cell, ``chi2``), and ``simulated``, ``simulated_ci95_arcsec`` after a
        refinement."""
        f = self.fit
        out = {
            "name": self.name,
            "measured": self.measured,
            "predicted": self.predicted,
            "sources": self.sources,
            "combinations": list(f.combinations),
            "launches": self.launches,
            "frames_per_launch": self.frames_per_launch,
            "dof": self.dof,
            "measured_ci95_arcsec": self.measured_ci95_arcsec,
            "predicted_inside": self.predicted_inside(),
            "fit": {
                "cells": len(CELLS),
                "parameters": f.parameters,
                "dof": f.dof,
                "exactly_determined": f.exactly_determined,
                "forced": dict(zip(CELLS, f.forced, strict=True)),
                "chi2": f.chi2,
            },
        }
        if self.simulated is not None:
            out |= {"simulated": self.simulated, "simulated_ci95_arcsec": self.simulated_ci95_arcsec}
        return out

    def fit_note(self) -> str:
        """What the comparison of measured and predicted tests: nothing where the fit is exactly
        determined, else its degrees of freedom and χ²."""
        f, n = self.fit, len(CELLS)
        fitted = (
            f"{f.parameters} independent combination{'' if f.parameters == 1 else 's'} of the sources fitted"
        )
        if f.exactly_determined:
            return (
                f"Exactly determined: {n} cells, {fitted}, so predicted = measured by construction; "
                "the fit tests nothing, it only shares each cell among the sources"
            )
        forced = [c for c, x in zip(CELLS, f.forced, strict=True) if x]
        dof = f"{f.dof} degrees of freedom test" if f.dof > 1 else "1 degree of freedom tests"
        return (
            f"{n} cells, {fitted}: {dof} the model, "
            f"χ² = {f.chi2:.3g} (each cell's σ² against its sampling σ)"
            + (f"; {', '.join(forced)} reproduced by construction" if forced else "")
        )

    def cells_table(self) -> Table:
        """Measured σ with its 95 % interval and dof, against predicted (and simulated), у.е."""
        ue = self.ue_arcsec
        inside = self.predicted_inside()
        rows = []
        for c, forced in zip(CELLS, self.fit.forced, strict=True):
            said = "by construction" if forced else ("yes" if inside[c] else "no")
            row = [c, self.measured[c], interval_text(self.measured_ci95_arcsec[c], ue), self.dof[c],
                   self.predicted[c], said]  # fmt: skip
            if self.simulated is not None:
                sim_ci = (self.simulated_ci95_arcsec or {}).get(c)
                row += [self.simulated[c], interval_text(sim_ci, ue)]
            rows.append(row)
        cols: list[Column | str] = [
            "cell",
            Column("measured", "у.е."),
            Column("its 95 % interval", "у.е."),
            "dof",
            Column("predicted", "у.е."),
            "predicted inside",
        ]
        if self.simulated is not None:
            cols += [Column("simulated", "у.е."), Column("its 95 % interval", "у.е.")]
        title = (
            f"instrument {self.name}: measured against predicted (1 у.е. = {ue:g}″); the measured σ's "
            f"assume {self.launches} launches of {self.frames_per_launch} frames"
        )
        note = (
            f"{self.fit_note()}. 95 % intervals by χ² with each σ's dof: launches × (frames − 1) within "
            "a launch, launches − 1 from launch to launch"
        )
        return Table.of(title, cols, rows, note=note)

    def table(self) -> Table:
        """Each source's fitted magnitude and σ; for a source not identifiable alone, the value the
        fitted bench uses, its combination's split (one of many), the combination named in the note."""
        combos = self.fit.combinations
        number = {k: i for i, g in enumerate(combos, 1) for k in g["sources"]}
        rows = []
        for k, s in self.sources.items():
            if s["identifiable"]:
                rows.append((k, s["value"], s["sigma"], ""))
            else:
                note = f"not identifiable alone: the fitted bench's split of combination {number[k]}"
                rows.append((k, s["bench_value"], None, note))
        said = [
            f"combination {i}, {' + '.join(g['sources'])}, adds (у.е.) "
            + ", ".join(f"{c} {v:.3g}" for c, v in g["adds_ue"].items())
            for i, g in enumerate(combos, 1)
        ]
        note = (
            "The table cannot separate a combination's sources: any split of it that adds the same to "
            "each cell fits as well, and the fitted bench uses the values above; " + "; ".join(said)
            if said
            else ""
        )
        return Table.of(f"instrument {self.name}: the sources fitted",
                        ("source", "value, arcsec", "σ, arcsec", "note"), rows, note=note)  # fmt: skip

    def tables(self) -> list[Table]:
        """:meth:`cells_table`, then :meth:`table`."""
        return [self.cells_table(), self.table()]


def fit_instrument(
    bench: BenchConfig,
    table: MeasuredTable,
    name: str,
    measured: dict[str, float],
    keys: tuple[str, ...] = DEFAULT_SOURCES,
    extra_fixed: np.ndarray | None = None,
) -> ModelFit:
    """The variance model fitted to one instrument's ``measured`` cells (у.е.): its sources, the
    predicted σ (arcsec, per cell), the fitted bench and what the fit leaves to test (:class:`ModelFit`)."""
    from scipy.optimize import nnls

    A, fixed = _model(bench, keys, table.frames_per_launch)
    if extra_fixed is not None:
        fixed = fixed + extra_fixed
    sig = np.array([measured[c] for c in CELLS]) * table.ue_arcsec
    dof = cell_dof(table.launches, table.frames_per_launch)
    n = np.array([dof[c] for c in CELLS], dtype=float)
    u = sig**2 * np.sqrt(2.0 / n)  # the sampling σ of a sample variance with n degrees of freedom
    W = 1.0 / u
    Aw = A * W[:, None]
    v, _ = nnls(Aw, (sig**2 - fixed) * W)
    _, sv, Vt = np.linalg.svd(Aw, full_matrices=True)
    rank = int(np.sum(sv > _NULL_TOL * sv.max())) if sv.size else 0
    null = Vt[rank:]  # rows: null-space directions
    rng_v = Vt[:rank]
    cov = rng_v.T @ np.diag(1.0 / sv[:rank] ** 2) @ rng_v
    sources: dict[str, dict[str, Any]] = {}
    touched = np.abs(null) > 1e-6
    for i, k in enumerate(keys):
        m = math.sqrt(max(v[i], 0.0))
        if not touched[:, i].any():
            sv_k = math.sqrt(max(cov[i, i], 0.0))
            sigma = sv_k / (2.0 * m) if m > 0 and sv_k < v[i] else math.sqrt(sv_k)
            sources[k] = {"value": m, "sigma": sigma, "identifiable": True}
        else:
            group = sorted(
                {keys[j] for row in null if abs(row[i]) > 1e-6 for j in np.flatnonzero(np.abs(row) > 1e-6)}
                - {k}
            )
            sources[k] = {"value": None, "sigma": None, "identifiable": False, "combined_with": group,
                          "combination_ue": _adds(A, v, keys, [k, *group], table.ue_arcsec),
                          "bench_value": m}  # fmt: skip
    combinations = tuple(
        {"sources": g, "bench_split_arcsec": {k: sources[k]["bench_value"] for k in g},
         "adds_ue": _adds(A, v, keys, g, table.ue_arcsec)}
        for g in _groups(sources)
    )  # fmt: skip
    values = {k: (s["value"] if s["identifiable"] else s["bench_value"]) for k, s in sources.items()}
    # What the fit leaves to test: the columns the non-negative fit left free (above 0) set as many
    # independent combinations as their rank; a cell whose leverage (the hat matrix's diagonal) is 1
    # is reproduced whatever was measured.
    free = Aw[:, v > 0]
    parameters = int(np.linalg.matrix_rank(free, tol=_NULL_TOL * sv.max())) if free.size else 0
    hat = free @ np.linalg.pinv(free, rcond=_NULL_TOL) if free.size else np.zeros((len(CELLS),) * 2)
    forced = tuple(bool(h > 1.0 - 1e-9) for h in np.diag(hat))
    chi2 = float(np.sum(((A @ v + fixed - sig**2) * W) ** 2))
    predicted = np.sqrt(np.maximum(A @ v + fixed, 0.0))
    return ModelFit(sources, combinations, predicted, bench.with_values(values), parameters, forced, chi2)


def _adds(
    A: np.ndarray, v: np.ndarray, keys: tuple[str, ...], group: list[str], ue: float
) -> dict[str, float]:
    """What the sources ``group`` add to each cell at the fitted ``v`` (m², arcsec²), as a σ in у.е."""
    return {
        c: float(np.sqrt(max(sum(A[ci, keys.index(g)] * v[keys.index(g)] for g in group), 0.0))) / ue
        for ci, c in enumerate(CELLS)
    }


@dataclass(frozen=True)
class FitResult(Result):
    """Every instrument's fit, the sources fitted, the machine and the table's file name;
    ``save(dir)`` writes ``bench_<name>.toml`` per instrument, ``fit.json`` and ``fit.html``."""

    instruments: tuple[InstrumentFit, ...]
    keys: tuple[str, ...]
    ue_arcsec: float
    machine: str
    table_name: str = "table"

    def tables(self) -> list[Table]:
        """Each instrument's cells and sources (:meth:`InstrumentFit.tables`)."""
        return [t for f in self.instruments for t in f.tables()]

    def files(self) -> dict[str, Any]:
        """``bench_<name>.toml`` (the fitted bench) per instrument, ``fit.json`` and ``fit.html``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.report import html_table, page_html

        parts = [f"<h1>fit-table: {self.table_name}</h1>",
                 "<p>Error-source magnitudes that reproduce the measured σ table (docs/CAMPAIGN.md), "
                 "each measured σ with its 95 % interval under the launches the table states or "
                 "assumes. A source marked not identifiable cannot be told from the ones named beside "
                 "it: only their combination is determined, and the value shown is the split of it "
                 "that the fitted bench uses. Where the fit is exactly determined, predicted = "
                 "measured by construction and tests nothing.</p>"]  # fmt: skip
        parts += [html_table(t) for t in self.tables()]
        parts.append(f"<p>machine: {self.machine}</p>")
        return {
            **{f"bench_{f.name}.toml": f.bench.to_toml() for f in self.instruments},
            "fit.json": json_text(self.to_json()) + "\n",
            "fit.html": page_html("fit-table", parts),
        }

    def to_json(self) -> dict[str, Any]:
        """``fit.json``: ``instruments``, ``fitted_sources``, ``ue_arcsec``, ``machine``."""
        return {
            "instruments": [f.to_json() for f in self.instruments],
            "fitted_sources": {k: FIT_SOURCES[k] for k in self.keys},
            "ue_arcsec": self.ue_arcsec,
            "machine": self.machine,
        }


def _simulate(
    bench: BenchConfig, launches: int, progress: Progress | None, tasks: Tasks
) -> tuple[np.ndarray, dict[str, list[float] | None]]:
    """σ per cell (arcsec) of a campaign of ``launches`` launches at ``bench``, exact solver, and
    each σ's 95 % interval (arcsec, χ² with the campaign's own dof); each launch one task of
    ``tasks`` (:mod:`avubench.bench.studies.cluster`: the same result anywhere)."""
    from avubench.bench.studies.launch import launch_statistics, plan_launch, run_frames

    plans = [plan_launch(bench, k) for k in range(launches)]
    step = counter(progress, "fit-table: Monte Carlo", sum(map(len, plans)))

    def done(launch_rows: list[dict[str, Any]]) -> None:
        for _ in launch_rows:
            step()

    per_launch = tasks.map(run_frames, [(bench, plan) for plan in plans], done)
    rows = [r for launch_rows in per_launch for r in launch_rows]
    ex = launch_statistics(rows, bench.campaign.ue_arcsec)["exact"]
    kinds = [c.split("_") for c in CELLS]  # (within | between, alpha | gamma)
    sim = np.array([getattr(ex[ang], f"{kind}_arcsec") for kind, ang in kinds])
    return sim, {c: ex[ang].ci95_arcsec(kind) for c, (kind, ang) in zip(CELLS, kinds, strict=True)}


def _fit_one(
    bench: BenchConfig,
    table: MeasuredTable,
    name: str,
    measured: dict[str, float],
    keys: tuple[str, ...],
    mc_launches: int,
    progress: Progress | None,
    tasks: Tasks,
) -> InstrumentFit:
    """One instrument's fit (:func:`fit_instrument`), refined once by ``mc_launches`` launches."""
    fit = fit_instrument(bench, table, name, measured, keys)
    simulated = sim_ci = None
    if mc_launches:
        sim, sim_ci = _simulate(fit.bench, mc_launches, progress, tasks)
        A, fixed = _model(fit.bench, keys, table.frames_per_launch)
        vals = np.array([_value(fit.bench, k) for k in keys])
        extra = np.nan_to_num(sim**2 - (A @ vals**2 + fixed))
        fit = fit_instrument(bench, table, name, measured, keys, extra)
        simulated = {c: float(s) / table.ue_arcsec for c, s in zip(CELLS, sim, strict=True)}
    return InstrumentFit(name, measured, fit, table.ue_arcsec, table.launches, table.frames_per_launch,
                         simulated, sim_ci)  # fmt: skip


def run_fit_table(
    bench: BenchConfig,
    table_path: str | Path,
    keys: tuple[str, ...] = DEFAULT_SOURCES,
    mc_launches: int = 0,
    progress: Progress | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> FitResult:
    """Fit every instrument of the table at ``table_path`` (module docstring); nothing is written
    (:meth:`FitResult.save`: ``fit.json``, ``bench_<name>.toml``, ``fit.html``).

    ``keys``: the sources to fit (:data:`FIT_SOURCES`). The Monte Carlo refinement's launches run
    as tasks on ``workers`` local processes (1: one after another in this process) or at
    ``scheduler``; the result is the same."""
    from avubench.bench.output.machine import machine_description

    bad = [k for k in keys if k not in FIT_SOURCES]
    if bad or not keys or len(set(keys)) != len(keys):
        raise ValueError(
            f"sources: {', '.join(bad) or 'repeated or empty'}; allowed: {', '.join(FIT_SOURCES)}"
        )
    if mc_launches != 0:  # 0: no refinement; else σ between launches needs two
        check_count("mc_launches", mc_launches, lo=2)
    check_count("workers", workers)
    table = read_table(table_path)
    # Without a refinement there is nothing to run: no cluster is started or reached.
    with Tasks(workers, scheduler) if mc_launches else Tasks() as tasks:
        fits = [
            _fit_one(bench, table, name, measured, keys, mc_launches, progress, tasks)
            for name, measured in table.instruments
        ]
    return FitResult(tuple(fits), keys, table.ue_arcsec, machine_description(), Path(table_path).name)
