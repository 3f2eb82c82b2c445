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
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.output.files import ensure_dir, write_json
from avubench.bench.output.plots import plot_score
from avubench.bench.output.records import Record
from avubench.bench.output.report import scorecard_report
from avubench.bench.output.table import Table
from avubench.bench.output.tables_io import write_rows_csv
from avubench.bench.studies.dataset_reader import Dataset, load_dataset
from avubench.pipeline.crb import crb
from avubench.pipeline.measure import gimbal_of_truth
from avubench.pipeline.solve import solve_spot
from avubench.scenes.detector import photo_electrons

__all__ = [
    "FRAME_COLUMNS", "REASONS", "SCORE_FILES", "FrameBound", "MethodScore", "Scorecard", "frame_bound",
    "frame_row", "read_results", "score_results", "score_rows", "solved_errors", "write_scorecard",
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
class Scorecard(Record):
    """The scores of one or more methods on one dataset, and the per-frame rows (in their CSV)."""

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


def write_scorecard(card: Scorecard, out_dir: str | Path) -> tuple[str, ...]:
    """Write :data:`SCORE_FILES` for ``card`` into ``out_dir``; their names."""
    out = ensure_dir(out_dir)
    rows = list(card.rows)
    write_rows_csv(rows, out / "score_frames.csv", FRAME_COLUMNS)
    plots = plot_score(rows, out)
    write_json(out / "score.json", card.to_json())
    scorecard_report(out / "score.html", card.table(), plots, card.dataset, card.suite)
    return SCORE_FILES


def score_results(dataset: str | Path, results: str | Path, out_dir: str | Path | None = None) -> Scorecard:
    """Score the results file ``results`` against ``dataset`` (module docstring); with ``out_dir``,
    write :data:`SCORE_FILES` there."""
    ds = load_dataset(dataset)
    got = read_results(results)
    name = Path(results).stem
    stems = {ds.truth(i)["stem"] for i in range(len(ds))}
    unknown = sorted(set(got) - stems)
    if unknown:
        raise ValueError(f"{results}: frames not in {dataset}: {', '.join(unknown[:5])}")
    rows = []
    for i in range(len(ds)):
        v = got.get(ds.truth(i)["stem"])
        xy, sigma = ((v[0], v[1]), v[2]) if v else (None, math.nan)
        rows.append(frame_row(ds, i, name, xy, sigma, frame_bound(ds, i), solved_errors(ds, i, xy)))
    card = Scorecard(str(dataset), ds.suite, score_rows(rows), tuple(rows))
    if out_dir is not None:
        write_scorecard(card, out_dir)
    return card
