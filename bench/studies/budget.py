"""The error budget: each error source alone, then all together, by Monte Carlo; and the sensitivities.

Monte Carlo. Every run is the campaign's protocol (:mod:`bench.launch`) shortened to
``budget.launches`` launches of ``budget.frames_per_segment`` frames per segment, every frame
rendered, read by the detector and measured by the pipeline, as in a campaign. The *floor* run
switches every source of :data:`SOURCES` off: what remains is the simulator's own render noise,
the centroid model on the (defocused, diffracted) spot, and the paper solver's method error at
the segments' attitudes. The sources are the campaign's draws, each detector model but
diffraction and the read-out, and the optical effects that are errors of the image (vignetting, reflectance,
second surface, figure error, stray light; not the defocus, which is the design), and on a bench
whose ``camera.objective`` names a prescription, the objective itself: its off state is the thin
lens of the same derived focal length and entrance pupil (:meth:`bench.config.Bench.thin_reference`),
so the floor and every other source's run see the thin reference, and the objective's run adds the
prescription's distortion, aberrations, vignetting and Fresnel loss. Each source
is then switched on alone at the bench's value, and finally all together. All runs share the
campaign's seeds, so their frames differ only by the source. A source that the bench already
sets to zero is not run. Each run is summarised per solver and
angle by its bias, σ within a launch, σ launch to launch (as :func:`bench.launch.launch_statistics`)
and RMS error against truth. A source's *contribution* is the RMS over the frames of its error
minus the floor run's error on the same frame: the frames are paired (same seeds), so the render
and detector noise that both share cancel, and what is left is what the source adds. Floor and
sources combined: the means of the sources' paired differences summed with their signs (a source
fixed per instrument, the passport, the bores' knowledge, the sensors' zero, is one signed draw
per run, shared by its frames), their scatters in quadrature; beside the all-together run.

Sensitivities. ∂(α̂, γ̂)/∂p for the errors of :data:`optics.sensitivity.PARAMETERS`, at the
bench's attitude, by drjit autodiff and by central differences side by side. Where a source is
one of those errors, the linear prediction ``√Σ (∂α̂/∂p_k · σ_k)²`` stands beside its Monte Carlo.
Angles in arcseconds throughout.
"""

from __future__ import annotations

import contextlib
import dataclasses
import html
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.records import Record
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.studies.cluster import Tasks
from avubench.bench.studies.launch import launch_statistics, plan_launch, run_frames
from avubench.bench.studies.methods import method_name
from avubench.optics.sensitivity import (
    PARAMETERS,
    OperatingPoint,
    jacobian_autodiff,
    jacobian_finite_difference,
)
from avubench.pipeline.plugins import Plugin

__all__ = [
    "BUDGET_FILES",
    "OBJECTIVE",
    "SOURCES",
    "BudgetEntry",
    "BudgetProtocol",
    "BudgetResult",
    "ErrorSource",
    "RunStatistics",
    "Sensitivities",
    "SolverSensitivity",
    "error_budget",
    "run_budget",
    "run_summary",
    "sensitivities",
]

SOLVERS = ("paper", "exact")
ANGLES = ("alpha", "gamma")


@dataclass(frozen=True)
class ErrorSource:
    """An error source: the bench keys (``section.key``) that switch it on at their bench values.

    ``linear`` maps sensitivity parameters (:data:`optics.sensitivity.PARAMETERS`) to the key
    whose value is their σ, and ``sigma_factor`` turns that value into a σ (``1/√12`` for a
    quantisation step), where the source is such an error; else it is empty. ``reference`` gives,
    for a source whose off state is not its keys at 0 (false), the values that switch it off
    (``section.key`` → value, in the keys' units); the source is on where the bench's values differ.
    """

    name: str
    label: str
    keys: tuple[str, ...]
    linear: tuple[tuple[str, str], ...] = ()
    sigma_factor: float = 1.0
    #: Fixed per instrument: one draw shared by every frame of a run (its label says so too).
    fixed: bool = False
    #: bench → the values of its off state, where that is not its keys at zero (the objective's thin lens).
    reference: Callable[[BenchConfig], dict[str, Any]] | None = None

    def off_values(self, bench: BenchConfig) -> dict[str, Any]:
        """``section.key`` → the value that switches this source off in ``bench`` (keys' units)."""
        if self.reference is not None:
            return self.reference(bench)
        return {k: _off(_value(bench, k)) for k in self.keys}


_READINGS = ("reading_phi", "reading_psi", "reading_theta")
#: The detector models that are sources. The read-out (gain, offset, ADC) stays on in every run:
#: a frame needs one, and without it the DN would be electrons clipped at 16 bits, which a floor
#: without vignetting and with a perfect mirror saturates. Its quantisation is in the floor.
_DETECTOR = (
    "charge_diffusion",
    "intra_pixel",
    "shot_noise",
    "dark_current",
    "prnu",
    "full_well",
    "smear",
    "read_noise",
    "hot_pixels",
)
#: The optical effects that are errors of the image, not design choices (defocus is one).
_OPTICS = (
    ("vignetting", "vignetting by the mirror aperture and the pupil"),
    ("reflectance", "mirror reflectance"),
    ("second_surface", "second-surface mirror, its wedge and ghost"),
    ("figure_error", "mirror surface-figure error"),
    ("stray_light", "stray light off the housing"),
)


#: The budget's source that is the objective's prescription (on only where ``camera.objective`` names one).
OBJECTIVE = "objective"


def _model_doc(model: str) -> str:
    """The meaning of detector model ``sensor_models.<model>``, as the bench file documents it."""
    return BenchConfig.specs()["sensor_models"][model].doc.split(" (")[0]


#: The error sources of the budget, in the order of the protocol (module docstring).
SOURCES: tuple[ErrorSource, ...] = (
    ErrorSource(
        "angle_sensor_noise",
        "angle-sensor noise",
        ("campaign.sensor_noise_arcsec", "campaign.sensor_noise_psi_arcsec"),
        tuple((p, "campaign.sensor_noise_arcsec") for p in _READINGS),
    ),
    ErrorSource(
        "angle_sensor_fixed",
        "angle-sensor zero, scale and harmonic errors (fixed per instrument)",
        ("campaign.sensor_zero_arcsec", "campaign.sensor_scale_ppm", "campaign.sensor_harmonic_arcsec"),
        tuple((p, "campaign.sensor_zero_arcsec") for p in _READINGS),
        fixed=True,
    ),
    ErrorSource(
        "bore_knowledge",
        "knowledge error of the bores ρψ, ρθ (fixed per instrument)",
        ("campaign.bore_knowledge_arcsec",),
        (
            ("bore_rho_psi", "campaign.bore_knowledge_arcsec"),
            ("bore_rho_theta", "campaign.bore_knowledge_arcsec"),
        ),
        fixed=True,
    ),
    ErrorSource(
        "wander",
        "wander of the mounting on its seats",
        ("campaign.wander_alpha_arcsec", "campaign.wander_gamma_arcsec"),
    ),
    ErrorSource(
        "angle_sensor_quantum",
        "angle-sensor quantisation",
        ("campaign.sensor_quantum_arcsec",),
        tuple((p, "campaign.sensor_quantum_arcsec") for p in _READINGS),
        1.0 / math.sqrt(12.0),
    ),
    ErrorSource("jitter", "platform stabilisation jitter", ("campaign.jitter_arcsec",)),
    ErrorSource("drift", "platform drift", ("campaign.drift_arcsec_per_s",)),
    ErrorSource("restab", "re-stabilisation offset", ("campaign.restab_arcsec",)),
    ErrorSource(
        "thermal",
        "thermal change of the mounting",
        ("campaign.thermal_arcsec", "campaign.thermal_gamma_arcsec"),
    ),
    ErrorSource(
        "passport",
        "mirror passport error (fixed per instrument)",
        ("campaign.passport_sigma_arcsec", "campaign.passport_h_sigma_arcsec"),
        (("passport_A", "campaign.passport_sigma_arcsec"), ("passport_h", "campaign.passport_sigma_arcsec")),
        fixed=True,
    ),
    ErrorSource("flicker", "source flicker", ("campaign.flicker_percent",)),
    *(ErrorSource(f"detector_{m}", f"detector: {_model_doc(m)}", (f"sensor_models.{m}",)) for m in _DETECTOR),
    *(ErrorSource(f"optics_{e}", f"optics: {label}", (f"effects.{e}",)) for e, label in _OPTICS),
    ErrorSource(
        OBJECTIVE,
        "objective aberrations and distortion; reference: the thin lens of the same EFL and entrance pupil",
        ("camera.objective",),
        reference=BenchConfig.thin_reference_values,
    ),
)


def _value(bench: BenchConfig, key: str) -> Any:
    """The value ``key`` stands for (an absent per-axis key: its shared key's)."""
    return bench.resolved(key)


def _off(value: Any) -> Any:
    return False if isinstance(value, bool) else type(value)(0)


def _is_on(bench: BenchConfig, source: ErrorSource) -> bool:
    """Whether any of ``source``'s keys stands for a value other than its off state (0, false; the
    objective: the thin lens)."""
    return any(_value(bench, k) != v for k, v in source.off_values(bench).items())


#: The budget's source whose image shift the pipeline can take off (``pipeline.correct_return_shift``).
VIGNETTING = "optics_vignetting"


def _budget_bench(
    bench: BenchConfig, on: tuple[ErrorSource, ...], extra: dict[str, Any] | None = None
) -> BenchConfig:
    """The bench with the budget's protocol, every source off except those in ``on``, then ``extra``.
    The return shift is taken off (where the bench asks for it) only in runs with vignetting: without
    it there is no shift to take off."""
    vignetted = any(s.name == VIGNETTING for s in on)
    values = {
        "campaign.frames_per_segment": bench.budget.frames_per_segment,
        **{k: v for s in SOURCES if s not in on for k, v in s.off_values(bench).items()},
        "pipeline.correct_return_shift": bench.pipeline.correct_return_shift and vignetted,
        **(extra or {}),
    }
    return bench.with_values(values)


@dataclass(frozen=True)
class RunStatistics(Record):
    """One run's figures for one solver and angle, arcsec; frames lost (no α, γ) and saturated."""

    bias_arcsec: float
    within_arcsec: float
    between_arcsec: float
    rms_arcsec: float
    lost_frames: int
    saturated_frames: int


#: Solver → angle → value: how the budget's figures are keyed.
PerSolver = dict[str, dict[str, float]]


def run_summary(rows: list[dict[str, Any]]) -> dict[str, dict[str, RunStatistics]]:
    """Per solver and angle: bias, σ within, σ launch to launch (arcsec, as the campaign) and RMS error."""
    stats = launch_statistics(rows, 1.0)
    out: dict[str, dict[str, RunStatistics]] = {}
    for solver in SOLVERS:
        out[solver] = {}
        for ang in ANGLES:
            e = np.array([r[f"{solver}_{ang}_error_arcsec"] for r in rows], dtype=float)
            st = stats[solver][ang]
            out[solver][ang] = RunStatistics(
                bias_arcsec=st.bias_arcsec,
                within_arcsec=st.within_arcsec,
                between_arcsec=st.between_arcsec,
                rms_arcsec=float(np.sqrt(np.nanmean(e**2))),
                lost_frames=int(np.count_nonzero(~np.isfinite(e))),
                saturated_frames=sum("saturated" in r["flags"].split(",") for r in rows),
            )
    return out


@dataclass(frozen=True)
class SolverSensitivity(Record):
    """One solver's ∂(α̂, γ̂)/∂p, angle → parameter → arcsec per unit: by autodiff (or ``None``) and
    by central differences, and the largest |difference| between them."""

    autodiff: dict[str, dict[str, float]] | None
    finite_difference: dict[str, dict[str, float]]
    max_abs_difference: float | None

    @property
    def best(self) -> dict[str, dict[str, float]]:
        """Autodiff where it ran, else the finite differences."""
        return self.autodiff or self.finite_difference


@dataclass(frozen=True)
class Sensitivities:
    """∂(α̂, γ̂)/∂p of :data:`optics.sensitivity.PARAMETERS` at an operating point, per solver."""

    parameters: tuple[dict[str, str], ...]
    backend: str | None
    autodiff_note: str | None
    operating_point: str
    solvers: dict[str, SolverSensitivity]

    def __getitem__(self, solver: str) -> SolverSensitivity:
        """The sensitivities of ``solver``."""
        return self.solvers[solver]

    def to_json(self) -> dict[str, Any]:
        """``parameters``, ``backend``, ``autodiff_note``, ``operating_point`` and one object per solver."""
        return {
            "parameters": list(self.parameters),
            "backend": self.backend,
            "autodiff_note": self.autodiff_note,
            "operating_point": self.operating_point,
            **{s: v.to_json() for s, v in self.solvers.items()},
        }

    def rows(self) -> list[dict[str, Any]]:
        """Flat rows (one per solver and parameter; arcsec per unit), for CSV."""
        rows = []
        for solver in SOLVERS:
            ad, fd = self[solver].autodiff, self[solver].finite_difference
            for p in self.parameters:
                r: dict[str, Any] = {"solver": solver, "parameter": p["name"], "unit": p["unit"]}
                for ang in ANGLES:
                    r[f"d_{ang}_autodiff_arcsec_per_unit"] = ad[ang][p["name"]] if ad else math.nan
                    r[f"d_{ang}_finite_difference_arcsec_per_unit"] = fd[ang][p["name"]]
                rows.append(r)
        return rows

    @property
    def how(self) -> str:
        """How the derivatives were taken, in words."""
        if not self.backend:
            return str(self.autodiff_note)
        diffs = ", ".join(
            f"{s}: {self[s].max_abs_difference:.2g}"
            for s in SOLVERS
            if self[s].max_abs_difference is not None
        )
        return (
            f"autodiff by drjit ({self.backend}, float64, reverse mode); largest |autodiff − finite "
            f"difference| per solver, arcsec per unit: {diffs}"
        )

    def table(self) -> Table:
        """The exact solver's sensitivities beside the finite differences, arcsec per unit."""

        def dash(v: float) -> Any:
            return "—" if math.isnan(v) else v

        meaning = {p["name"]: p["meaning"] for p in self.parameters}
        rows = [
            (r["parameter"], r["unit"], meaning[r["parameter"]],
             dash(r["d_alpha_autodiff_arcsec_per_unit"]), r["d_alpha_finite_difference_arcsec_per_unit"],
             dash(r["d_gamma_autodiff_arcsec_per_unit"]), r["d_gamma_finite_difference_arcsec_per_unit"])
            for r in self.rows()
            if r["solver"] == "exact"
        ]  # fmt: skip
        return Table.of(
            f"sensitivities at {self.operating_point}, exact solver, arcsec per unit of p",
            (
                "parameter",
                "unit",
                "meaning",
                "∂α̂/∂p autodiff",
                "∂α̂/∂p finite diff.",
                "∂γ̂/∂p autodiff",
                "∂γ̂/∂p finite diff.",
            ),
            rows,
            note=self.how,
        )


def sensitivities(bench: BenchConfig) -> Sensitivities:
    """∂(α̂, γ̂)/∂p at the bench's attitude, by autodiff and by central differences, per solver.

    Autodiff runs on drjit's float64 autodiff types (LLVM or CUDA backend); where there is none,
    or the camera has lens distortion (OpenCV, numpy only), ``autodiff`` is ``None`` and
    ``autodiff_note`` says why. Units: arcsec of α̂, γ̂ per unit of each parameter.
    """
    from avubench.scenes.variant import autodiff_backend

    op = OperatingPoint(bench.geometry(), bench.gimbal_angles(), bench.camera_model(), bench.reticle_m())
    backend = autodiff_backend()
    note = None
    if backend is None:
        note = "no drjit autodiff backend here (no usable libLLVM, no CUDA)"
    elif op.camera.has_distortion:
        note = "lens distortion runs through OpenCV on numpy: finite differences only"
    solvers = {}
    for solver in SOLVERS:
        fd = jacobian_finite_difference(op, solver)  # type: ignore[arg-type]
        ad = jacobian_autodiff(op, solver, backend) if note is None else None  # type: ignore[arg-type]
        diff = max(abs(ad[a][p] - fd[a][p]) for a in ANGLES for p in fd[a]) if ad is not None else None
        solvers[solver] = SolverSensitivity(ad, fd, diff)
    return Sensitivities(
        parameters=tuple({"name": p.name, "unit": p.unit, "meaning": p.doc} for p in PARAMETERS),
        backend=backend if note is None else None,
        autodiff_note=note,
        operating_point="the bench's gimbal attitude (gimbal section)",
        solvers=solvers,
    )


def _linear(bench: BenchConfig, source: ErrorSource, jac: Sensitivities) -> PerSolver | None:
    """The linear prediction σ of α̂, γ̂ per solver for a source that is one of the parameters."""
    if not source.linear:
        return None
    out = {}
    for solver in SOLVERS:
        j = jac[solver].best
        out[solver] = {
            ang: math.sqrt(
                sum((j[ang][p] * _value(bench, key) * source.sigma_factor) ** 2 for p, key in source.linear)
            )
            for ang in ANGLES
        }
    return out


@dataclass(frozen=True)
class BudgetEntry:
    """One row of the budget: a run (floor, a source alone, all together) or a source not run.

    ``settings``: the source's bench keys and values. For a run: ``summary`` (solver → angle →
    :class:`RunStatistics`), ``contribution_arcsec`` (RMS of its error minus the floor's, paired
    frames) and ``linear_sigma_arcsec`` (the sensitivities' prediction, where it has one). For a
    source not run, ``note`` says why.
    """

    source: str
    label: str
    settings: dict[str, Any]
    run: bool
    summary: dict[str, dict[str, RunStatistics]] | None = None
    contribution_arcsec: PerSolver | None = None
    linear_sigma_arcsec: PerSolver | None = None
    note: str | None = None
    #: Fixed per instrument: the run's contribution is its one draw; its σ is ``linear_sigma_arcsec``.
    fixed_per_instrument: bool = False

    @property
    def headline(self) -> PerSolver:
        """Its figure per solver and angle (arcsec): the RMS error for the floor and all together,
        the contribution for a source alone."""
        assert self.summary is not None and self.contribution_arcsec is not None
        if self.source in ("floor", "all"):
            return {s: {a: self.summary[s][a].rms_arcsec for a in ANGLES} for s in SOLVERS}
        return self.contribution_arcsec

    @property
    def saturated(self) -> bool:
        """Whether a frame of this run saturated."""
        return bool(self.run and self.summary and self.summary["exact"]["alpha"].saturated_frames)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``budget.json``'s ``sources``."""
        head = {
            "source": self.source,
            "label": self.label,
            "settings": self.settings,
            "run": self.run,
            "fixed_per_instrument": self.fixed_per_instrument,
        }
        if not self.run:
            return {**head, "note": self.note}
        assert self.summary is not None
        return {
            **head,
            "summary": {s: {a: v.to_json() for a, v in by.items()} for s, by in self.summary.items()},
            "contribution_arcsec": self.contribution_arcsec,
            "linear_sigma_arcsec": self.linear_sigma_arcsec,
        }


@dataclass(frozen=True)
class BudgetProtocol(Record):
    """The budget's Monte Carlo: launches, segments, frames per segment and per run, runs, centroid."""

    launches: int
    segments: int
    frames_per_segment: int
    frames_per_run: int
    runs: int
    centroid_method: str


def _setting(settings: dict[str, Any]) -> str:
    """A source's bench keys in words: ``key = value`` for numbers, the names of switches that are on."""
    switches = [k.split(".")[1] for k, v in settings.items() if isinstance(v, bool) and v]
    values = [f"{k.split('.')[1]} = {v if isinstance(v, str) else format(v, 'g')}"
              for k, v in settings.items() if not isinstance(v, bool)]  # fmt: skip
    return ", ".join(values + ([f"on: {', '.join(switches)}"] if switches else [])) or "—"


def _combined(floor: np.ndarray, alone: list[np.ndarray]) -> float:
    """The floor and the sources together, arcsec, from their paired frames: each source's error
    minus the floor's on the same frame splits into its mean over the run and its scatter about
    it. The means add with their signs (a source fixed per instrument is one signed draw that
    every frame shares: two of them add or cancel, not in quadrature), to the floor's mean; the
    scatters add in quadrature, to the floor's. √(mean² + scatter²) is the RMS all together would
    have if the sources add and their scatters are independent."""
    ok = np.isfinite(floor)
    diffs = [d - floor for d in alone]
    mean = float(np.mean(floor[ok])) + sum(float(np.nanmean(d)) for d in diffs)
    var = float(np.var(floor[ok])) + sum(float(np.nanvar(d)) for d in diffs)
    return math.sqrt(mean**2 + var)


@dataclass(frozen=True)
class BudgetResult(Result):
    """The error budget (module docstring): its protocol, one entry per source, floor and sources
    combined (``floor_plus_sources_rss_arcsec``: means summed with their signs, scatters in
    quadrature; :func:`_combined`), the sensitivities, and every frame's row (``frames``, written to
    ``budget_frames.csv``, not to JSON). ``machine`` is set where the budget ran alone.

    ``save(dir)`` writes :data:`BUDGET_FILES`, ``budget.json`` and ``budget.html``; a campaign's
    folder holds its :meth:`table_files` only."""

    protocol: BudgetProtocol
    sources: tuple[BudgetEntry, ...]
    floor_plus_sources_rss_arcsec: PerSolver
    sensitivities: Sensitivities
    frames: tuple[dict[str, Any], ...] = ()
    machine: str | None = None

    def entry(self, source: str) -> BudgetEntry:
        """The entry of source (or run) ``source``."""
        return next(e for e in self.sources if e.source == source)

    @property
    def saturated_runs(self) -> list[str]:
        """The labels of the runs with a saturated frame."""
        return [e.label for e in self.sources if e.saturated]

    def to_json(self) -> dict[str, Any]:
        """``budget.json``: ``protocol``, ``sources``, ``floor_plus_sources_rss_arcsec``,
        ``sensitivities`` and, where set, ``machine`` (the frames are in their CSV)."""
        out = {
            "protocol": self.protocol.to_json(),
            "sources": [e.to_json() for e in self.sources],
            "combined_arcsec": self.combined_arcsec,
            "floor_plus_sources_rss_arcsec": self.floor_plus_sources_rss_arcsec,
            "additivity": self.additivity(),
            "sensitivities": self.sensitivities.to_json(),
        }
        return out | ({"machine": self.machine} if self.machine is not None else {})

    @property
    def combined_arcsec(self) -> PerSolver:
        """The combined figure per solver and angle, arcsec: the RMS error of the run with every source
        on (the Monte Carlo all together), not a sum of the parts."""
        every = self.entry("all")
        assert every.summary is not None
        return {s: {a: every.summary[s][a].rms_arcsec for a in ANGLES} for s in SOLVERS}

    def additivity(self) -> dict[str, dict[str, dict[str, float]]]:
        """How far the sources add, per solver and angle, arcsec: the all-together RMS, the sum of the
        parts (:func:`_combined`) and their difference (all together minus the sum)."""
        parts = self.floor_plus_sources_rss_arcsec
        return {
            s: {a: {"all_together_rms_arcsec": c, "sum_of_parts_arcsec": parts[s][a],
                    "difference_arcsec": c - parts[s][a]}
                for a, c in by.items()}
            for s, by in self.combined_arcsec.items()
        }  # fmt: skip

    def rows(self) -> list[dict[str, Any]]:
        """The budget as flat rows (one per source, solver and angle; arcsec), for CSV."""
        keys = (
            "bias_arcsec",
            "within_arcsec",
            "between_arcsec",
            "rms_arcsec",
            "lost_frames",
            "saturated_frames",
        )
        rows = []
        for e in self.sources:
            for solver in SOLVERS:
                for ang in ANGLES:
                    r: dict[str, Any] = {"source": e.source, "label": e.label, "solver": solver, "angle": ang}
                    if e.run:
                        assert e.summary is not None and e.contribution_arcsec is not None
                        lin = e.linear_sigma_arcsec
                        r |= {k: getattr(e.summary[solver][ang], k) for k in keys}
                        r["contribution_arcsec"] = e.contribution_arcsec[solver][ang]
                        r["linear_sigma_arcsec"] = lin[solver][ang] if lin else math.nan
                        r["note"] = ""
                    else:
                        r |= dict.fromkeys((*keys, "contribution_arcsec", "linear_sigma_arcsec"), math.nan)
                        r["note"] = e.note
                    rows.append(r)
        return rows

    def table(self) -> Table:
        """Each source's contribution (the floor's and all together's RMS) per solver, with the
        linear prediction and floor and sources combined (means signed, scatter in quadrature); arcsec."""
        rows: list[tuple[Any, ...]] = []
        for e in self.sources:
            setting = _setting(e.settings)
            if not e.run:
                why = e.note if setting == "—" else f"{setting}: {e.note}"
                rows.append((e.label, why, None, None, None, None, None, None))
                continue
            c, lin = e.headline, e.linear_sigma_arcsec
            linear = (lin["exact"]["alpha"], lin["exact"]["gamma"]) if lin else (None, None)
            label = e.label + (": this run's one draw; its σ, linear" if e.fixed_per_instrument else "")
            rows.append((label, setting, c["exact"]["alpha"], c["exact"]["gamma"], c["paper"]["alpha"],
                         c["paper"]["gamma"], *linear))  # fmt: skip
        ex, pa = self.floor_plus_sources_rss_arcsec["exact"], self.floor_plus_sources_rss_arcsec["paper"]
        rows.append(("sum of the parts (means signed, scatter in quadrature): not the combination",
                     "—", ex["alpha"], ex["gamma"], pa["alpha"], pa["gamma"], None, None))  # fmt: skip
        pr = self.protocol
        gap = self.additivity()["exact"]
        note = (
            "The combined figure is all together (the Monte Carlo with every source on); all together minus"
            f" the sum of the parts, exact solver: α {gap['alpha']['difference_arcsec']:+.3f}″,"
            f" γ {gap['gamma']['difference_arcsec']:+.3f}″ (the sources' interaction and the Monte Carlo's"
            " own scatter). A source fixed per instrument is one draw per run: its contribution is that"
            " draw's, its σ the linear one (Type-B u × sensitivity)."
        )
        if self.saturated_runs:
            note += f" Saturated frames in: {', '.join(self.saturated_runs)}."
        return Table.of(
            f"error budget, arcsec ({pr.runs} runs of {pr.frames_per_run} frames): a source's contribution,"
            " the RMS error for the floor and all together",
            ("source", "setting", "exact α", "exact γ", "paper α", "paper γ", "linear σ α", "linear σ γ"),
            rows,
            note=note,
        )

    def tables(self) -> list[Table]:
        """The budget's table and the sensitivities' (what ``avubench budget`` prints)."""
        return [self.table(), self.sensitivities.table()]

    def table_files(self) -> dict[str, str]:
        """:data:`BUDGET_FILES`: every frame's row, the budget's rows and the sensitivities, as CSV."""
        from avubench.bench.output.tables_io import csv_text

        return {
            "budget_frames.csv": csv_text(list(self.frames)),
            "budget.csv": csv_text(self.rows()),
            "sensitivities.csv": csv_text(self.sensitivities.rows()),
        }

    def files(self) -> dict[str, Any]:
        """``avubench budget``'s folder: :meth:`table_files`, ``budget.json``, ``budget.html``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.report import page_html

        parts = ["<h1>avubench error budget</h1>", *self.report_parts()]
        return {
            **self.table_files(),
            "budget.json": json_text(self.to_json()) + "\n",
            "budget.html": page_html("avubench error budget", parts),
        }

    def report_parts(self) -> list[str]:
        """The error budget as HTML fragments: its table, a bar plot, and the sensitivities."""
        from avubench.bench.output.report import figure_uri, html_table, img_html, pyplot

        plt = pyplot()
        budget = self
        pr = budget.protocol
        run = [e for e in budget.sources if e.run]
        intro = (
            f"<p>Monte Carlo: each source alone, then all together; {pr.runs} runs of "
            f"{pr.frames_per_run} frames ({pr.launches} launches × {pr.segments} segments × "
            f"{pr.frames_per_segment} frames), "
            f"every frame rendered and measured ({html.escape(pr.centroid_method)} centroid). "
            "A source's contribution is the RMS of its error minus the floor's on the same frames "
            "(same seeds); the floor and all-together rows give their RMS error. Linear σ: the "
            "sensitivities below times the source's σ. Arcseconds.</p>"
        )
        parts = [html_table(budget.table(), "Error budget", intro)]
        fig, ax = plt.subplots(figsize=(9, 0.35 * len(run) + 1.2))
        y = np.arange(len(run))
        for k, (ang, sym) in enumerate((("alpha", "α"), ("gamma", "γ"))):
            ax.barh(y + (k - 0.5) * 0.38, [e.headline["exact"][ang] for e in run], height=0.38, label=sym)
        ax.set_yticks(y, [e.label for e in run], fontsize=8)
        ax.invert_yaxis()
        ax.set_xlabel("arcsec (exact solver): contribution; RMS for the floor and all together")
        ax.legend(fontsize=8)
        parts.append(img_html("error budget, exact solver", figure_uri(fig)))
        parts.append(html_table(budget.sensitivities.table()))
        return parts


#: The budget's files in a campaign's folder (:meth:`BudgetResult.table_files`).
BUDGET_FILES = ("budget_frames.csv", "budget.csv", "sensitivities.csv")


def error_budget(
    bench: BenchConfig,
    method: str | Plugin = "mle",
    progress: Progress | None = None,
    tasks: Tasks | None = None,
) -> BudgetResult:
    """The budget of ``bench`` (module docstring); ``progress("budget", done, total)`` per frame.

    ``frames`` holds every frame's row (:func:`bench.launch.run_frame`, with its ``run``: floor,
    a source's name, or all); the rest summarises them. Each run is one task of ``tasks``
    (default: one after another in this process); the result is the same wherever they ran.
    """
    runs: list[tuple[str, str, tuple[ErrorSource, ...]]] = [("floor", "none (the floor)", ())]
    extras: dict[str, dict[str, Any]] = {}  # a run's values beyond its sources
    skipped = []
    for s in SOURCES:
        if _is_on(bench, s):
            runs.append((s.name, s.label, (s,)))
            if s.name == VIGNETTING:  # the same run with the pipeline's other choice: with and without
                corrected = not bench.pipeline.correct_return_shift
                name = f"{s.name}_{'corrected' if corrected else 'uncorrected'}"
                how = "the predicted return shift taken off" if corrected else "the return shift left in"
                key = f"pipeline.correct_return_shift = {str(corrected).lower()}"
                runs.append((name, f"{s.label}, {how} ({key})", (s,)))
                extras[name] = {"pipeline.correct_return_shift": corrected}
        else:
            skipped.append(s)
    runs.append(("all", "all together", SOURCES))
    n_launch = bench.budget.launches
    benches = [_budget_bench(bench, on, extras.get(name)) for name, _, on in runs]
    per_run = sum(len(plan_launch(benches[0], k)) for k in range(n_launch))
    step = counter(progress, "budget", per_run * len(runs))

    def done(rows: list[dict[str, Any]]) -> None:
        for _ in rows:
            step()

    with contextlib.nullcontext(tasks) if tasks is not None else Tasks() as t:
        plans = [[d for k in range(n_launch) for d in plan_launch(b, k)] for b in benches]
        results = t.map(run_frames, [(b, p, method) for b, p in zip(benches, plans, strict=True)], done)
    summaries, errors, frames = {}, {}, []
    for (name, _, _), rows in zip(runs, results, strict=True):
        summaries[name] = run_summary(rows)
        frames += [{"run": name, **r} for r in rows]
        errors[name] = {
            (solver, ang): np.array([r[f"{solver}_{ang}_error_arcsec"] for r in rows], dtype=float)
            for solver in SOLVERS
            for ang in ANGLES
        }
    jac = sensitivities(bench)
    table = []
    for name, label, on in runs:
        s = on[0] if len(on) == 1 else None
        contribution = {
            solver: {
                ang: float(
                    np.sqrt(np.nanmean((errors[name][solver, ang] - errors["floor"][solver, ang]) ** 2))
                )
                for ang in ANGLES
            }
            for solver in SOLVERS
        }
        table.append(
            BudgetEntry(
                source=name,
                label=label,
                settings=(
                    {k: _value(bench, k) for src in on for k in src.keys} | extras.get(name, {})
                    if s is not None
                    else {}
                ),
                run=True,
                summary=summaries[name],
                contribution_arcsec=contribution,
                linear_sigma_arcsec=_linear(bench, s, jac) if s is not None else None,
                fixed_per_instrument=s is not None and s.fixed,
            )
        )
    for s in skipped:
        table.insert(
            len(table) - 1,
            BudgetEntry(
                s.name,
                s.label,
                {k: _value(bench, k) for k in s.keys},
                False,
                note="off in this bench",
                fixed_per_instrument=s.fixed,
            ),
        )
    alone = [name for name, _, on in runs if len(on) == 1 and name not in extras]  # each source once
    rss = {
        solver: {ang: _combined(errors["floor"][solver, ang], [errors[n][solver, ang] for n in alone])
                 for ang in ANGLES}
        for solver in SOLVERS
    }  # fmt: skip
    protocol = BudgetProtocol(
        launches=n_launch,
        segments=bench.campaign.segments,
        frames_per_segment=bench.budget.frames_per_segment,
        frames_per_run=per_run,
        runs=len(runs),
        centroid_method=method_name(method),
    )
    return BudgetResult(protocol, tuple(table), rss, jac, tuple(frames))


def run_budget(
    bench: BenchConfig,
    method: str | Plugin = "mle",
    progress: Progress | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> BudgetResult:
    """The budget alone (``avubench budget``), with the machine it ran on; nothing is written
    (:meth:`BudgetResult.save` writes ``budget.json``, its CSV tables and ``budget.html``).

    Its runs are tasks on ``workers`` local processes (1: this process) or at ``scheduler``.
    """
    from avubench.bench.limits import check_count
    from avubench.bench.output.machine import machine_description

    check_count("workers", workers)
    with Tasks(workers, scheduler) as tasks:
        budget = error_budget(bench, method, progress, tasks)
    return dataclasses.replace(budget, machine=machine_description())
