"""Centroid evaluation: bias (the S-curve) and RMS of every method beside the Cramér–Rao bound.

Spots are pixel-integrated Gaussians (:mod:`pipeline.psf`) on the bench's background and read
noise (dark current × exposure, ``sensor.read_noise_e``), swept over sub-pixel phase (along
x, from a pixel centre to a pixel edge), signal level (photo-electrons in the spot) and spot
width σ. At each point: the noise-free bias, and the bias and RMS over ``trials`` noisy
frames (Poisson shot noise of spot and background, Gaussian read noise, seeded), against
the bound (:func:`pipeline.crb.crb`). Positions in pixels. The rows are returned; writing them
(CSV, plots) is the bench's job (:mod:`avubench.bench.studies.centroid_eval`).

A method is a built-in name or a :class:`~avubench.pipeline.plugins.Plugin`. A plug-in is handed
each synthetic frame whole (electrons, background included: DN at a gain of 1 e⁻/DN and no
offset) and the hint of its centre pixel, ``(h, h)`` in the frame's own pixel positions; a
plug-in's failure on a frame is a NaN there, which makes that point's bias and RMS NaN.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from avubench.pipeline.centroids import METHODS, Cutout, centroid
from avubench.pipeline.crb import crb
from avubench.pipeline.plugins import Plugin
from avubench.pipeline.psf import gaussian_pixels

__all__ = ["COLUMNS", "evaluate", "summarise_sweep"]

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
    methods: Iterable[str | Plugin] = tuple(METHODS),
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
            name = m.name if isinstance(m, Plugin) else m
            clean = _x(m, Cutout(mu, -h, -h, background_e, noise)) - phase
            err = np.array([_x(m, Cutout(d, -h, -h, background_e, noise)) - phase for d in noisy])
            rms = float(np.sqrt(np.mean(err**2))) if trials else math.nan
            rows.append(
                {
                    "method": name, "sigma_px": sigma, "signal_e": N, "phase_px": phase, "trials": trials,
                    "noise_free_bias_px": float(clean), "bias_px": float(err.mean()) if trials else math.nan,
                    "rms_px": rms, "crb_px": bound, "rms_over_crb": rms / bound,
                }
            )  # fmt: skip
        if progress is not None:
            progress(i + 1, len(grid))
    return rows


def _x(method: str | Plugin, c: Cutout) -> float:
    """The x position (px, the window's own frame: its centre pixel at 0) that ``method`` gives on
    the synthetic window ``c``; a plug-in is handed the whole window and its centre pixel."""
    if isinstance(method, Plugin):
        h = -c.x0
        return method.measure(c.data, (float(h), float(h)))[0].x - h
    return centroid(c, method).x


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
