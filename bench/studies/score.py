"""Scoring centroids against a dataset's truth: ``avubench score`` and the scorecard schema.

``avubench score DATASET RESULTS.csv`` reads an outside algorithm's results: a CSV with the
columns ``stem, x_px, y_px`` and optionally ``sigma_px`` (pixel positions, METHOD.md §7), one row
per frame of the dataset (by its ``stem``). A frame of the set missing from the file, or a
non-finite value, is a failure. Each frame's centroid is carried through the exact solver at
that frame's bench and gimbal readings, so the score says what the algorithm costs in α and γ.

The scorecard (``score.json``, also written by ``centroid-eval --dataset``) holds
``{"dataset": …, "methods": {NAME: {...}}}``; NAME is the method's name or the results file's
stem; for each method: ``frames``, ``failures``, ``bias_x_px``, ``bias_y_px`` (mean error), ``rms_px``
(radial), ``alpha_rms_arcsec``, ``gamma_rms_arcsec`` (RMS of the exact solver's errors) and
``time_per_frame_s`` (``null`` for a results file: it was not run here). Errors are centroid minus
the analytic spot of the frame's truth record.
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
from avubench.bench.output.records import Record
from avubench.bench.output.table import Table
from avubench.bench.output.tables_io import write_rows_csv
from avubench.bench.studies.dataset_reader import Dataset, load_dataset
from avubench.pipeline.measure import gimbal_of_truth
from avubench.pipeline.solve import solve_spot

__all__ = ["FRAME_COLUMNS", "MethodScore", "Scorecard", "read_results", "score_results", "score_rows"]

#: Columns of the per-frame CSV of a score.
FRAME_COLUMNS = (
    "method", "stem", "truth_x_px", "truth_y_px", "x_px", "y_px", "sigma_px", "error_x_px", "error_y_px",
    "alpha_error_arcsec", "gamma_error_arcsec", "failed",
)  # fmt: skip


@dataclass(frozen=True)
class MethodScore(Record):
    """One method's score over a dataset's frames (module docstring); px and arcsec."""

    frames: int
    failures: int
    bias_x_px: float
    bias_y_px: float
    rms_px: float
    alpha_rms_arcsec: float
    gamma_rms_arcsec: float
    time_per_frame_s: float | None = None


@dataclass(frozen=True)
class Scorecard(Record):
    """The scores of one or more methods on one dataset, and the per-frame rows (in their CSV)."""

    JSON_SKIP = ("rows",)

    dataset: str
    methods: dict[str, MethodScore]
    rows: tuple[dict[str, Any], ...] = ()

    def table(self) -> Table:
        """The methods side by side: frames, failures, bias and RMS (px), α and γ RMS (arcsec)."""
        return Table.of(
            f"centroids scored against the truth of {self.dataset}",
            ("method", "frames", "failures", "bias x px", "bias y px", "RMS px", "α RMS ″", "γ RMS ″"),
            [(name, s.frames, s.failures, s.bias_x_px, s.bias_y_px, s.rms_px, s.alpha_rms_arcsec,
              s.gamma_rms_arcsec) for name, s in self.methods.items()],
        )  # fmt: skip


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
        out[name] = MethodScore(
            frames=len(mine),
            failures=len(mine) - len(ok),
            bias_x_px=float(np.mean(ex)) if ok else math.nan,
            bias_y_px=float(np.mean(ey)) if ok else math.nan,
            rms_px=rms([math.hypot(a, b) for a, b in zip(ex, ey, strict=True)]),
            alpha_rms_arcsec=rms([r["alpha_error_arcsec"] for r in ok]),
            gamma_rms_arcsec=rms([r["gamma_error_arcsec"] for r in ok]),
            time_per_frame_s=seconds[name] / len(mine) if seconds and name in seconds else None,
        )
    return out


def frame_row(
    ds: Dataset, i: int, method: str, xy: tuple[float, float] | None, sigma: float
) -> dict[str, Any]:
    """One frame's row: the centroid ``xy`` (``None``: failed) against frame ``i``'s truth, and α, γ."""
    t = ds.truth(i)
    tx, ty = t["spot_x_px"], t["spot_y_px"]
    failed = xy is None or not all(math.isfinite(v) for v in xy)
    ea = eg = math.nan
    if not failed:
        inst = ds.frame_bench(i).instrument()
        try:
            sol = solve_spot(inst, xy, gimbal=gimbal_of_truth(t)).solutions["exact"]  # type: ignore[arg-type]
            ea, eg = sol.alpha_error_arcsec, sol.gamma_error_arcsec
        except ValueError:  # a centroid off the CCD
            failed = True
    x, y = xy if xy is not None else (math.nan, math.nan)
    return {
        "method": method, "stem": t["stem"], "truth_x_px": tx, "truth_y_px": ty, "x_px": x, "y_px": y,
        "sigma_px": sigma, "error_x_px": x - tx, "error_y_px": y - ty, "alpha_error_arcsec": ea,
        "gamma_error_arcsec": eg, "failed": failed,
    }  # fmt: skip


def read_results(path: str | Path) -> dict[str, tuple[float, float, float]]:
    """``stem → (x_px, y_px, sigma_px)`` of a results CSV (module docstring); one-line errors."""
    p = Path(path)
    try:
        with open(p, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            cols = set(reader.fieldnames or ())
            if not {"stem", "x_px", "y_px"} <= cols:
                raise ValueError(
                    f"{p}: a results file needs the columns stem, x_px, y_px; it has {sorted(cols)}"
                )
            out = {}
            for n, row in enumerate(reader, start=2):
                try:
                    vals = (float(row["x_px"]), float(row["y_px"]), float(row.get("sigma_px") or "nan"))
                except ValueError:
                    vals = (math.nan, math.nan, math.nan)  # not a number: that frame's failure
                if row["stem"] in out:
                    raise ValueError(f"{p}, line {n}: the frame {row['stem']!r} appears twice")
                out[row["stem"]] = vals
    except OSError as e:
        raise ValueError(f"cannot read results file '{p}': {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise ValueError(f"results file '{p}' is not UTF-8 text") from None
    return out


def score_results(dataset: str | Path, results: str | Path, out_dir: str | Path | None = None) -> Scorecard:
    """Score the results file ``results`` against ``dataset`` (module docstring); with ``out_dir``,
    write ``score.json`` and ``score_frames.csv`` there."""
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
        rows.append(frame_row(ds, i, name, (v[0], v[1]) if v else None, v[2] if v else math.nan))
    card = Scorecard(str(dataset), score_rows(rows), tuple(rows))
    if out_dir is not None:
        out = ensure_dir(out_dir)
        write_rows_csv(rows, out / "score_frames.csv", FRAME_COLUMNS)
        write_json(out / "score.json", card.to_json())
    return card
