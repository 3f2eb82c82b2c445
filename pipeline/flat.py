"""Flat-fielding: the spot's signal divided by each pixel's relative gain (the master flat).

A CCD's pixels differ in their response to the same light (photo-response non-uniformity, PRNU:
about 1 % on the default sensor). A pixel ``(x, y)`` whose gain is ``g(x, y)`` (dimensionless,
about 1) reads ``level + g·s`` for a signal ``s`` on a background ``level`` (counts); the fixed
pattern ``g`` is the same in every frame of the sensor, so it moves a centroid by the same amount
in every draw of a frame: a bias, not noise. The master flat is ``g`` over the frame,
``flat[row, col]`` (METHOD.md §7: column ``x``, row ``y``), as a stand measures it with a uniform
lamp, or as the simulator knows it (:func:`avubench.scenes.detector.master_flat`).

:func:`flat_fielded` takes a block of counts (background level in it) back to ``level + s``:
``level + (block − level)/g``. Only the spot's cutout is corrected, after detection; the
background, the dark signal and the noise are not divided (a 1 % gain moves them by 1 % of
themselves, far below the noise).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["check_flat", "flat_fielded"]


def check_flat(flat: NDArray[np.floating], shape: tuple[int, ...]) -> NDArray[np.float64]:
    """``flat`` as float64 if it is a master flat for a frame of ``shape``: the same shape, every
    gain finite and positive; otherwise a one-line :class:`ValueError`."""
    f = np.asarray(flat, dtype=np.float64)
    if f.shape != tuple(shape):
        size = tuple(shape)[::-1]
        raise ValueError(f"the master flat is {f.shape[::-1]} px (width, height), the frame {size}")
    if not np.all(np.isfinite(f)) or not np.all(f > 0.0):
        raise ValueError("the master flat has a gain that is not a positive finite number")
    return f


def flat_fielded(
    block: NDArray[np.float64], level: float, flat: NDArray[np.float64], y0: int, x0: int
) -> NDArray[np.float64]:
    """``level + (block − level)/flat``, the flat's rows ``y0 …`` and columns ``x0 …`` under
    ``block`` (counts; ``level``: the background, counts)."""
    h, w = block.shape
    return level + (block - level) / flat[y0 : y0 + h, x0 : x0 + w]
