"""The frame's background: a robust level and noise, from the frame itself.

The level is the median of the frame, the noise its median absolute deviation scaled to a
Gaussian σ (×1.4826), both after clipping pixels beyond 5σ three times, so a spot, its ghosts,
hot pixels and smear barely move them. :func:`column_offsets` gives each column's own level
above it: the frame-transfer smear (and any column-wise bias), which a column median measures
because a spot covers only a few of its rows. Units are those of the image (DN or counts).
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
