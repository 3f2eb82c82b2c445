"""The error budget: each error source alone, then all together, by Monte Carlo; and the sensitivities.

Monte Carlo. Every run is the campaign's protocol (:mod:`bench.launch`) shortened to
``budget.launches`` launches of ``budget.frames_per_segment`` frames per segment, every frame
rendered, read by the detector and measured by the pipeline, as in a campaign. The *floor* run
switches every source of :data:`SOURCES` off: what remains is the simulator's own render noise,
the centroid model on the (defocused, diffracted) spot, and the paper solver's method error at
the segments' attitudes. The sources are the campaign's draws, each detector model but
diffraction and the read-out, and the optical effects that are errors of the image (vignetting, reflectance,
second surface, figure error, stray light; not the defocus, which is the design). Each source
is then switched on alone at the bench's value, and finally all together. All runs share the
campaign's seeds, so their frames differ only by the source. A source that the bench already
sets to zero is not run. Each run is summarised per solver and
angle by its bias, σ within a launch, σ launch to launch (as :func:`bench.launch.launch_statistics`)
and RMS error against truth. A source's *contribution* is the RMS over the frames of its error
minus the floor run's error on the same frame: the frames are paired (same seeds), so the render
and detector noise that both share cancel, and what is left is what the source adds.

Sensitivities. ∂(α̂, γ̂)/∂p for the errors of :data:`optics.sensitivity.PARAMETERS`, at the
bench's attitude, by drjit autodiff and by central differences side by side. Where a source is
one of those errors, the linear prediction ``√Σ (∂α̂/∂p_k · σ_k)²`` stands beside its Monte Carlo.
Angles in arcseconds throughout.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.studies.launch import launch_statistics, plan_launch, run_frame
from avubench.optics.sensitivity import (
    PARAMETERS,
    OperatingPoint,
    jacobian_autodiff,
    jacobian_finite_difference,
)

__all__ = [
    "SOURCES",
    "ErrorSource",
    "budget_rows",
    "error_budget",
    "headline",
    "run_summary",
    "saturated_runs",
    "sensitivities",
    "sensitivity_rows",
]

SOLVERS = ("paper", "exact")
ANGLES = ("alpha", "gamma")


@dataclass(frozen=True)
class ErrorSource:
    """An error source: the bench keys (``section.key``) that switch it on at their bench values.

    ``linear`` maps sensitivity parameters (:data:`optics.sensitivity.PARAMETERS`) to the key
    whose value is their σ, and ``sigma_factor`` turns that value into a σ (``1/√12`` for a
    quantisation step), where the source is such an error; else it is empty.
    """

    name: str
    label: str
    keys: tuple[str, ...]
    linear: tuple[tuple[str, str], ...] = ()
    sigma_factor: float = 1.0


_READINGS = ("reading_phi", "reading_psi", "reading_theta")
#: The detector models that are sources. The read-out (gain, offset, ADC) stays on in every run:
#: a frame needs one, and without it the DN would be electrons clipped at 16 bits, which a floor
#: without vignetting and with a perfect mirror saturates. Its quantisation is in the floor.
_DETECTOR = ("shot_noise", "dark_current", "prnu", "full_well", "smear", "read_noise", "hot_pixels")
#: The optical effects that are errors of the image, not design choices (defocus is one).
_OPTICS = (
    ("vignetting", "vignetting by the mirror aperture and the pupil"),
    ("reflectance", "mirror reflectance"),
    ("second_surface", "second-surface mirror, its wedge and ghost"),
    ("figure_error", "mirror surface-figure error"),
    ("stray_light", "stray light off the housing"),
)


def _model_doc(model: str) -> str:
    """The meaning of detector model ``sensor_models.<model>``, as the bench file documents it."""
    return BenchConfig.specs()["sensor_models"][model].doc.split(" (")[0]


#: The error sources of the budget, in the order of the protocol (module docstring).
SOURCES: tuple[ErrorSource, ...] = (
    ErrorSource(
        "angle_sensor_noise",
        "angle-sensor noise",
        ("campaign.sensor_noise_arcsec",),
        tuple((p, "campaign.sensor_noise_arcsec") for p in _READINGS),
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
    ErrorSource("thermal", "thermal change of the mounting", ("campaign.thermal_arcsec",)),
    ErrorSource(
        "passport",
        "mirror passport error",
        ("campaign.passport_sigma_arcsec",),
        (("passport_A", "campaign.passport_sigma_arcsec"), ("passport_h", "campaign.passport_sigma_arcsec")),
    ),
    ErrorSource("flicker", "source flicker", ("campaign.flicker_percent",)),
    *(ErrorSource(f"detector_{m}", f"detector: {_model_doc(m)}", (f"sensor_models.{m}",)) for m in _DETECTOR),
    *(ErrorSource(f"optics_{e}", f"optics: {label}", (f"effects.{e}",)) for e, label in _OPTICS),
)


def _value(bench: BenchConfig, key: str) -> Any:
    section, name = key.split(".")
    return getattr(getattr(bench, section), name)


def _off(value: Any) -> Any:
    return False if isinstance(value, bool) else type(value)(0)


def _is_on(bench: BenchConfig, source: ErrorSource) -> bool:
    return any(_value(bench, k) != _off(_value(bench, k)) for k in source.keys)


def _budget_bench(bench: BenchConfig, on: tuple[ErrorSource, ...]) -> BenchConfig:
    """The bench with the budget's protocol, every source off except those in ``on``."""
    overrides = [
        f"campaign.frames_per_segment={bench.budget.frames_per_segment}",
        *(f"{k}={_toml(_off(_value(bench, k)))}" for s in SOURCES if s not in on for k in s.keys),
    ]
    return bench.with_overrides(overrides)


def _toml(v: Any) -> str:
    return ("true" if v else "false") if isinstance(v, bool) else repr(v)


def run_summary(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, float]]]:
    """Per solver and angle: bias, σ within, σ launch to launch (arcsec, as the campaign) and RMS error."""
    stats = launch_statistics(rows, 1.0)
    out: dict[str, dict[str, dict[str, float]]] = {}
    for solver in SOLVERS:
        out[solver] = {}
        for ang in ANGLES:
            e = np.array([r[f"{solver}_{ang}_error_arcsec"] for r in rows], dtype=float)
            st = stats[solver][ang]
            out[solver][ang] = {
                "bias_arcsec": st["bias_arcsec"],
                "within_arcsec": st["within_arcsec"],
                "between_arcsec": st["between_arcsec"],
                "rms_arcsec": float(np.sqrt(np.nanmean(e**2))),
                "lost_frames": int(np.count_nonzero(~np.isfinite(e))),
                "saturated_frames": sum("saturated" in r["flags"].split(",") for r in rows),
            }
    return out


def sensitivities(bench: BenchConfig) -> dict[str, Any]:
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
    out: dict[str, Any] = {
        "parameters": [{"name": p.name, "unit": p.unit, "meaning": p.doc} for p in PARAMETERS],
        "backend": backend if note is None else None,
        "autodiff_note": note,
        "operating_point": "the bench's gimbal attitude (gimbal section)",
    }
    for solver in SOLVERS:
        fd = jacobian_finite_difference(op, solver)  # type: ignore[arg-type]
        ad = jacobian_autodiff(op, solver, backend) if note is None else None  # type: ignore[arg-type]
        diff = max(abs(ad[a][p] - fd[a][p]) for a in ANGLES for p in fd[a]) if ad is not None else None
        out[solver] = {"autodiff": ad, "finite_difference": fd, "max_abs_difference": diff}
    return out


def _linear(bench: BenchConfig, source: ErrorSource, jac: dict[str, Any]) -> dict[str, Any] | None:
    """The linear prediction σ of α̂, γ̂ per solver for a source that is one of the parameters."""
    if not source.linear:
        return None
    out = {}
    for solver in SOLVERS:
        j = jac[solver]["autodiff"] or jac[solver]["finite_difference"]
        out[solver] = {
            ang: math.sqrt(
                sum((j[ang][p] * _value(bench, key) * source.sigma_factor) ** 2 for p, key in source.linear)
            )
            for ang in ANGLES
        }
    return out


def error_budget(
    bench: BenchConfig, method: str = "mle", progress: Callable[[int, int], None] | None = None
) -> dict[str, Any]:
    """The budget of ``bench`` (module docstring), JSON-ready; ``progress(done, total)`` per frame.

    ``frames`` holds every frame's row (:func:`bench.launch.run_frame`, with its ``run``: floor,
    a source's name, or all); the rest summarises them.
    """
    runs: list[tuple[str, str, tuple[ErrorSource, ...]]] = [("floor", "none (the floor)", ())]
    skipped = []
    for s in SOURCES:
        if _is_on(bench, s):
            runs.append((s.name, s.label, (s,)))
        else:
            skipped.append(s)
    runs.append(("all", "all together", SOURCES))
    n_launch = bench.budget.launches
    plans = {}
    for name, _, on in runs:
        b = _budget_bench(bench, on)
        plans[name] = (b, [d for k in range(n_launch) for d in plan_launch(b, k)])
    total, done = sum(len(p) for _, p in plans.values()), 0
    summaries, errors, frames = {}, {}, []
    for name, _, _ in runs:
        b, plan = plans[name]
        rows = []
        for d in plan:
            rows.append(run_frame(b, d, method))
            done += 1
            if progress is not None:
                progress(done, total)
        summaries[name] = run_summary(rows)
        frames += [{"run": name, **r} for r in rows]
        errors[name] = {
            (solver, ang): np.array([r[f"{solver}_{ang}_error_arcsec"] for r in rows], dtype=float)
            for solver in SOLVERS
            for ang in ANGLES
        }
    jac = sensitivities(bench)
    floor = summaries["floor"]
    table = []
    for name, label, on in runs:
        s = on[0] if len(on) == 1 else None
        entry: dict[str, Any] = {
            "source": name,
            "label": label,
            "settings": {k: _value(bench, k) for src in on for k in src.keys} if s is not None else {},
            "run": True,
            "summary": summaries[name],
            "contribution_arcsec": {
                solver: {
                    ang: float(
                        np.sqrt(np.nanmean((errors[name][solver, ang] - errors["floor"][solver, ang]) ** 2))
                    )
                    for ang in ANGLES
                }
                for solver in SOLVERS
            },
            "linear_sigma_arcsec": _linear(bench, s, jac) if s is not None else None,
        }
        table.append(entry)
    for s in skipped:
        table.insert(
            len(table) - 1,
            {"source": s.name, "label": s.label, "settings": {k: _value(bench, k) for k in s.keys},
             "run": False, "note": "off in this bench"},
        )  # fmt: skip
    alone = [e for e in table if e["run"] and e["source"] not in ("floor", "all")]
    rss = {
        solver: {
            ang: math.sqrt(
                floor[solver][ang]["rms_arcsec"] ** 2
                + sum(e["contribution_arcsec"][solver][ang] ** 2 for e in alone)
            )
            for ang in ANGLES
        }
        for solver in SOLVERS
    }
    return {
        "protocol": {
            "launches": n_launch,
            "segments": bench.campaign.segments,
            "frames_per_segment": bench.budget.frames_per_segment,
            "frames_per_run": len(plans["floor"][1]),
            "runs": len(runs),
            "centroid_method": method,
        },
        "sources": table,
        "floor_plus_sources_rss_arcsec": rss,
        "sensitivities": jac,
        "frames": frames,
    }


def headline(entry: dict[str, Any]) -> dict[str, dict[str, float]]:
    """A run's figure per solver and angle (arcsec): the RMS error for the floor and all together,
    the contribution for a source alone."""
    if entry["source"] in ("floor", "all"):
        return {s: {a: entry["summary"][s][a]["rms_arcsec"] for a in ANGLES} for s in SOLVERS}
    return entry["contribution_arcsec"]


def saturated_runs(budget: dict[str, Any]) -> list[str]:
    """The labels of the runs with a saturated frame."""
    return [
        e["label"]
        for e in budget["sources"]
        if e["run"] and e["summary"]["exact"]["alpha"]["saturated_frames"]
    ]


def budget_rows(budget: dict[str, Any]) -> list[dict[str, Any]]:
    """The budget as flat table rows (one per source, solver and angle; arcsec), for CSV."""
    keys = ("bias_arcsec", "within_arcsec", "between_arcsec", "rms_arcsec", "lost_frames", "saturated_frames")
    rows = []
    for e in budget["sources"]:
        for solver in SOLVERS:
            for ang in ANGLES:
                r: dict[str, Any] = {
                    "source": e["source"],
                    "label": e["label"],
                    "solver": solver,
                    "angle": ang,
                }
                if e["run"]:
                    lin = e["linear_sigma_arcsec"]
                    r |= {k: e["summary"][solver][ang][k] for k in keys}
                    r["contribution_arcsec"] = e["contribution_arcsec"][solver][ang]
                    r["linear_sigma_arcsec"] = lin[solver][ang] if lin else math.nan
                    r["note"] = ""
                else:
                    r |= dict.fromkeys((*keys, "contribution_arcsec", "linear_sigma_arcsec"), math.nan)
                    r["note"] = e["note"]
                rows.append(r)
    return rows


def sensitivity_rows(sens: dict[str, Any]) -> list[dict[str, Any]]:
    """The sensitivities as flat rows (one per solver and parameter; arcsec per unit), for CSV."""
    rows = []
    for solver in SOLVERS:
        ad, fd = sens[solver]["autodiff"], sens[solver]["finite_difference"]
        for p in sens["parameters"]:
            r: dict[str, Any] = {"solver": solver, "parameter": p["name"], "unit": p["unit"]}
            for ang in ANGLES:
                r[f"d_{ang}_autodiff_arcsec_per_unit"] = ad[ang][p["name"]] if ad else math.nan
                r[f"d_{ang}_finite_difference_arcsec_per_unit"] = fd[ang][p["name"]]
            rows.append(r)
    return rows
