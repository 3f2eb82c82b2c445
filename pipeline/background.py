"""The frame's background: a robust level and noise, from the frame itself.

The level is the median of the frame, the noise its median absolute deviation scaled to a
Gaussian σ (×1.4826), both after clipping pixels beyond 5σ three times, so a spot, its ghosts,
hot pixels and smear barely move them. Frames larger than 2¹⁸ pixels give them from a regular
subsample of 2¹⁸ pixels, as robust and faster. A ``uint8``/``uint16`` frame is read in DN: its
median and MAD come from the histogram of its DN values, exactly the figures of its float64
counts. Each column's own level above the frame's (the frame-transfer smear) is
:meth:`avubench.pipeline.frame.Frame.column_offsets`. Units are counts (the image's own, or
photo-electrons through a :class:`~avubench.pipeline.frame.DnScale`).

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

from avubench.pipeline.frame import DnScale, integer_dn

__all__ = ["Background", "estimate_background"]


@dataclass(frozen=True)
class Background:
    """Background ``level`` and pixel noise ``sigma``, in counts."""

    level: float
    sigma: float


def estimate_background(
    img: NDArray, clip: float = 5.0, rounds: int = 3, scale: DnScale | None = None
) -> Background:
    """Sigma-clipped median and MAD of ``img`` (finite pixels only), in counts.

    A ``uint8``/``uint16`` frame is read in DN through ``scale`` (default: its values are the
    counts); a float frame is taken as counts, ``scale`` unused.
    """
    a = np.asarray(img)
    if integer_dn(a):
        return _dn_background(_subsample(a.ravel()), scale or DnScale(), clip, rounds)
    v = np.asarray(a, dtype=np.float64).ravel()
    return _float_background(_subsample(v[np.isfinite(v)]), clip, rounds)


def _subsample(v: NDArray) -> NDArray:
    """Every ``(n // 2¹⁸ + 1)``-th pixel of more than 2¹⁸."""
    return v[:: v.size // (1 << 18) + 1] if v.size > 1 << 18 else v


def _float_background(v: NDArray[np.float64], clip: float, rounds: int) -> Background:
    """Sigma-clipped median and MAD of the counts ``v`` (the module docstring)."""
    if v.size == 0:
        return Background(0.0, 0.0)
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


def _dn_background(dn: NDArray[np.unsignedinteger], scale: DnScale, clip: float, rounds: int) -> Background:
    """:func:`_float_background` of ``scale.counts(dn)`` from the DN values' histogram: the same floats."""
    hist = np.bincount(dn)
    values = np.flatnonzero(hist)
    if values.size == 0:
        return Background(0.0, 0.0)
    n = hist[values]
    counts = scale.counts(values)  # ascending, as the gain is positive
    level, sigma = _weighted_median(counts, n), 0.0
    for _ in range(rounds):
        dev = np.abs(counts - level)
        order = np.argsort(dev, kind="stable")
        sigma = 1.4826 * _weighted_median(dev[order], n[order])
        if sigma == 0.0:  # a frame clipped at its level: the kept pixels themselves, in their order
            kept = np.zeros(hist.size, dtype=bool)
            kept[values] = True
            sigma = _clipped_sigma(scale.counts(dn[kept[dn]]) - level, clip)
            break
        keep = dev <= clip * sigma
        counts, n, values = counts[keep], n[keep], values[keep]
        level = _weighted_median(counts, n)
    return Background(level, sigma)


def _weighted_median(ascending: NDArray[np.float64], n: NDArray[np.intp]) -> float:
    """``np.median`` of ``n[i]`` copies of each ``ascending[i]``: the middle one, or the middle two's mean."""
    ends = np.cumsum(n)
    total = int(ends[-1])
    hi = float(ascending[np.searchsorted(ends, total // 2, side="right")])
    if total % 2:
        return hi
    lo = float(ascending[np.searchsorted(ends, total // 2 - 1, side="right")])
    return (lo + hi) / 2.0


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
