"""Finding the autocollimation spot: candidates by threshold, then the right one among them.

Candidates are the connected components (OpenCV, 8-connected, 16-bit labels where they fit) of
the pixels above ``background + k·σ`` (a DN frame is thresholded in DN, column by column); each
candidate's flux and centre come from its block in counts. The autocollimation spot is chosen
among them by its expected position and flux: hot pixels (a component of one or two pixels
holding nearly all of its signal in one) are set aside, then ghosts and stray light are the
candidates well below the brightest's flux; of the rest the one nearest the expected position
wins (the brightest when none is expected). Positions are pixel positions (METHOD.md §7:
column, row).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.pipeline.background import Background
from avubench.pipeline.frame import Frame

__all__ = ["Candidate", "choose_spot", "find_candidates"]


@dataclass(frozen=True)
class Candidate:
    """A connected component above threshold: bounding box, size, flux over background, peak."""

    x0: int
    y0: int
    width: int
    height: int
    area: int
    flux: float
    peak: float
    x: float
    y: float

    @property
    def hot_pixel_like(self) -> bool:
        """One or two pixels, nearly all of the signal in one: a hot pixel, not an optical spot."""
        return self.area <= 2 and self.peak >= 0.8 * self.flux


def find_candidates(img: NDArray | Frame, bg: Background, k: float = 5.0) -> list[Candidate]:
    """Connected components of the pixels above ``level + k·σ``, brightest first.

    ``img``: a :class:`~avubench.pipeline.frame.Frame` (a DN frame thresholded in DN, its
    candidates' blocks read in counts less their columns' smear), or an array of counts.
    """
    import cv2

    frame = img if isinstance(img, Frame) else Frame(img)
    thr = bg.level + k * max(bg.sigma, 1e-12)
    mask = frame.mask_above(thr)
    # 16-bit labels are several times faster; they hold every component while the pixels above
    # threshold (an upper bound of the components) fit in them.
    ltype = cv2.CV_16U if cv2.countNonZero(mask) < 65535 else cv2.CV_32S
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8, ltype=ltype)
    out = []
    for i in range(1, n):
        x0, y0, w, h, area = (int(v) for v in stats[i])
        block = frame.block(y0, y0 + h, x0, x0 + w)
        sel = labels[y0 : y0 + h, x0 : x0 + w] == i
        sig = np.where(sel, block - bg.level, 0.0)
        flux = float(sig.sum())
        rows, cols = np.mgrid[0:h, 0:w]
        cx = float((sig * cols).sum() / flux) + x0 if flux > 0 else x0 + w / 2
        cy = float((sig * rows).sum() / flux) + y0 if flux > 0 else y0 + h / 2
        out.append(Candidate(x0, y0, w, h, area, flux, float(sig.max()), cx, cy))
    out.sort(key=lambda c: -c.flux)
    return out


def choose_spot(
    candidates: list[Candidate],
    expected_px: tuple[float, float] | None = None,
    min_flux_ratio: float = 0.25,
) -> tuple[Candidate | None, list[str]]:
    """The autocollimation spot among ``candidates``, and why others were set aside.

    Candidates below ``min_flux_ratio`` of the brightest non-hot one are ghosts or stray light;
    among the rest, the nearest to ``expected_px`` is taken.
    """
    notes = []
    optical = [c for c in candidates if not c.hot_pixel_like]
    if len(optical) < len(candidates):
        notes.append(f"hot_pixels_rejected:{len(candidates) - len(optical)}")
    if not optical:
        return None, notes
    top = max(c.flux for c in optical)
    bright = [c for c in optical if c.flux >= min_flux_ratio * top]
    if len(bright) < len(optical):
        notes.append(f"faint_candidates_rejected:{len(optical) - len(bright)}")
    if expected_px is None:
        return bright[0], notes
    ex, ey = expected_px
    return min(bright, key=lambda c: math.hypot(c.x - ex, c.y - ey)), notes
