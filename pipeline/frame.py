"""A frame's pixels in counts, read where they are needed: an integer frame stays in DN.

A :class:`Frame` holds the image as it came (a ``uint8``/``uint16`` DN frame) or as counts (a
float frame, already converted and its non-finite pixels masked), with the DN → counts map
``counts = (dn − offset)·gain`` (:class:`DnScale`; the identity where the pixel values already
are counts). With a ``smear_level`` (the frame's background level, counts) every pixel is read
less its column's offset above that level: the column's median over every ``H // 256``-th row,
the frame-transfer smear (and any column-wise bias), which a column median measures because a
spot covers only a few of its rows.

On a DN frame nothing is converted whole: the column medians come from the sample sorted in DN
(counts keep the DN's order, the gain being positive), the threshold ``counts − offset > thr``
becomes one first DN per column, found exactly (rounding included), so one integer comparison
gives the same pixels as the float frame; only the blocks read — a candidate's, the spot's
cutout — become float64, the same floats the whole frame would have held. Integer pixels are
always finite. Blocks are ``data[row, col]`` (METHOD.md §7: column ``x``, row ``y``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["DnScale", "Frame", "integer_dn"]

_INTEGER = (np.dtype(np.uint8), np.dtype(np.uint16))


def integer_dn(a: NDArray) -> bool:
    """Whether ``a`` is a DN frame read in DN (``uint8`` or ``uint16``: histograms and OpenCV take them)."""
    return a.dtype in _INTEGER


@dataclass(frozen=True)
class DnScale:
    """DN → counts, ``counts = (dn − offset_dn)·gain`` (photo-electrons with a sensor's gain)."""

    offset_dn: float = 0.0
    gain: float = 1.0

    def counts(self, dn: NDArray | float) -> NDArray[np.float64]:
        """``dn`` (DN, any shape) in counts, float64."""
        return (np.asarray(dn, dtype=np.float64) - self.offset_dn) * self.gain

    def first_dn_above(self, thr: float, less: NDArray[np.float64], top: int) -> NDArray[np.int64]:
        """For each ``less[i]``, the smallest DN ``v`` in ``[0, top + 1]`` with ``counts(v) − less[i] > thr``.

        ``counts(v) − less`` never decreases with ``v`` (a positive gain), so ``dn ≥ v`` is exactly
        the float frame's ``counts(dn) − less > thr``, rounding included (``top + 1``: no DN is).
        """

        def above(v: NDArray[np.int64]) -> NDArray[np.bool_]:
            return (self.counts(v) - less) > thr

        v = np.clip(np.floor((thr + less) / self.gain + self.offset_dn), 0, top).astype(np.int64)
        while (down := (v > 0) & above(v - 1)).any():
            v -= down
        while (up := (v <= top) & ~above(np.minimum(v, top))).any():
            v += up
        return v


class Frame:
    """A frame ``data[row, col]``: DN (``uint8``/``uint16``) read through ``scale``, or float64 counts.

    ``smear_level``: the background level (counts) above which each column's offset is taken
    off every pixel read and before thresholding; ``None`` reads the pixels as they are.
    """

    def __init__(self, data: NDArray, scale: DnScale | None = None, smear_level: float | None = None) -> None:
        a = np.asarray(data)
        self.integer = integer_dn(a)
        self.data = a if self.integer else np.asarray(a, dtype=np.float64)
        self.scale = scale if scale is not None and self.integer else DnScale()
        self.shape: tuple[int, int] = self.data.shape
        self.offsets = np.zeros(self.shape[1]) if smear_level is None else self._column_offsets(smear_level)

    def _column_offsets(self, level: float) -> NDArray[np.float64]:
        """Each column's median over every ``H // 256``-th row less ``level``, counts (as ``np.median``).

        The sample is sorted in DN, each column's middle one or two DN turned into counts: the
        counts keep the DN's order.
        """
        sample = np.sort(np.ascontiguousarray(self.data[:: max(1, self.shape[0] // 256)].T), axis=1)
        n = sample.shape[1]
        hi = self.scale.counts(sample[:, n // 2])
        median = hi if n % 2 else (self.scale.counts(sample[:, n // 2 - 1]) + hi) / 2.0
        return median - level

    def mask_above(self, thr: float) -> NDArray[np.uint8]:
        """``1`` where the pixel's counts less its column's offset exceed ``thr``, else ``0``."""
        if not self.integer:
            return ((self.data - self.offsets[None, :]) > thr).astype(np.uint8)
        top = int(np.iinfo(self.data.dtype).max)
        first = self.scale.first_dn_above(thr, self.offsets, top)
        mask = (self.data >= first.clip(0, top).astype(self.data.dtype)[None, :]).view(np.uint8)
        if (first > top).any():
            mask[:, first > top] = 0
        return mask

    def max_counts(self) -> float:
        """The largest pixel less its column's offset, counts."""
        return float(np.max(self.scale.counts(self.data.max(axis=0)) - self.offsets))

    def block(self, y0: int, y1: int, x0: int, x1: int) -> NDArray[np.float64]:
        """Rows ``y0 … y1 − 1``, columns ``x0 … x1 − 1`` in counts, less their columns' offsets."""
        return self.scale.counts(self.data[y0:y1, x0:x1]) - self.offsets[None, x0:x1]
