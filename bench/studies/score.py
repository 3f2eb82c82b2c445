"""Scoring centroids against a dataset's truth: ``avubench score`` and the scorecard schema.

``avubench score DATASET RESULTS.csv`` reads an outside algorithm's results: a CSV with the
columns ``stem, x_px, y_px`` and optionally ``sigma_px`` (pixel positions, METHOD.md §7), one row
per frame of the dataset (by its ``stem``). A frame of the set missing from the file, or a
non-finite value, is a failure. Each frame's centroid is carried through the exact solver at
that frame's bench and gimbal readings, so the score says what the algorithm costs in α and γ.

The scorecard (``score.json``, also written by ``centroid-eval --dataset``) holds
``{"dataset": …, "suite": …, "methods": {NAME: {...}}}``; NAME is the method's name or the results
file's stem; ``suite`` is the benchmark suite's name and version (``null`` for a set not made with
``--suite``); for each method: ``frames``, ``failures``, ``bias_x_px``, ``bias_y_px`` (mean error),
``rms_px`` (radial), ``crb_rms_px`` (the Cramér–Rao bound on the same frames, radial),
``efficiency`` (``rms_px / crb_rms_px``: 1 is the best any unbiased algorithm can do),
``alpha_rms_arcsec``, ``gamma_rms_arcsec`` (RMS of the exact solver's errors) and
``time_per_frame_s`` (``null`` for a results file: it was not run here). Errors are centroid minus
the analytic spot of the frame's truth record. Beside it: ``score_frames.csv`` (a row per method
and frame), ``score_s_curve.png`` (bias against the spot's sub-pixel phase),
``score_error_vs_signal.png`` and ``score.html``, the methods side by side.

The bound of a frame (:func:`frame_bound`) is that of the pixel-integrated Gaussian
(:func:`avubench.pipeline.crb.crb`, position, flux, width and background all unknown) with the
frame's own noise-free spot: its photo-electrons (from the irradiance the frame was rendered
with), its RMS width (second moments within ±8 px, less the pixel's 1/12 px²), its sub-pixel
phase, and the sensor's dark background, read noise and rounding (``gain²/12``). It is a
Gaussian-equivalent bound: the default spot is near-Gaussian (its equivalent width between 0.55
and 0.75 px, ``tests/bench/test_score.py``), a flat-topped defocused one carries somewhat more
information than its equivalent Gaussian, so an efficiency slightly under 1 is possible there.
A sensor with its shot noise off has no bound here (NaN).

:func:`light_bound` is the bound of the frame's true noise-free shape instead (issue 24): the
frame rendered again with the CCD's pixels split 4 × 4 (the same seed and readings, the samples
per pixel divided by 16), its photo-electrons (charge diffusion applied, the fixed patterns left
out), and :func:`avubench.pipeline.crb.image_bound` over ±8 px about the spot: the position, the
flux and the background unknown, the sensor's shot, dark, read and rounding noise.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.output.records import Record
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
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
    "FRAME_COLUMNS", "REASONS", "SCORE_FILES", "FrameBound", "MethodScore", "Scorecard", "frame_bound",
    "frame_row", "light_bound", "read_results", "score_centroids", "score_results", "score_rows",
    "solved_errors",
]  # fmt: skip

#: Columns of the per-frame CSV of a score.
FRAME_COLUMNS = (
    "method", "stem", "truth_x_px", "truth_y_px", "x_px", "y_px", "sigma_px", "error_x_px", "error_y_px",
    "alpha_error_arcsec", "gamma_error_arcsec", "failed", "phase_x_px", "phase_y_px", "signal_e",
    "crb_x_px", "crb_y_px", "reason",
)  # fmt: skip
#: Why a frame of a score failed (``reason``; empty for a frame scored).
REASONS = {
    "no_result": "the results file has no row for the frame",
    "not_a_number": "the row's x_px, y_px are missing or not finite numbers",
    "hash_mismatch": "the frame's files differ from the manifest's SHA-256",
    "not_solved": "no centroid, or one off the CCD: the solver had nothing to solve",
}

#: The files a scorecard writes into its folder.
SCORE_FILES = (
    "score.json", "score_frames.csv", "score_s_curve.png", "score_error_vs_signal.png", "score.html"
)  # fmt: skip


@dataclass(frozen=True)
class MethodScore(Record):
    """One method's score over a dataset's frames (module docstring); px and arcsec."""

    frames: int
    failures: int
    bias_x_px: float
    bias_y_px: float
    rms_px: float
    crb_rms_px: float
    efficiency: float
    alpha_rms_arcsec: float
    gamma_rms_arcsec: float
    time_per_frame_s: float | None = None


@dataclass(frozen=True)
class Scorecard(Result):
    """The scores of one or more methods on one dataset, and the per-frame rows (in their CSV);
    ``save(dir)`` writes :data:`SCORE_FILES`."""

    JSON_SKIP = ("rows",)

    dataset: str
    suite: dict[str, Any] | None
    methods: dict[str, MethodScore]
    rows: tuple[dict[str, Any], ...] = ()

    def table(self) -> Table:
        """The methods side by side: frames, failures, bias, RMS and its bound (px), efficiency, α and
        γ RMS (arcsec), time per frame (s)."""
        suite = f" (suite {self.suite['name']} v{self.suite['version']})" if self.suite else ""
        return Table.of(
            f"centroids scored against the truth of {self.dataset}{suite}",
            ("method", "frames", "failures", "bias x px", "bias y px", "RMS px", "CRB px", "RMS/CRB",
             "α RMS ″", "γ RMS ″", "s/frame"),
            [(name, s.frames, s.failures, s.bias_x_px, s.bias_y_px, s.rms_px, s.crb_rms_px, s.efficiency,
              s.alpha_rms_arcsec, s.gamma_rms_arcsec, s.time_per_frame_s)
             for name, s in self.methods.items()],
        )  # fmt: skip

    def tables(self) -> list[Table]:
        """:meth:`table`."""
        return [self.table()]

    def files(self) -> dict[str, Any]:
        """:data:`SCORE_FILES`: the per-frame CSV, the two plots, ``score.json`` and ``score.html``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.plots import plot_score
        from avubench.bench.output.report import scorecard_html
        from avubench.bench.output.tables_io import csv_text

        rows = list(self.rows)
        plots = plot_score(rows)
        return {
            "score_frames.csv": csv_text(rows, FRAME_COLUMNS),
            **dict(plots),
            "score.json": json_text(self.to_json()) + "\n",
            "score.html": scorecard_html(self.table(), plots, self.dataset, self.suite),
        }


@dataclass(frozen=True)
class FrameBound:
    """What bounds any centroid on one frame (module docstring): its signal (e⁻), its spot's
    Gaussian-equivalent RMS width and the Cramér–Rao bounds in x and y (px)."""

    signal_e: float
    width_px: float
    crb_x_px: float
    crb_y_px: float


def frame_bound(ds: Dataset, i: int, half_px: int = 8) -> FrameBound:
    """The Cramér–Rao bound of frame ``i`` of ``ds`` (module docstring); NaN for a changed frame."""
    if not ds.intact(i):
        return FrameBound(math.nan, math.nan, math.nan, math.nan)
    t = ds.truth(i)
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


def score_rows(
    rows: Iterable[dict[str, Any]], seconds: dict[str, float] | None = None
) -> dict[str, MethodScore]:
    """Per method, the score of its per-frame rows (:data:`FRAME_COLUMNS`); ``seconds``: its time spent."""
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["method"], []).append(r)

    def rms(v: list[float]) -> float:
        return float(np.sqrt(np.mean(np.square(v)))) if v else math.nan

    out = {}
    for name, mine in by.items():
        ok = [r for r in mine if not r["failed"]]
        ex, ey = [r["error_x_px"] for r in ok], [r["error_y_px"] for r in ok]
        error = rms([math.hypot(a, b) for a, b in zip(ex, ey, strict=True)])
        bound = rms([math.hypot(r["crb_x_px"], r["crb_y_px"]) for r in ok])
        out[name] = MethodScore(
            frames=len(mine),
            failures=len(mine) - len(ok),
            bias_x_px=float(np.mean(ex)) if ok else math.nan,
            bias_y_px=float(np.mean(ey)) if ok else math.nan,
            rms_px=error,
            crb_rms_px=bound,
            efficiency=error / bound if bound > 0 else math.nan,
            alpha_rms_arcsec=rms([r["alpha_error_arcsec"] for r in ok]),
            gamma_rms_arcsec=rms([r["gamma_error_arcsec"] for r in ok]),
            time_per_frame_s=seconds[name] / len(mine) if seconds and name in seconds else None,
        )
    return out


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


def frame_row(
    ds: Dataset,
    i: int,
    method: str,
    xy: tuple[float, float] | None,
    sigma: float,
    bound: FrameBound,
    errors: tuple[float, float] | None,
) -> dict[str, Any]:
    """One frame's row: the centroid ``xy`` (``None``: none) against frame ``i``'s truth, its α, γ
    errors (``errors``: :func:`solved_errors`; ``None``: the frame failed), and what bounds it
    (``bound``: :func:`frame_bound`); a failure's ``reason`` is one of :data:`REASONS`."""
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
    tx, ty = t["spot_x_px"], t["spot_y_px"]
    x, y = xy if xy is not None else (math.nan, math.nan)
    ea, eg = errors if errors is not None else (math.nan, math.nan)
    return {
        "method": method, "stem": t["stem"], "truth_x_px": tx, "truth_y_px": ty, "x_px": x, "y_px": y,
        "sigma_px": sigma, "error_x_px": x - tx, "error_y_px": y - ty, "alpha_error_arcsec": ea,
        "gamma_error_arcsec": eg, "failed": errors is None,
        "phase_x_px": tx - round(tx), "phase_y_px": ty - round(ty),
        "signal_e": bound.signal_e, "crb_x_px": bound.crb_x_px, "crb_y_px": bound.crb_y_px,
        "reason": reason,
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


def score_centroids(
    ds: Dataset,
    centroids: Mapping[str, Sequence[float]],
    name: str,
    where: str = "results",
    label: str | None = None,
) -> Scorecard:
    """Score ``centroids`` (stem → (x_px, y_px[, sigma_px])) against ``ds``'s truth (module
    docstring), under method name ``name``; a stem not in the set is a :class:`ValueError` that
    names ``where``. ``label``: the dataset's name in the scorecard (default its folder)."""
    label = str(ds.root) if label is None else label
    got = {k: tuple(float(x) for x in v) for k, v in centroids.items()}
    bad = [k for k, v in got.items() if len(v) not in (2, 3)]
    if bad:
        raise ValueError(f"{where}: {bad[0]!r} has {len(got[bad[0]])} values; give (x_px, y_px[, sigma_px])")
    stems = {ds.truth(i)["stem"] for i in range(len(ds))}
    unknown = sorted(set(got) - stems)
    if unknown:
        raise ValueError(f"{where}: frames not in {label}: {', '.join(unknown[:5])}")
    rows = []
    for i in range(len(ds)):
        v = got.get(ds.truth(i)["stem"])
        xy, sigma = ((v[0], v[1]), (v[2] if len(v) == 3 else math.nan)) if v else (None, math.nan)
        rows.append(frame_row(ds, i, name, xy, sigma, frame_bound(ds, i), solved_errors(ds, i, xy)))
    return Scorecard(label, ds.suite, score_rows(rows), tuple(rows))


def score_results(dataset: str | Path | Dataset, results: Results, name: str | None = None) -> Scorecard:
    """Score ``results`` against the truth of ``dataset`` (a folder, or a loaded
    :class:`~avubench.bench.studies.dataset_reader.Dataset`); nothing is written
    (:meth:`Scorecard.save` writes :data:`SCORE_FILES`).

    ``results``: a results CSV (module docstring; named by its stem), a mapping stem →
    (x_px, y_px[, sigma_px]) (named ``"results"``), or a centroid method, run on every DN frame
    (a built-in name, ``MODULE:FUNCTION``, ``exec:COMMAND``, a ``fn(frame, hint)`` or a plug-in;
    named by its name, with its time per frame). ``name`` renames it in the scorecard.
    """
    ds = dataset if isinstance(dataset, Dataset) else load_dataset(dataset)
    label = str(ds.root) if isinstance(dataset, Dataset) else str(dataset)
    if _is_method(results):
        from avubench.bench.studies.centroid_eval import dataset_scorecard, evaluate_dataset
        from avubench.bench.studies.methods import method_of

        method: Any = results
        if isinstance(results, str):
            method = method_of(results)
        elif not isinstance(results, Plugin):
            method = Plugin(name or getattr(results, "__name__", "method"), results)
        if name is not None and isinstance(method, Plugin) and method.name != name:
            method = Plugin(name, method.fn)
        seconds: dict[str, float] = {}
        rows = evaluate_dataset(ds, [method], seconds=seconds)
        card = dataset_scorecard(ds, rows, 1, seconds, label)
        if name is not None and isinstance(method, str) and method != name:
            rows_ = tuple(r | {"method": name} for r in card.rows)
            card = Scorecard(card.dataset, card.suite, score_rows(rows_, {name: seconds[method]}), rows_)
        return card
    if isinstance(results, Mapping):
        return score_centroids(ds, results, name or "results", label=label)
    path = Path(results)  # type: ignore[arg-type]
    return score_centroids(ds, read_results(path), name or path.stem, str(results), label)
