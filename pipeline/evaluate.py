"""Centroid evaluation: bias (the S-curve) and RMS of every method beside the Cramér–Rao bound.

Spots are pixel-integrated Gaussians (:mod:`pipeline.psf`) on the bench's background and read
noise (dark current × exposure, ``sensor.read_noise_e``), swept over sub-pixel phase (along
x, from a pixel centre to a pixel edge), signal level (photo-electrons in the spot) and spot
width σ. At each point: the noise-free bias, and the bias and RMS over ``trials`` noisy
frames (Poisson shot noise of spot and background, Gaussian read noise, seeded), against
the bound (:func:`pipeline.crb.crb`). Positions in pixels.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.centroids import METHODS, Cutout, centroid
from pipeline.crb import crb
from pipeline.psf import gaussian_pixels

__all__ = [
    "COLUMNS",
    "DATASET_COLUMNS",
    "evaluate",
    "evaluate_dataset",
    "plot_evaluation",
    "summarise_dataset",
    "summarise_sweep",
    "write_csv",
]

COLUMNS = (
    "method", "sigma_px", "signal_e", "phase_px", "trials", "noise_free_bias_px",
    "bias_px", "rms_px", "crb_px", "rms_over_crb",
)  # fmt: skip


def evaluate(
    sigmas: Iterable[float],
    signals: Iterable[float],
    phases: Iterable[float],
    background_e: float,
    read_noise_e: float,
    trials: int = 50,
    methods: Iterable[str] = tuple(METHODS),
    seed: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """One row per (method, σ, signal, phase): see the module docstring and :data:`COLUMNS`."""
    methods = list(methods)
    grid = list(itertools.product(sigmas, signals, phases))
    rows = []
    for i, (sigma, N, phase) in enumerate(grid):
        h = math.ceil(4 * sigma) + 3
        g = np.arange(-h, h + 1, dtype=float)
        x, y = np.meshgrid(g, g)
        mu = gaussian_pixels(x, y, phase, 0.0, sigma, N, background_e)
        noise = math.sqrt(background_e + read_noise_e**2)
        bound = crb(sigma, N, background_e, read_noise_e, x0=phase)[0]
        rng = np.random.default_rng([seed, i])
        noisy = [rng.poisson(mu) + rng.normal(0.0, read_noise_e, mu.shape) for _ in range(trials)]
        for m in methods:
            clean = centroid(Cutout(mu, -h, -h, background_e, noise), m).x - phase
            err = np.array([centroid(Cutout(d, -h, -h, background_e, noise), m).x - phase for d in noisy])
            rms = float(np.sqrt(np.mean(err**2))) if trials else math.nan
            rows.append(
                {
                    "method": m, "sigma_px": sigma, "signal_e": N, "phase_px": phase, "trials": trials,
                    "noise_free_bias_px": float(clean), "bias_px": float(err.mean()) if trials else math.nan,
                    "rms_px": rms, "crb_px": bound, "rms_over_crb": rms / bound,
                }
            )  # fmt: skip
        if progress is not None:
            progress(i + 1, len(grid))
    return rows


#: Columns of :func:`evaluate_dataset`'s rows.
DATASET_COLUMNS = (
    "method", "index", "stem", "truth_x_px", "truth_y_px", "x_px", "y_px", "sigma_x_px", "sigma_y_px",
    "error_x_px", "error_y_px", "flags", "alpha_error_arcsec", "gamma_error_arcsec",
)  # fmt: skip


def evaluate_dataset(
    ds: Any, methods: Iterable[str] = tuple(METHODS), progress: Callable[[int, int], None] | None = None
) -> list[dict[str, Any]]:
    """Every method on every DN frame of a loaded set (:mod:`pipeline.dataset`), against its truth.

    One row per (method, frame): the centroid and its σ, its error against the analytic spot,
    the flags, and the exact solver's α, γ errors at the frame's gimbal readings.
    """
    from pipeline.measure import gimbal_of_truth, measure

    methods = list(methods)
    rows = []
    for i in range(len(ds)):
        t = ds.truth(i)
        bench = ds.bench.with_overrides(json.loads(t.get("overrides", "[]")))
        dn = ds.image(i, "dn")
        expected = (t["spot_x_px"], t["spot_y_px"])
        for m in methods:
            r = measure(dn, bench, m, expected, gimbal_of_truth(t))
            c = r.centroid
            sol = (r.solution or {}).get("solutions", {}).get("exact", {})
            rows.append(
                {
                    "method": m, "index": t["index"], "stem": t["stem"], "truth_x_px": expected[0],
                    "truth_y_px": expected[1], "x_px": c.x if c else math.nan, "y_px": c.y if c else math.nan,
                    "sigma_x_px": c.sigma_x if c else math.nan, "sigma_y_px": c.sigma_y if c else math.nan,
                    "error_x_px": (c.x - expected[0]) if c else math.nan,
                    "error_y_px": (c.y - expected[1]) if c else math.nan, "flags": ",".join(r.flags),
                    "alpha_error_arcsec": sol.get("alpha_error_arcsec", math.nan),
                    "gamma_error_arcsec": sol.get("gamma_error_arcsec", math.nan),
                }
            )  # fmt: skip
        if progress is not None:
            progress(i + 1, len(ds))
    return rows


def write_csv(rows: list[dict[str, Any]], path: str | Path, columns: tuple[str, ...] = COLUMNS) -> None:
    """The rows as CSV, columns ``columns`` (written atomically)."""
    from bench.tables_io import write_rows_csv

    write_rows_csv(rows, path, columns)


def plot_evaluation(rows: list[dict[str, Any]], out_dir: str | Path) -> list[Path]:
    """Two PNG plots: the noise-free S-curve per method and σ, and RMS/CRB against signal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    methods = list(dict.fromkeys(r["method"] for r in rows))
    sigmas = sorted({r["sigma_px"] for r in rows})
    signals = sorted({r["signal_e"] for r in rows})
    paths = []
    fig, axes = plt.subplots(1, len(sigmas), figsize=(4.2 * len(sigmas), 3.6), squeeze=False)
    for ax, s in zip(axes[0], sigmas, strict=True):
        for m in methods:
            mine = [
                r for r in rows if r["method"] == m and r["sigma_px"] == s and r["signal_e"] == signals[-1]
            ]
            pts = sorted((r["phase_px"], r["noise_free_bias_px"]) for r in mine)
            ax.plot(*zip(*pts, strict=True), marker="o", ms=3, label=m)
        ax.set_title(f"noise-free bias, σ = {s:g} px")
        ax.set_xlabel("sub-pixel phase, px")
        ax.set_ylabel("bias, px")
        ax.axhline(0.0, color="grey", lw=0.5)
    axes[0][0].legend(fontsize=8)
    paths.append(_save(fig, out / "centroid_s_curve.png"))
    fig, axes = plt.subplots(1, len(sigmas), figsize=(4.2 * len(sigmas), 3.6), squeeze=False)
    for ax, s in zip(axes[0], sigmas, strict=True):
        for m in methods:
            pts = [(N, np.mean([r["rms_over_crb"] for r in rows if r["method"] == m and r["sigma_px"] == s
                                and r["signal_e"] == N])) for N in signals]  # fmt: skip
            ax.plot(*zip(*pts, strict=True), marker="o", ms=3, label=m)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set_title(f"RMS / Cramér–Rao bound, σ = {s:g} px")
        ax.set_xlabel("signal, e⁻")
    axes[0][0].legend(fontsize=8)
    paths.append(_save(fig, out / "centroid_rms_over_crb.png"))
    return paths


def _save(fig: Any, path: Path) -> Path:
    """Write a matplotlib figure as PNG, atomically, and close it."""
    import matplotlib.pyplot as plt

    from bench.files import atomic_path

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def summarise_sweep(rows: list[dict[str, Any]], methods: Iterable[str]) -> dict[str, dict[str, float]]:
    """Per method: the largest noise-free bias and the median RMS/bound of :func:`evaluate`'s rows."""
    out = {}
    for m in methods:
        mine = [r for r in rows if r["method"] == m]
        out[m] = {
            "max_abs_noise_free_bias_px": max(abs(r["noise_free_bias_px"]) for r in mine),
            "median_rms_over_crb": float(np.median([r["rms_over_crb"] for r in mine])),
        }
    return out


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
