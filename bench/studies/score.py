"""Scoring centroids against a dataset's truth: ``avubench score``, ``centroid-eval --dataset`` and
the one scorecard both write.

``avubench score DATASET RESULTS.csv…`` reads an outside algorithm's results: a CSV with the
columns ``stem, x_px, y_px`` and optionally ``sigma_px`` (pixel positions, METHOD.md §7), one row
per frame of the dataset (by its ``stem``). A frame of the set missing from the file, or a
non-finite value, is a failure. ``centroid-eval --dataset DIR --methods …`` runs the methods on
the set's DN frames through the pipeline (:mod:`avubench.bench.studies.centroid_eval`) and hands
their centroids here: the same rows, the same :class:`Scorecard`, the same table and files.

Two truths per frame (:class:`~avubench.bench.studies.dataset_reader.Dataset`), each answering its
own question:

- the centre of the frame's noise-free light, ``light_x_px, light_y_px``: what the algorithm
  itself gets wrong (``light_*`` keys, the bound and the efficiency, the pulls, the pairs);
- the chief ray's spot, ``spot_x_px, spot_y_px``: what the algorithm and the optics (the return's
  vignetting shift) together cost the solver (``bias_*``, ``rms_px``, and α, γ through the exact
  solver at the frame's bench and readings).

The scorecard (``score.json``) holds ``{"dataset", "suite", "frames", "plan_frames", "methods":
{NAME: {...}}, "pairs": [...]}``; NAME is the method's name or the results file's stem;
``suite`` the benchmark suite's tag (``null`` for a set not made with ``--suite``), ``frames``
the frames in the set and ``plan_frames`` those of its plan (a suite's whole plan where the set
renders its first N: "N of M"). For each method, px and arcsec:

- ``frames``, ``failures``, ``flagged_frames`` (integers: frames scored, frames with no usable
  centroid, frames the pipeline flagged);
- ``light_bias_x_px``, ``light_bias_y_px`` (mean error against the light's centre) with their
  95 % Student-t intervals ``light_bias_x_ci95_px``, ``light_bias_y_ci95_px`` (``[lo, hi]``,
  :func:`avubench.bench.statistics.mean_ci95`), ``light_rms_px`` (radial RMS);
- ``bias_x_px``, ``bias_y_px`` (against the chief ray) with ``bias_x_ci95_px``,
  ``bias_y_ci95_px``, ``rms_px`` (radial); ``alpha_mean_arcsec``, ``gamma_mean_arcsec`` with
  ``alpha_mean_ci95_arcsec``, ``gamma_mean_ci95_arcsec``, ``alpha_rms_arcsec``,
  ``gamma_rms_arcsec``: the exact solver's α, γ errors of each frame's centroid;
- ``crb_rms_px``: the radial RMS over the frames of the Cramér–Rao bound of each frame's true
  noise-free shape (:func:`light_bound`); ``efficiency = crb_rms_px / light_rms_px`` (at most 1 up
  to sampling error for an unbiased algorithm; NaN where a frame has no bound) with
  ``efficiency_ci95`` (``[lo, hi]``: the χ² interval of the light RMS, two error components a
  frame, :func:`avubench.bench.statistics.sigma_ci95`);
  ``crb_gauss_rms_px``, the Gaussian-equivalent bound of the same frames (:func:`frame_bound`);
- ``pull_rms``: ``√mean((e/σ)²)`` of the errors against the light's centre over the σ the
  method reports per axis (1: its σ is honest; ``null`` for a method that reports none);
- ``time_per_frame_s``: the method's own call alone; ``pipeline_time_per_frame_s``: decoding the
  DN frame and the whole pipeline on it (background, detection, the method, the solver); both
  means over the frames measured, ``null`` for a results file (nothing was run here).

``pairs``: for every two methods, over the frames both scored, the mean of ``a``'s squared radial
error minus ``b``'s (against the light's centre, px²; negative: ``a`` is the closer) with its 95 %
interval and the two-sided Wilcoxon signed-rank p-value
(:func:`avubench.bench.statistics.paired_comparison`): ``{"a", "b", "frames",
"mean_difference_px2", "mean_difference_ci95_px2", "p_value", "significant"}`` (significant: p
below 0.05). Two methods with identical centroids on every frame give a difference of exactly 0,
a zero-width interval, ``p_value`` 1 and ``significant`` false.

Beside it: ``score_frames.csv`` (a row per method and frame, :data:`FRAME_COLUMNS`),
``score_s_curve.png`` (mean error in bins of the sub-pixel phase, against the light's centre and
against the chief ray), ``score_error_vs_signal.png`` and ``score.html`` (the tables, the pairs as
a matrix, the plots).

The Gaussian-equivalent bound of a frame (:func:`frame_bound`) is that of the pixel-integrated
Gaussian (:func:`avubench.pipeline.crb.crb`, position, flux, width and background all unknown)
with the frame's own noise-free spot: its photo-electrons (from the irradiance the frame was
rendered with), its RMS width (second moments within ±8 px, less the pixel's 1/12 px²), its
sub-pixel phase, and the sensor's dark background, read noise and rounding (``gain²/12``).
A sensor with its shot noise off has no bound here (NaN), nor a set written without its
irradiance EXR (``dataset --files``), whose frames' signal is then the whole frame's
photo-electrons (``spot_mean_electrons_e``, the sensor's record). The DN frames are read from
whichever DN file the set has (PNG, EXR or FITS); a set with none is refused in one line.

:func:`light_bound` is the bound of the frame's true noise-free shape (issue 24): the frame
rendered again with the CCD's pixels split 4 × 4 (the same seed and readings, the samples per
pixel divided by 16), its photo-electrons (charge diffusion applied, the fixed patterns left out),
and :func:`avubench.pipeline.crb.image_bound` over ±8 px about the light's centre: the position,
the flux and the background unknown, the sensor's shot, dark, read and rounding noise.
:func:`frame_light_bound` gives it for a dataset's frame, once per frame and process (the render is
the costly part of a score: about as long as the frame's own render).
"""

from __future__ import annotations

import csv
import functools
import html
import itertools
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.output.records import Record
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.statistics import mean_ci95, paired_comparison, pull_rms, sigma_ci95
from avubench.bench.studies.dataset_reader import Dataset, load_dataset
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.pipeline.crb import crb, image_bound
from avubench.pipeline.measure import gimbal_of_truth
from avubench.pipeline.plugins import Plugin
from avubench.pipeline.solve import solve_spot
from avubench.scenes.detector import diffuse_charge, photo_electrons
from avubench.scenes.settings import RenderSettings

__all__ = [
    "FRAME_COLUMNS", "REASONS", "SCORE_FILES", "FrameBound", "FrameBounds", "MethodScore", "PairScore",
    "Scorecard", "centroid_rows", "frame_bound", "frame_bounds", "frame_light_bound", "frame_row",
    "light_bound", "read_results", "score_centroids", "score_pairs", "score_results", "score_rows",
    "scorecard", "solved_errors",
]  # fmt: skip

#: Columns of the per-frame CSV of a score: the two truths (``spot_*``: the chief ray, ``light_*``:
#: the light's centre), the centroid and its σ per axis, its errors against each (``error_*``,
#: ``light_error_*``), its α, γ errors, whether it failed and the pipeline's flags, the sub-pixel
#: phase of each truth, the spot's signal (e⁻), the frame's bounds (``crb_*``: of its light;
#: ``crb_gauss_*``: Gaussian-equivalent), the method's and the pipeline's seconds, and a failure's
#: reason (:data:`REASONS`). px, arcsec, s.
FRAME_COLUMNS = (
    "method", "stem", "spot_x_px", "spot_y_px", "light_x_px", "light_y_px", "x_px", "y_px", "sigma_x_px",
    "sigma_y_px", "error_x_px", "error_y_px", "light_error_x_px", "light_error_y_px", "alpha_error_arcsec",
    "gamma_error_arcsec", "failed", "flags", "phase_x_px", "phase_y_px", "light_phase_x_px",
    "light_phase_y_px", "signal_e", "crb_x_px", "crb_y_px", "crb_gauss_x_px", "crb_gauss_y_px",
    "method_time_s", "pipeline_time_s", "reason",
)  # fmt: skip
#: Why a frame of a score failed (``reason``; empty for a frame scored).
REASONS = {
    "no_result": "the results file has no row for the frame, or the pipeline found no spot",
    "not_a_number": "the row's x_px, y_px are missing or not finite numbers",
    "hash_mismatch": "the frame's files differ from the manifest's SHA-256",
    "not_solved": "a centroid off the CCD: the solver had nothing to solve",
}

#: The files a scorecard writes into its folder.
SCORE_FILES = (
    "score.json", "score_frames.csv", "score_s_curve.png", "score_error_vs_signal.png", "score.html"
)  # fmt: skip

Interval = tuple[float, float]


@dataclass(frozen=True)
class MethodScore(Record):
    """One method's score over a dataset's frames (module docstring); px, arcsec, s; intervals
    ``(lo, hi)``, written ``[lo, hi]``."""

    frames: int
    failures: int
    flagged_frames: int
    light_bias_x_px: float
    light_bias_y_px: float
    light_bias_x_ci95_px: Interval
    light_bias_y_ci95_px: Interval
    light_rms_px: float
    bias_x_px: float
    bias_y_px: float
    bias_x_ci95_px: Interval
    bias_y_ci95_px: Interval
    rms_px: float
    alpha_mean_arcsec: float
    gamma_mean_arcsec: float
    alpha_mean_ci95_arcsec: Interval
    gamma_mean_ci95_arcsec: Interval
    alpha_rms_arcsec: float
    gamma_rms_arcsec: float
    crb_rms_px: float
    efficiency: float
    efficiency_ci95: Interval
    crb_gauss_rms_px: float
    pull_rms: float | None
    time_per_frame_s: float | None
    pipeline_time_per_frame_s: float | None


@dataclass(frozen=True)
class PairScore(Record):
    """Method ``a`` against method ``b`` on the ``frames`` both scored (module docstring): the mean
    of ``a``'s squared radial error minus ``b``'s against the light's centre (px²), its interval, the
    Wilcoxon signed-rank p-value and whether it is below 0.05."""

    a: str
    b: str
    frames: int
    mean_difference_px2: float
    mean_difference_ci95_px2: Interval
    p_value: float
    significant: bool


def _dash(v: float | None, digits: int = 3) -> str:
    return "—" if v is None or not math.isfinite(v) else f"{v:.{digits}g}"


@dataclass(frozen=True)
class Scorecard(Result):
    """The scores of one or more methods on one dataset, their pairs, and the per-frame rows (in
    their CSV); ``save(dir)`` writes :data:`SCORE_FILES`."""

    JSON_SKIP = ("rows",)

    dataset: str
    suite: dict[str, Any] | None
    frames: int
    plan_frames: int | None
    methods: dict[str, MethodScore]
    pairs: tuple[PairScore, ...] = ()
    rows: tuple[dict[str, Any], ...] = ()
    #: The master flat the built-in methods saw (``"none"``, ``"sensor"``:
    #: :mod:`avubench.bench.studies.flat`); ``None`` for results files, whose own pipeline is theirs.
    flat_field: str | None = None

    def what(self) -> str:
        """The dataset in words: its name, the suite (version, "N of M" frames) or its frames."""
        of = f"{self.frames} of {self.plan_frames}" if self.plan_frames is not None else f"{self.frames}"
        if self.suite:
            return f"{self.dataset} (suite {self.suite['name']} v{self.suite['version']}, {of} frames)"
        return f"{self.dataset} ({of} frames)"

    def table(self) -> Table:
        """The methods side by side against the light's centre (the algorithm's own error): counts,
        bias, RMS, the bound, the efficiency, the pulls, the method's own time and the pipeline's
        per frame. px, s."""
        rows = [
            (name, s.frames, s.failures, s.flagged_frames, s.light_bias_x_px, s.light_bias_y_px,
             s.light_rms_px, s.crb_rms_px, s.efficiency, s.pull_rms, s.time_per_frame_s,
             s.pipeline_time_per_frame_s)
            for name, s in self.methods.items()
        ]  # fmt: skip
        return Table.of(
            f"centroids scored on {self.what()}, against each frame's light"
            + (", flat-fielded by the sensor's master flat" if self.flat_field == "sensor" else ""),
            ("method", "frames", "failures", "flagged", "light bias x px", "light bias y px", "light RMS px",
             "CRB px", "CRB/RMS", "pull RMS", "method s/frame", "pipeline s/frame"),
            rows,
            note="light: the centre of each frame's noise-free light (what the algorithm itself gets wrong); "
            "CRB: the Cramér–Rao bound of each frame's light, CRB/RMS its efficiency",
        )  # fmt: skip

    def solver_table(self) -> Table:
        """The methods side by side against the chief ray's spot (what the algorithm and the optics
        cost the solver): bias and RMS (px), α and γ mean and RMS through the exact solver (arcsec)."""
        rows = [
            (name, s.frames - s.failures, s.bias_x_px, s.bias_y_px, s.rms_px, s.alpha_mean_arcsec,
             s.gamma_mean_arcsec, s.alpha_rms_arcsec, s.gamma_rms_arcsec)
            for name, s in self.methods.items()
        ]  # fmt: skip
        return Table.of(
            f"centroids scored on {self.what()}, against the chief ray, through the exact solver",
            ("method", "frames scored", "bias x px", "bias y px", "RMS px", "α mean ″", "γ mean ″", "α RMS ″",
             "γ RMS ″"),
            rows,
        )  # fmt: skip

    def pairs_table(self) -> Table:
        """Every pair: frames, mean difference of squared errors (px²) with its interval, p-value."""
        return Table.of(
            "paired comparisons: mean of a's squared error minus b's against the light's centre",
            ("a", "b", "frames", "mean difference px²", "ci95 lo px²", "ci95 hi px²", "Wilcoxon p",
             "significant"),
            [(p.a, p.b, p.frames, p.mean_difference_px2, *p.mean_difference_ci95_px2, p.p_value,
              p.significant) for p in self.pairs],
        )  # fmt: skip

    def pairs_matrix(self) -> Table:
        """The pairs as a matrix (the HTML scorecard's): row ``a``, column ``b``, the mean difference
        of squared errors (px², negative: the row's method is the closer) and its p-value."""
        names = list(self.methods)
        cell: dict[tuple[str, str], str] = {}
        for p in self.pairs:
            lo, hi = p.mean_difference_ci95_px2
            text = f"{_dash(p.mean_difference_px2)} [{_dash(lo)}, {_dash(hi)}], p = {_dash(p.p_value, 2)}"
            cell[(p.a, p.b)] = text + (" *" if p.significant else "")
            flip = f"{_dash(-p.mean_difference_px2)} [{_dash(-hi)}, {_dash(-lo)}], p = {_dash(p.p_value, 2)}"
            cell[(p.b, p.a)] = flip + (" *" if p.significant else "")
        return Table.of(
            "paired comparisons (row minus column: mean difference of squared errors, px², 95 % interval, "
            "Wilcoxon p; * below 0.05)",
            ("method", *names),
            [(a, *(cell.get((a, b), "") for b in names)) for a in names],
        )

    def tables(self) -> list[Table]:
        """:meth:`table`, :meth:`solver_table`, and :meth:`pairs_table` where there are two methods or
        more."""
        return [self.table(), self.solver_table(), *([self.pairs_table()] if self.pairs else [])]

    def files(self) -> dict[str, Any]:
        """:data:`SCORE_FILES`: the per-frame CSV, the two plots, ``score.json`` and ``score.html``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.plots import plot_score
        from avubench.bench.output.tables_io import csv_text

        rows = list(self.rows)
        plots = plot_score(rows)
        tables = [self.table(), self.solver_table(), *([self.pairs_matrix()] if self.pairs else [])]
        return {
            "score_frames.csv": csv_text(rows, FRAME_COLUMNS),
            **dict(plots),
            "score.json": json_text(self.to_json()) + "\n",
            "score.html": self.page_html(tables, plots),
        }

    def page_html(self, tables: list[Table], plots: list[tuple[str, bytes]]) -> str:
        """``score.html``: the ``tables`` (the methods side by side, the pairs as a matrix), then the
        ``plots`` ((file name, PNG bytes) pairs), embedded."""
        from avubench.bench.output.report import data_uri, html_table, img_html, page_html

        what = "no suite"
        if self.suite:
            s = self.suite
            what = f"benchmark suite {s['name']} v{s['version']}, seed {s['seed']}"
        parts = [
            "<h1>avubench scorecard</h1>",
            f"<p>{html.escape(self.what())}: {html.escape(what)}. Two truths per frame: the centre of "
            "its noise-free light (the algorithm's own error: light bias, RMS, the Cramér–Rao bound of the "
            "frame's light and the efficiency CRB/RMS, the pulls, the paired comparisons) and the chief "
            "ray's spot (what the algorithm and the optics cost the solver: bias, RMS, and α, γ through the "
            "exact solver at each frame's readings); docs/PIPELINE.md.</p>",
            *(html_table(t) for t in tables),
        ]
        for name, png in plots:
            parts.append(img_html(Path(name).stem.replace("score_", "").replace("_", " "), data_uri(png)))
        return page_html("avubench scorecard", parts)


@dataclass(frozen=True)
class FrameBound:
    """The Gaussian-equivalent bound of one frame (module docstring): its signal (e⁻), its spot's
    RMS width and the Cramér–Rao bounds in x and y (px)."""

    signal_e: float
    width_px: float
    crb_x_px: float
    crb_y_px: float


@dataclass(frozen=True)
class FrameBounds:
    """What bounds any centroid on one frame: the bound of its light (``crb_x_px``, ``crb_y_px``,
    :func:`frame_light_bound`) and the Gaussian-equivalent one (``gauss``, :func:`frame_bound`); px."""

    crb_x_px: float
    crb_y_px: float
    gauss: FrameBound


def frame_bound(ds: Dataset, i: int, half_px: int = 8) -> FrameBound:
    """The Gaussian-equivalent Cramér–Rao bound of frame ``i`` of ``ds`` (module docstring); NaN for a
    changed frame, and for a set without its irradiance EXR (``dataset --files``), which it is
    computed from: its signal is then the whole frame's photo-electrons (the manifest's
    ``spot_mean_electrons_e``)."""
    if not ds.intact(i):
        return FrameBound(math.nan, math.nan, math.nan, math.nan)
    t = ds.truth(i)
    if ds.file_of("irradiance") is None:
        return FrameBound(float(t.get("spot_mean_electrons_e", math.nan)), math.nan, math.nan, math.nan)
    inst = ds.frame_instrument(i)
    s = inst.sensor
    mean = photo_electrons(inst, ds.image(i, "irradiance"))
    cx, cy = round(t["spot_x_px"]), round(t["spot_y_px"])
    win = mean[max(0, cy - half_px) : cy + half_px + 1, max(0, cx - half_px) : cx + half_px + 1]
    n = float(win.sum())
    if n <= 0.0 or not s.on("shot_noise"):
        return FrameBound(n, math.nan, math.nan, math.nan)
    yy, xx = np.indices(win.shape)
    var = [float((win * (v - (win * v).sum() / n) ** 2).sum() / n) for v in (xx, yy)]
    width = math.sqrt(max(0.5 * (var[0] + var[1]) - 1.0 / 12.0, 0.01))
    dark = s.dark_current_e_per_s * s.exposure_s if s.on("dark_current") else 0.0
    step = s.gain_e_per_dn if s.on("adc") else 1.0  # electrons per DN: the read-out's rounding
    read = math.sqrt(s.read_noise_counts**2 + step * step / 12.0)
    px, py = t["spot_x_px"] - cx, t["spot_y_px"] - cy
    try:
        bx, by = crb(width, n, dark, read, x0=px, y0=py)
    except np.linalg.LinAlgError:
        bx = by = math.nan
    return FrameBound(n, width, bx, by)


def light_bound(
    inst: Instrument,
    settings: RenderSettings,
    gimbal: GimbalAngles | None,
    centre_px: tuple[float, float],
    seed: int | None = None,
    supersample: int = 4,
    half_px: int = 8,
) -> tuple[float, float]:
    """The Cramér–Rao bounds ``(σ_x, σ_y)``, px, of the frame of ``inst`` at readings ``gimbal`` (rad;
    default the instrument's) rendered with ``settings`` and ``seed``, from its true noise-free
    shape (module docstring) over the CCD pixels within ``half_px`` of ``centre_px`` (column, row).
    NaN where nothing is lit there."""
    from avubench.scenes.render import render_frame

    k = supersample
    fine = inst.replace(camera=inst.camera.split_pixels(k))
    frame = render_frame(fine, settings, gimbal, seed=seed, spp=max(1, settings.spp // (k * k)))
    s = inst.sensor
    mu = photo_electrons(fine, frame.irradiance)  # e⁻ per fine pixel
    if s.on("charge_diffusion") and s.charge_diffusion_m > 0.0:
        mu = diffuse_charge(mu, s.charge_diffusion_m / fine.camera.pixel_pitch_m)
    cx, cy = round(centre_px[0]), round(centre_px[1])
    x0, y0 = max(0, cx - half_px), max(0, cy - half_px)
    x1, y1 = min(inst.camera.width_px, cx + half_px + 1), min(inst.camera.height_px, cy + half_px + 1)
    win = mu[y0 * k : y1 * k, x0 * k : x1 * k]
    if x1 - x0 < 3 or y1 - y0 < 3 or not win.sum() > 0:
        return math.nan, math.nan
    dark = s.dark_current_e_per_s * s.exposure_s if s.on("dark_current") else 0.0
    return image_bound(win, s, dark, k)


@functools.lru_cache(maxsize=4096)
def _light_bound_of(
    bench_toml: str, overrides: str, gimbal_rad: tuple[float, float, float] | None, seed: int,
    centre_px: tuple[float, float],
) -> tuple[float, float]:  # fmt: skip
    """:func:`light_bound` of a frame given as plain data (its bench as TOML, its overrides as the
    manifest's JSON), once per process."""
    from avubench.bench.config import bench_from_toml

    bench = bench_from_toml(bench_toml, "dataset").with_overrides(json.loads(overrides))
    gimbal = GimbalAngles(*gimbal_rad) if gimbal_rad is not None else None
    return light_bound(bench.instrument(), bench.render_settings(), gimbal, centre_px, seed=seed)


def frame_light_bound(ds: Dataset, i: int) -> tuple[float, float]:
    """The bound ``(σ_x, σ_y)``, px, of frame ``i``'s true noise-free shape (:func:`light_bound` at
    the frame's bench, true gimbal angles and seed, about its light's centre), computed once per
    frame and process; NaN for a changed frame."""
    if not ds.intact(i):
        return math.nan, math.nan
    t = ds.truth(i)
    g = gimbal_of_truth(t)
    return _light_bound_of(
        ds.bench.to_toml(), t.get("overrides") or "[]", (g.phi, g.psi, g.theta) if g is not None else None,
        int(t["seed"]), ds.light_px(i),
    )  # fmt: skip


def frame_bounds(ds: Dataset, i: int) -> FrameBounds:
    """:func:`frame_light_bound` and :func:`frame_bound` of frame ``i``."""
    bx, by = frame_light_bound(ds, i)
    return FrameBounds(bx, by, frame_bound(ds, i))


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(v)))) if v.size else math.nan


def _mean(v: np.ndarray) -> tuple[float, Interval]:
    """The mean and its 95 % interval (NaN for none; the interval NaN for one value)."""
    if v.size == 0 or not np.all(np.isfinite(v)):
        return math.nan, (math.nan, math.nan)
    m = mean_ci95(v)
    return m.mean, (m.lo, m.hi)


def _efficiency_ci95(bound: float, light: float, dof: int) -> Interval:
    """The 95 % interval of ``bound / light`` from the RMS's own χ² sampling error (``dof``: two
    error components a frame; NaN where either is not a positive finite number)."""
    if not (dof > 0 and light > 0 and math.isfinite(light) and math.isfinite(bound)):
        return math.nan, math.nan
    rms = sigma_ci95(light, dof)
    return bound / rms.hi, bound / rms.lo


def _mean_time(rows: list[dict[str, Any]], key: str) -> float | None:
    t = [r[key] for r in rows if math.isfinite(r[key])]
    return float(np.mean(t)) if t else None


def _method_score(mine: list[dict[str, Any]]) -> MethodScore:
    """The score of one method's per-frame rows (module docstring)."""
    ok = [r for r in mine if not r["failed"]]

    def col(key: str) -> np.ndarray:
        return np.array([r[key] for r in ok], dtype=np.float64)

    lx, ly, ex, ey = (col(k) for k in ("light_error_x_px", "light_error_y_px", "error_x_px", "error_y_px"))
    alpha, gamma = col("alpha_error_arcsec"), col("gamma_error_arcsec")
    light = _rms(np.hypot(lx, ly))
    bound = _rms(np.hypot(col("crb_x_px"), col("crb_y_px")))
    sigmas = np.concatenate([col("sigma_x_px"), col("sigma_y_px")])
    pull = pull_rms(np.concatenate([lx, ly]), sigmas) if ok else math.nan
    (lbx, lbx_ci), (lby, lby_ci) = _mean(lx), _mean(ly)
    (bx, bx_ci), (by, by_ci) = _mean(ex), _mean(ey)
    (am, am_ci), (gm, gm_ci) = _mean(alpha), _mean(gamma)
    return MethodScore(
        frames=len(mine),
        failures=len(mine) - len(ok),
        flagged_frames=sum(1 for r in mine if r["flags"]),
        light_bias_x_px=lbx, light_bias_y_px=lby, light_bias_x_ci95_px=lbx_ci, light_bias_y_ci95_px=lby_ci,
        light_rms_px=light,
        bias_x_px=bx, bias_y_px=by, bias_x_ci95_px=bx_ci, bias_y_ci95_px=by_ci, rms_px=_rms(np.hypot(ex, ey)),
        alpha_mean_arcsec=am, gamma_mean_arcsec=gm,
        alpha_mean_ci95_arcsec=am_ci, gamma_mean_ci95_arcsec=gm_ci,
        alpha_rms_arcsec=_rms(alpha), gamma_rms_arcsec=_rms(gamma),
        crb_rms_px=bound,
        efficiency=bound / light if light > 0 else math.nan,
        efficiency_ci95=_efficiency_ci95(bound, light, 2 * len(ok)),
        crb_gauss_rms_px=_rms(np.hypot(col("crb_gauss_x_px"), col("crb_gauss_y_px"))),
        pull_rms=pull if math.isfinite(pull) else None,
        time_per_frame_s=_mean_time(mine, "method_time_s"),
        pipeline_time_per_frame_s=_mean_time(mine, "pipeline_time_s"),
    )  # fmt: skip


def _by_method(rows: Iterable[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["method"], []).append(r)
    return by


def score_rows(rows: Iterable[dict[str, Any]]) -> dict[str, MethodScore]:
    """Per method (in the rows' order), the score of its per-frame rows (:data:`FRAME_COLUMNS`)."""
    return {name: _method_score(mine) for name, mine in _by_method(rows).items()}


def score_pairs(rows: Iterable[dict[str, Any]]) -> tuple[PairScore, ...]:
    """Every two methods of the per-frame rows, on the frames both scored (module docstring)."""

    def se(r: dict[str, Any]) -> float:
        return r["light_error_x_px"] ** 2 + r["light_error_y_px"] ** 2

    by = {m: {r["stem"]: r for r in mine if not r["failed"]} for m, mine in _by_method(rows).items()}
    out = []
    for a, b in itertools.combinations(by, 2):
        stems = [s for s in by[a] if s in by[b]]
        if not stems:
            out.append(PairScore(a, b, 0, math.nan, (math.nan, math.nan), math.nan, False))
            continue
        p = paired_comparison([se(by[a][s]) for s in stems], [se(by[b][s]) for s in stems])
        out.append(PairScore(a, b, p.n, p.mean_difference, (p.lo, p.hi), p.p_value, p.significant))
    return tuple(out)


def _plan_frames(ds: Dataset) -> int | None:
    """The frames of the set's plan (a suite's whole plan where the set holds its first N)."""
    suite = ds.suite or {}
    if "plan_frames" in suite:
        return int(suite["plan_frames"])
    try:
        return int(json.loads((ds.root / "plan.json").read_text(encoding="utf-8"))["frames"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def scorecard(
    ds: Dataset, rows: Sequence[dict[str, Any]], label: str | None = None, flat_field: str | None = None
) -> Scorecard:
    """The scorecard of per-frame rows (:func:`frame_row`) of one or more methods on ``ds``; ``label``:
    the dataset's name in it (default its folder); ``flat_field``: the master flat the methods saw
    (:attr:`Scorecard.flat_field`)."""
    label = str(ds.root) if label is None else label
    rows = tuple(rows)
    return Scorecard(
        label, ds.suite, len(ds), _plan_frames(ds), score_rows(rows), score_pairs(rows), rows, flat_field
    )


def solved_errors(ds: Dataset, i: int, xy: tuple[float, float] | None) -> tuple[float, float] | None:
    """The exact solver's α, γ errors (arcsec) of centroid ``xy`` at frame ``i``'s bench and
    readings; ``None`` for no centroid, a non-finite one, one off the CCD or a changed frame."""
    if xy is None or not all(math.isfinite(v) for v in xy) or not ds.intact(i):
        return None
    inst = ds.frame_instrument(i)
    if not inst.camera.in_frame(xy):
        return None
    sol = solve_spot(inst, xy, gimbal=gimbal_of_truth(ds.truth(i))).solutions["exact"]
    return sol.alpha_error_arcsec, sol.gamma_error_arcsec


def _phase(v: float) -> float:
    return v - round(v) if math.isfinite(v) else math.nan


def frame_row(
    ds: Dataset,
    i: int,
    method: str,
    xy: tuple[float, float] | None,
    sigma_xy: tuple[float, float],
    bounds: FrameBounds,
    errors: tuple[float, float] | None,
    flags: str = "",
    times_s: tuple[float, float] = (math.nan, math.nan),
) -> dict[str, Any]:
    """One frame's row (:data:`FRAME_COLUMNS`): the centroid ``xy`` (``None``: none) and its σ per
    axis against frame ``i``'s two truths, its α, γ errors (``errors``: :func:`solved_errors`;
    ``None``: the frame failed), what bounds it (``bounds``: :func:`frame_bounds`), the pipeline's
    ``flags`` (comma-separated) and ``times_s``, the method's and the pipeline's seconds (NaN: not
    run here); a failure's ``reason`` is one of :data:`REASONS`."""
    t = ds.truth(i)
    reason = ""
    if errors is None:
        if not ds.intact(i):
            reason = "hash_mismatch"
        elif xy is None:
            reason = "no_result"
        elif not all(math.isfinite(v) for v in xy):
            reason = "not_a_number"
        else:
            reason = "not_solved"
    sx, sy = ds.spot_px(i)
    lx, ly = ds.light_px(i)
    x, y = xy if xy is not None else (math.nan, math.nan)
    ea, eg = errors if errors is not None else (math.nan, math.nan)
    g = bounds.gauss
    return {
        "method": method, "stem": t["stem"], "spot_x_px": sx, "spot_y_px": sy, "light_x_px": lx,
        "light_y_px": ly, "x_px": x, "y_px": y, "sigma_x_px": sigma_xy[0], "sigma_y_px": sigma_xy[1],
        "error_x_px": x - sx, "error_y_px": y - sy, "light_error_x_px": x - lx, "light_error_y_px": y - ly,
        "alpha_error_arcsec": ea, "gamma_error_arcsec": eg, "failed": errors is None, "flags": flags,
        "phase_x_px": _phase(sx), "phase_y_px": _phase(sy), "light_phase_x_px": _phase(lx),
        "light_phase_y_px": _phase(ly), "signal_e": g.signal_e, "crb_x_px": bounds.crb_x_px,
        "crb_y_px": bounds.crb_y_px, "crb_gauss_x_px": g.crb_x_px, "crb_gauss_y_px": g.crb_y_px,
        "method_time_s": times_s[0], "pipeline_time_s": times_s[1], "reason": reason,
    }  # fmt: skip


def read_results(path: str | Path) -> dict[str, tuple[float, float, float]]:
    """``stem → (x_px, y_px, sigma_px)`` of a results CSV (module docstring); one-line errors.

    A UTF-8 BOM and spaces after the commas are accepted; a value missing or not a number (a
    line that holds only a stem) is NaN, that frame's failure (``not_a_number``)."""
    p = Path(path)
    try:
        with open(p, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f, skipinitialspace=True)
            reader.fieldnames = [c.strip() for c in (reader.fieldnames or ())]
            cols = set(reader.fieldnames)
            if not {"stem", "x_px", "y_px"} <= cols:
                raise ValueError(
                    f"{p}: a results file needs the columns stem, x_px, y_px; it has {sorted(cols)}"
                )
            out = {}
            for n, row in enumerate(reader, start=2):
                try:
                    vals = tuple(float(row.get(c) or "nan") for c in ("x_px", "y_px", "sigma_px"))
                except ValueError:
                    vals = (math.nan, math.nan, math.nan)  # not a number: that frame's failure
                stem = (row.get("stem") or "").strip()
                if stem in out:
                    raise ValueError(f"{p}, line {n}: the frame {stem!r} appears twice")
                out[stem] = vals
    except OSError as e:
        raise ValueError(f"cannot read results file '{p}': {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise ValueError(f"results file '{p}' is not UTF-8 text") from None
    return out


#: What :func:`score_results` scores: a results CSV, a mapping stem → (x_px, y_px[, sigma_px]),
#: or a centroid method (a name, a ``fn(frame, hint)``, a :class:`~avubench.pipeline.plugins.Plugin`).
Results = str | Path | Mapping[str, Sequence[float]] | Callable[..., Any] | Plugin


def _is_method(results: Any) -> bool:
    if isinstance(results, (Plugin,)) or (callable(results) and not isinstance(results, (str, Path))):
        return True
    if isinstance(results, str):  # a method's name unless it names a file or a CSV
        p = Path(results)
        return not (p.suffix.lower() == ".csv" or p.is_file())
    return False


def centroid_rows(
    ds: Dataset,
    centroids: Mapping[str, Sequence[float]],
    name: str,
    where: str = "results",
    label: str | None = None,
    bounds: Sequence[FrameBounds] | None = None,
) -> list[dict[str, Any]]:
    """The per-frame rows (:func:`frame_row`) of ``centroids`` (stem → (x_px, y_px[, sigma_px]))
    under method name ``name``; a stem not in the set is a :class:`ValueError` that names ``where``.
    ``bounds``: each frame's :func:`frame_bounds` (computed when not given)."""
    label = str(ds.root) if label is None else label
    got = {k: tuple(float(x) for x in v) for k, v in centroids.items()}
    bad = [k for k, v in got.items() if len(v) not in (2, 3)]
    if bad:
        raise ValueError(f"{where}: {bad[0]!r} has {len(got[bad[0]])} values; give (x_px, y_px[, sigma_px])")
    stems = {ds.truth(i)["stem"] for i in range(len(ds))}
    unknown = sorted(set(got) - stems)
    if unknown:
        raise ValueError(f"{where}: frames not in {label}: {', '.join(unknown[:5])}")
    bounds = [frame_bounds(ds, i) for i in range(len(ds))] if bounds is None else bounds
    rows = []
    for i in range(len(ds)):
        v = got.get(ds.truth(i)["stem"])
        xy, sigma = ((v[0], v[1]), (v[2] if len(v) == 3 else math.nan)) if v else (None, math.nan)
        rows.append(frame_row(ds, i, name, xy, (sigma, sigma), bounds[i], solved_errors(ds, i, xy)))
    return rows


def score_centroids(
    ds: Dataset,
    centroids: Mapping[str, Sequence[float]],
    name: str,
    where: str = "results",
    label: str | None = None,
) -> Scorecard:
    """Score ``centroids`` (stem → (x_px, y_px[, sigma_px])) against ``ds``'s truths (module
    docstring), under method name ``name`` (:func:`centroid_rows`). ``label``: the dataset's name
    in the scorecard (default its folder)."""
    return scorecard(ds, centroid_rows(ds, centroids, name, where, label), label)


def _rows_of(ds: Dataset, results: Results, name: str | None, label: str, bounds: list[FrameBounds]) -> list:
    """The per-frame rows of one thing :func:`score_results` scores."""
    if _is_method(results):
        from avubench.bench.studies.centroid_eval import dataset_rows, evaluate_dataset
        from avubench.bench.studies.methods import method_of

        method: Any = results
        if isinstance(results, str):
            method = method_of(results)
        elif not isinstance(results, Plugin):
            method = Plugin(name or getattr(results, "__name__", "method"), results)
        if name is not None and isinstance(method, Plugin) and method.name != name:
            method = Plugin(name, method.fn)
        rows = dataset_rows(ds, evaluate_dataset(ds, [method]), bounds)
        return [r | {"method": name} for r in rows] if name is not None else rows
    if isinstance(results, Mapping):
        return centroid_rows(ds, results, name or "results", label=label, bounds=bounds)
    path = Path(results)  # type: ignore[arg-type]
    return centroid_rows(ds, read_results(path), name or path.stem, str(results), label, bounds)


def score_results(
    dataset: str | Path | Dataset,
    results: Results | list[Results] | tuple[Results, ...],
    name: str | None = None,
) -> Scorecard:
    """Score ``results`` against the truths of ``dataset`` (a folder, or a loaded
    :class:`~avubench.bench.studies.dataset_reader.Dataset`); nothing is written
    (:meth:`Scorecard.save` writes :data:`SCORE_FILES`).

    ``results``: a results CSV (module docstring; named by its stem), a mapping stem →
    (x_px, y_px[, sigma_px]) (named ``"results"``), or a centroid method, run on every DN frame
    (a built-in name, ``MODULE:FUNCTION``, ``exec:COMMAND``, a ``fn(frame, hint)`` or a plug-in;
    named by its name, with its time per frame); or a list of them, scored side by side with
    their pairs (names must differ). ``name`` renames a single one in the scorecard.
    """
    ds = dataset if isinstance(dataset, Dataset) else load_dataset(dataset)
    ds.check_dn()  # no DN frames: nothing any results could have been measured on
    label = str(ds.root) if isinstance(dataset, Dataset) else str(dataset)
    many = list(results) if isinstance(results, (list, tuple)) else [results]
    if len(many) > 1 and name is not None:
        raise ValueError("name renames one results; give each of several its own (a file's stem)")
    bounds = [frame_bounds(ds, i) for i in range(len(ds))]
    rows: list[dict[str, Any]] = []
    for r in many:
        mine = _rows_of(ds, r, name, label, bounds)
        if mine and any(row["method"] == mine[0]["method"] for row in rows):
            raise ValueError(f"two results are named {mine[0]['method']!r}; rename one")
        rows += mine
    return scorecard(ds, rows, label)
