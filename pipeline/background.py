"""The frame's background: a robust level and noise, from the frame itself.

The level is the median of the frame, the noise its median absolute deviation scaled to a
Gaussian σ (×1.4826), both after clipping pixels beyond 5σ three times, so a spot, its ghosts,
hot pixels and smear barely move them. :func:`column_offsets` gives each column's own level
above it: the frame-transfer smear (and any column-wise bias), which a column median measures
because a spot covers only a few of its rows. Units are those of the image (DN or counts).

A frame clipped at zero (a detector without a bias offset) has more than half its pixels at the
level, and a MAD of 0; then, if at least a fifth of the pixels lie above the level, the noise is
read from those alone: a zero-mean Gaussian clipped at its mean keeps ``E[max(x, 0)²] = σ²/2``
(sigma-clipped too). A noiseless frame, whose only pixels above the level are the spot's,
keeps σ = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Background", "column_offsets", "estimate_background"]


@dataclass(frozen=True)
class Background:
    """Background ``level`` and pixel noise ``sigma``, in the image's units."""

    level: float
    sigma: float


def estimate_background(img: NDArray[np.floating], clip: float = 5.0, rounds: int = 3) -> Background:
    """Sigma-clipped median and MAD of ``img`` (finite pixels only)."""
    v = np.asarray(img, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return Background(0.0, 0.0)
    if v.size > 1 << 18:  # a regular subsample of 2¹⁸ pixels is as robust, and faster
        v = v[:: v.size // (1 << 18) + 1]
    level, sigma = float(np.median(v)), 0.0
    for _ in range(rounds):
        sigma = 1.4826 * float(np.median(np.abs(v - level)))
        if sigma == 0.0:
            sigma = _clipped_sigma(v - level, clip)
            break
        keep = np.abs(v - level) <= clip * sigma
        v = v[keep]
        level = float(np.median(v))
    return Background(level, sigma)


def column_offsets(img: NDArray[np.floating], bg: Background) -> NDArray[np.float64]:
    """Each column's median minus the frame's level: the smear of a frame-transfer CCD.

    Tall frames use every ``H // 256``-th row: 256 rows of a column give its median as well.
    """
    a = np.asarray(img, dtype=np.float64)
    step = max(1, a.shape[0] // 256)
    return np.median(a[::step], axis=0) - bg.level


def _clipped_sigma(d: NDArray[np.float64], clip: float, rounds: int = 3) -> float:
    """σ of a zero-mean Gaussian clipped at 0, from deviations ``d`` from its level (module docstring)."""
    pos = np.maximum(d, 0.0)
    if np.count_nonzero(pos) < 0.2 * pos.size:
        return 0.0
    sigma = float(np.sqrt(2.0 * np.mean(pos**2)))
    for _ in range(rounds):
        keep = pos <= clip * sigma
        sigma = float(np.sqrt(2.0 * np.mean(pos[keep] ** 2)))
    return sigma
