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

from avubench.bench.config import BenchConfig
from avubench.bench.output.machine import machine_description
from avubench.bench.output.progress import Progress, counter, report
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.studies.dataset_reader import Dataset, load_dataset
from avubench.bench.studies.flat import frame_flat
from avubench.bench.studies.methods import method_name, method_of
from avubench.bench.studies.score import FrameBounds, Scorecard, frame_bounds, frame_row, scorecard
from avubench.pipeline.centroids import METHODS
from avubench.pipeline.evaluate import COLUMNS, evaluate, summarise_sweep
from avubench.pipeline.measure import gimbal_of_truth, known_spot, measure
from avubench.pipeline.plugins import Plugin

__all__ = [
    "SweepEvaluation",
    "dataset_rows",
    "evaluate_dataset",
    "load_dataset",
    "run_dataset_evaluation",
    "run_sweep_evaluation",
]


def evaluate_dataset(
    ds: Dataset,
    methods: Iterable[str | Plugin] = tuple(METHODS),
    progress: Callable[[int, int], None] | None = None,
    flat_field: str | None = None,
) -> list[dict[str, Any]]:
    """Every method on every DN frame of a loaded set (:func:`load_dataset`): one measurement per
    (method, frame), as a dict of ``method``, ``index``, ``x_px``, ``y_px``, ``sigma_x_px``,
    ``sigma_y_px`` (NaN: no centroid), ``flags`` (comma-separated), the exact solver's
    ``alpha_error_arcsec``, ``gamma_error_arcsec`` at the frame's readings (NaN: not solved),
    ``method_time_s`` (the method's own call) and ``pipeline_time_s`` (decoding the frame, shared by
    the methods, and the whole pipeline on it). :func:`dataset_rows` makes them a scorecard's rows.

    The spot is searched for where the instrument expects it
    (:func:`avubench.pipeline.measure.known_spot`), never at the truth. A frame whose files' SHA-256
    differ from the manifest's (:meth:`Dataset.intact`) is not measured (flag ``hash_mismatch``).
    The DN is read from whichever DN file the set has (:meth:`Dataset.image`); a set with none is
    refused in one line (:meth:`Dataset.check_dn`). ``flat_field`` (``"none"`` or ``"sensor"``;
    default the set's bench's ``pipeline.flat_field``): with ``"sensor"`` the built-in methods see
    the spot's signal divided by the frame's sensor's master flat
    (:func:`avubench.scenes.detector.master_flat`; :mod:`avubench.pipeline.flat`).
    """
    ds.check_dn()  # a set without DN frames: one line, before any work
    methods = [method_of(m) if isinstance(m, str) else m for m in methods]
    nan = math.nan
    rows: list[dict[str, Any]] = []
    for i in range(len(ds)):
        t = ds.truth(i)
        if not ds.intact(i):  # a changed frame is not measured: a failure, flagged hash_mismatch
            rows += [
                {"method": method_name(m), "index": i, "x_px": nan, "y_px": nan, "sigma_x_px": nan,
                 "sigma_y_px": nan, "flags": "hash_mismatch", "alpha_error_arcsec": nan,
                 "gamma_error_arcsec": nan, "method_time_s": nan, "pipeline_time_s": nan}
                for m in methods
            ]  # fmt: skip
            if progress is not None:
                progress(i + 1, len(ds))
            continue
        inst = ds.frame_instrument(i)
        t0 = time.perf_counter()
        dn = ds.image(i, "dn")
        decode_s = time.perf_counter() - t0
        gimbal = gimbal_of_truth(t)
        flat = frame_flat(ds.bench, inst, dn.shape, flat_field)
        for m in methods:
            t0 = time.perf_counter()
            r = measure(dn, inst, m, known_spot(inst, gimbal), gimbal, flat=flat)
            pipeline_s = decode_s + time.perf_counter() - t0
            c = r.centroid
            sol = r.solution.solutions.get("exact") if r.solution else None
            rows.append(
                {
                    "method": method_name(m), "index": i, "x_px": c.x if c else nan,
                    "y_px": c.y if c else nan,
                    "sigma_x_px": c.sigma_x if c else nan, "sigma_y_px": c.sigma_y if c else nan,
                    "flags": ",".join(r.flags), "alpha_error_arcsec": sol.alpha_error_arcsec if sol else nan,
                    "gamma_error_arcsec": sol.gamma_error_arcsec if sol else nan, "method_time_s": r.method_s,
                    "pipeline_time_s": pipeline_s,
                }
            )  # fmt: skip
        if progress is not None:
            progress(i + 1, len(ds))
    return rows


def dataset_rows(
    ds: Dataset, measured: Iterable[dict[str, Any]], bounds: Sequence[FrameBounds] | None = None
) -> list[dict[str, Any]]:
    """The scorecard's per-frame rows (:func:`avubench.bench.studies.score.frame_row`) of
    :func:`evaluate_dataset`'s measurements; ``bounds``: each frame's
    :func:`~avubench.bench.studies.score.frame_bounds` (computed when not given)."""
    bounds = [frame_bounds(ds, i) for i in range(len(ds))] if bounds is None else bounds
    out = []
    for r in measured:
        i = r["index"]
        xy = (r["x_px"], r["y_px"]) if math.isfinite(r["x_px"]) else None
        # Each measurement solved its centroid already (exact solver, the frame's readings): its
        # errors are the row's; no solution (no centroid, or one off the CCD) is a failed frame.
        solved = math.isfinite(r["alpha_error_arcsec"])
        errors = (r["alpha_error_arcsec"], r["gamma_error_arcsec"]) if solved else None
        flags = "" if r["flags"] == "hash_mismatch" else r["flags"]  # a changed frame: its reason says so
        out.append(
            frame_row(ds, i, r["method"], xy, (r["sigma_x_px"], r["sigma_y_px"]), bounds[i], errors, flags,
                      (r["method_time_s"], r["pipeline_time_s"]))
        )  # fmt: skip
    return out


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


def run_dataset_evaluation(
    dataset: str | Path,
    methods: Iterable[str | Plugin],
    progress: Progress | None = None,
    flat_field: str | None = None,
) -> Scorecard:
    """Every method on the frames of ``dataset``: its scorecard
    (:class:`~avubench.bench.studies.score.Scorecard`, what ``avubench score`` gives a results file);
    ``flat_field`` as :func:`evaluate_dataset`; nothing is written (:meth:`Scorecard.save` writes
    its files)."""
    methods = [method_of(m) if isinstance(m, str) else m for m in methods]
    names = [method_name(m) for m in methods]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"--methods names {', '.join(twice)} twice")
    ds = load_dataset(dataset)
    step = counter(progress, "centroid-eval", len(ds))
    flat_field = ds.bench.pipeline.flat_field if flat_field is None else flat_field
    measured = evaluate_dataset(ds, methods, progress=lambda i, n: step(), flat_field=flat_field)
    return scorecard(ds, dataset_rows(ds, measured), str(dataset), flat_field=flat_field)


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
