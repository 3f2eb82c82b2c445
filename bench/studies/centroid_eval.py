"""Centroid evaluation on a dataset: every method on every DN frame, against the frame's truth.

The synthetic sweep (bias and RMS beside the Cramér–Rao bound) is
:func:`avubench.pipeline.evaluate.evaluate`; this module runs the pipeline on the frames of a
dataset written by ``avubench dataset`` (:mod:`avubench.bench.studies.dataset_reader`), each at
its own bench (the dataset's, with the frame's overrides) and gimbal readings. Positions in
pixels, α and γ errors in arcsec.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from avubench.bench.studies.dataset_reader import Dataset, load_dataset
from avubench.pipeline.centroids import METHODS
from avubench.pipeline.measure import gimbal_of_truth, measure

__all__ = ["DATASET_COLUMNS", "evaluate_dataset", "load_dataset", "summarise_dataset"]


#: Columns of :func:`evaluate_dataset`'s rows.
DATASET_COLUMNS = (
    "method", "index", "stem", "truth_x_px", "truth_y_px", "x_px", "y_px", "sigma_x_px", "sigma_y_px",
    "error_x_px", "error_y_px", "flags", "alpha_error_arcsec", "gamma_error_arcsec",
)  # fmt: skip


def evaluate_dataset(
    ds: Dataset, methods: Iterable[str] = tuple(METHODS), progress: Callable[[int, int], None] | None = None
) -> list[dict[str, Any]]:
    """Every method on every DN frame of a loaded set (:func:`load_dataset`), against its truth.

    One row per (method, frame): the centroid and its σ, its error against the analytic spot,
    the flags, and the exact solver's α, γ errors at the frame's gimbal readings.
    """
    methods = list(methods)
    rows = []
    for i in range(len(ds)):
        t = ds.truth(i)
        inst = ds.bench.with_overrides(json.loads(t.get("overrides", "[]"))).instrument()
        dn = ds.image(i, "dn")
        expected = (t["spot_x_px"], t["spot_y_px"])
        for m in methods:
            r = measure(dn, inst, m, expected, gimbal_of_truth(t))
            c = r.centroid
            sol = r.solution.solutions.get("exact") if r.solution else None
            rows.append(
                {
                    "method": m, "index": t["index"], "stem": t["stem"], "truth_x_px": expected[0],
                    "truth_y_px": expected[1], "x_px": c.x if c else math.nan, "y_px": c.y if c else math.nan,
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
