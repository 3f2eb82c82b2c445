"""``avubench centroid-eval``: the synthetic sweep, or every method on a dataset's frames.

The synthetic sweep (bias and RMS beside the Cramér–Rao bound) is
:func:`avubench.pipeline.evaluate.evaluate`; :func:`run_sweep_evaluation` runs it on the bench's
noise and writes its files. :func:`run_dataset_evaluation` runs the pipeline on the frames of a
dataset written by ``avubench dataset`` (:mod:`avubench.bench.studies.dataset_reader`), each at
its own bench (the dataset's, with the frame's overrides) and gimbal readings. Positions in
pixels, α and γ errors in arcsec.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress, counter, report
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.studies.dataset_reader import Dataset, load_dataset
from avubench.bench.studies.methods import method_name, method_of
from avubench.bench.studies.score import SCORE_FILES, Scorecard, frame_bound, frame_row, score_rows
from avubench.pipeline.centroids import METHODS
from avubench.pipeline.evaluate import COLUMNS, evaluate, summarise_sweep
from avubench.pipeline.measure import gimbal_of_truth, known_spot, measure
from avubench.pipeline.plugins import Plugin

__all__ = [
    "DATASET_COLUMNS",
    "DatasetEvaluation",
    "SweepEvaluation",
    "dataset_scorecard",
    "evaluate_dataset",
    "load_dataset",
    "run_dataset_evaluation",
    "run_sweep_evaluation",
    "summarise_dataset",
]


#: Columns of :func:`evaluate_dataset`'s rows.
DATASET_COLUMNS = (
    "method", "index", "stem", "truth_x_px", "truth_y_px", "x_px", "y_px", "sigma_x_px", "sigma_y_px",
    "error_x_px", "error_y_px", "flags", "alpha_error_arcsec", "gamma_error_arcsec",
)  # fmt: skip


def _unmeasured(method: str, t: dict[str, Any], expected: tuple[float, float], flag: str) -> dict[str, Any]:
    """A row of :func:`evaluate_dataset` for a frame not measured (``flag`` says why)."""
    nan = math.nan
    return {
        "method": method, "index": t["index"], "stem": t["stem"], "truth_x_px": expected[0],
        "truth_y_px": expected[1], "x_px": nan, "y_px": nan, "sigma_x_px": nan, "sigma_y_px": nan,
        "error_x_px": nan, "error_y_px": nan, "flags": flag, "alpha_error_arcsec": nan,
        "gamma_error_arcsec": nan,
    }  # fmt: skip


def evaluate_dataset(
    ds: Dataset,
    methods: Iterable[str | Plugin] = tuple(METHODS),
    progress: Callable[[int, int], None] | None = None,
    seconds: dict[str, float] | None = None,
) -> list[dict[str, Any]]:
    """Every method on every DN frame of a loaded set (:func:`load_dataset`), against its truth.

    One row per (method, frame): the centroid and its σ, its error against the analytic spot,
    the flags, and the exact solver's α, γ errors at the frame's gimbal readings. ``seconds``,
    if given, gathers each method's time (the whole pipeline on the frame). The spot is searched
    for where the instrument expects it (:func:`avubench.pipeline.measure.known_spot`), never at
    the truth. A frame whose files' SHA-256 differ from the manifest's (:meth:`Dataset.intact`)
    is not measured: its rows are failures flagged ``hash_mismatch``.
    """
    methods = [method_of(m) if isinstance(m, str) else m for m in methods]
    rows = []
    for i in range(len(ds)):
        t = ds.truth(i)
        expected = (t["spot_x_px"], t["spot_y_px"])
        if not ds.intact(i):  # a changed frame is not measured: a failure, flagged hash_mismatch
            rows += [_unmeasured(method_name(m), t, expected, "hash_mismatch") for m in methods]
            if progress is not None:
                progress(i + 1, len(ds))
            continue
        inst = ds.frame_instrument(i)
        dn = ds.image(i, "dn")
        gimbal = gimbal_of_truth(t)
        for m in methods:
            t0 = time.perf_counter()
            r = measure(dn, inst, m, known_spot(inst, gimbal), gimbal)
            if seconds is not None:
                seconds[method_name(m)] = seconds.get(method_name(m), 0.0) + time.perf_counter() - t0
            c = r.centroid
            sol = r.solution.solutions.get("exact") if r.solution else None
            rows.append(
                {
                    "method": method_name(m), "index": t["index"], "stem": t["stem"],
                    "truth_x_px": expected[0], "truth_y_px": expected[1],
                    "x_px": c.x if c else math.nan, "y_px": c.y if c else math.nan,
                    "sigma_x_px": c.sigma_x if c else math.nan, "sigma_y_px": c.sigma_y if c else math.nan,
                    "error_x_px": (c.x - expected[0]) if c else math.nan,
                    "error_y_px": (c.y - expected[1]) if c else math.nan, "flags": ",".join(r.flags),
                    "alpha_error_arcsec": sol.alpha_error_arcsec if sol else math.nan,
                    "gamma_error_arcsec": sol.gamma_error_arcsec if sol else math.nan,
                }
            )  # fmt: skip
        if progress is not None:
            progress(i + 1, len(ds))
    return rows


def summarise_dataset(rows: list[dict[str, Any]], methods: Iterable[str]) -> dict[str, dict[str, float]]:
    """Per method: RMS and mean error of :func:`evaluate_dataset`'s rows, in px and in α, γ (arcsec)."""

    def rms(vals: list[float]) -> float:
        v = np.array([x for x in vals if np.isfinite(x)])
        return float(np.sqrt(np.mean(v**2))) if v.size else math.nan

    out = {}
    for m in methods:
        mine = [r for r in rows if r["method"] == m]
        out[m] = {
            "rms_error_px": rms([float(np.hypot(r["error_x_px"], r["error_y_px"])) for r in mine]),
            "mean_error_x_px": float(np.nanmean([r["error_x_px"] for r in mine])),
            "mean_error_y_px": float(np.nanmean([r["error_y_px"] for r in mine])),
            "rms_alpha_error_arcsec": rms([r["alpha_error_arcsec"] for r in mine]),
            "rms_gamma_error_arcsec": rms([r["gamma_error_arcsec"] for r in mine]),
            "flagged_frames": float(sum(1 for r in mine if r["flags"])),
        }
    return out


@dataclass(frozen=True)
class DatasetEvaluation(Result):
    """Every method on a dataset's frames: the per-method summary (px and arcsec), the rows and the
    scorecard (``to_json()``: ``centroid_eval_dataset.json``, the rows being in its CSV; ``save``
    writes them and the scorecard's files)."""

    JSON_SKIP = ("rows", "scorecard")
    JSON_KEYS: ClassVar[dict[str, str]] = {"file_names": "files"}

    dataset: str
    frames: int
    file_names: tuple[str, ...]
    methods: dict[str, dict[str, float]]
    machine: str
    rows: tuple[dict[str, Any], ...] = ()
    scorecard: Scorecard | None = None

    def tables(self) -> list[Table]:
        """:meth:`table`."""
        return [self.table()]

    def files(self) -> dict[str, Any]:
        """The rows' CSV, the scorecard's :data:`SCORE_FILES` and ``centroid_eval_dataset.json``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.tables_io import csv_text

        assert self.scorecard is not None
        return {
            "centroid_eval_dataset.csv": csv_text(list(self.rows), DATASET_COLUMNS),
            **self.scorecard.files(),
            "centroid_eval_dataset.json": json_text(self.to_json()) + "\n",
        }

    def table(self) -> Table:
        """Per method: RMS and mean error, px; RMS of α, γ errors, arcsec; flagged frames."""
        cols = ("rms_error_px", "mean_error_x_px", "mean_error_y_px", "rms_alpha_error_arcsec",
                "rms_gamma_error_arcsec", "flagged_frames")  # fmt: skip
        return Table.of(
            f"centroids on the {self.frames} DN frames of {self.dataset}, against the analytic spot",
            ("method", *cols),
            [(m, *(v[c] for c in cols)) for m, v in self.methods.items()],
        )


@dataclass(frozen=True)
class SweepEvaluation(Result):
    """The synthetic sweep: its noise, trials, files and per-method summary; the rows
    (``to_json()``: ``centroid_eval.json``, the rows being in its CSV; ``save`` writes them and
    the plots)."""

    JSON_SKIP = ("rows",)
    JSON_KEYS: ClassVar[dict[str, str]] = {"file_names": "files"}

    background_e: float
    read_noise_e: float
    trials: int
    file_names: tuple[str, ...]
    methods: dict[str, dict[str, float]]
    machine: str
    rows: tuple[dict[str, Any], ...] = ()

    def tables(self) -> list[Table]:
        """:meth:`table`."""
        return [self.table()]

    def files(self) -> dict[str, Any]:
        """``centroid_eval.csv``, its two plots and ``centroid_eval.json``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.plots import plot_evaluation
        from avubench.bench.output.tables_io import csv_text

        return {
            "centroid_eval.csv": csv_text(list(self.rows), COLUMNS),
            **dict(plot_evaluation(list(self.rows))),
            "centroid_eval.json": json_text(self.to_json()) + "\n",
        }

    def table(self) -> Table:
        """Per method: the largest noise-free bias (px) and the median RMS over the bound."""
        return Table.of(
            f"centroid evaluation (background {self.background_e:g} e⁻, read noise {self.read_noise_e:g} e⁻,"
            f" {self.trials} trials)",
            ("method", "max |noise-free bias| px", "median RMS / CRB"),
            [(m, v["max_abs_noise_free_bias_px"], v["median_rms_over_crb"]) for m, v in self.methods.items()],
        )


def dataset_scorecard(
    ds: Dataset, rows: list[dict[str, Any]], n_methods: int, seconds: dict[str, float], label: str
) -> Scorecard:
    """The scorecard of :func:`evaluate_dataset`'s ``rows`` (``n_methods`` methods per frame, each
    method's time in ``seconds``); ``label``: the dataset's name in it."""
    bounds = [frame_bound(ds, i) for i in range(len(ds))]
    n = n_methods
    # Each measurement solved its centroid already (exact solver, the frame's readings): its
    # errors are the row's; no solution (no centroid, or one off the CCD) is a failed frame.
    frames = [
        frame_row(ds, k // n, r["method"], (r["x_px"], r["y_px"]) if math.isfinite(r["x_px"]) else None,
                  r["sigma_x_px"], bounds[k // n],
                  (r["alpha_error_arcsec"], r["gamma_error_arcsec"]) if math.isfinite(r["alpha_error_arcsec"])
                  else None)
        for k, r in enumerate(rows)
    ]  # fmt: skip
    return Scorecard(label, ds.suite, score_rows(frames, seconds), tuple(frames))


def run_dataset_evaluation(
    dataset: str | Path,
    methods: Iterable[str | Plugin],
    progress: Progress | None = None,
) -> DatasetEvaluation:
    """Every method on the frames of ``dataset``, with its scorecard; nothing is written
    (:meth:`DatasetEvaluation.save`: ``centroid_eval_dataset.csv``, ``.json`` and the scorecard's files)."""
    methods = [method_of(m) if isinstance(m, str) else m for m in methods]
    ds = load_dataset(dataset)
    step = counter(progress, "centroid-eval", len(ds))
    seconds: dict[str, float] = {}
    rows = evaluate_dataset(ds, methods, progress=lambda i, n: step(), seconds=seconds)
    card = dataset_scorecard(ds, rows, len(methods), seconds, str(dataset))
    names = [method_name(m) for m in methods]
    return DatasetEvaluation(
        str(dataset), len(ds), ("centroid_eval_dataset.csv", *SCORE_FILES), summarise_dataset(rows, names),
        machine_description(), tuple(rows), card,
    )  # fmt: skip


def run_sweep_evaluation(
    bench: BenchConfig,
    sigmas: Sequence[float],
    signals: Sequence[float],
    phases: int,
    trials: int,
    methods: Iterable[str | Plugin],
    progress: Progress | None = None,
) -> SweepEvaluation:
    """The synthetic sweep (:func:`avubench.pipeline.evaluate.evaluate`) on the bench's background and
    read noise; nothing is written (:meth:`SweepEvaluation.save`: ``centroid_eval.csv``, its plots
    and ``centroid_eval.json``)."""
    from avubench.bench.limits import check_count

    check_count("trials", trials)
    check_count("phases", phases)
    if min(sigmas) <= 0 or min(signals) <= 0:
        raise ValueError("the spot widths (sigmas) and signals must be positive")
    methods = [method_of(m) if isinstance(m, str) else m for m in methods]
    s, on = bench.sensor, bench.sensor_models
    background = s.dark_current_e_per_s * s.exposure_ms * 1e-3 if on.dark_current else 0.0
    read = s.read_noise_e if on.read_noise else 0.0
    grid = [0.5 * k / max(1, phases - 1) for k in range(phases)]
    rows = evaluate(sigmas, signals, grid, background, read, trials, methods,
                    progress=lambda i, n: report(progress, "centroid-eval", i, n))  # fmt: skip
    return SweepEvaluation(
        background, read, trials, ("centroid_eval.csv", "centroid_s_curve.png", "centroid_rms_over_crb.png"),
        summarise_sweep(rows, [method_name(m) for m in methods]), machine_description(), tuple(rows),
    )  # fmt: skip
