"""PNG previews of a rendered frame: the ROI magnified, with the analytic spots marked.

A person looks at these, so they are stretched (square root of the irradiance over its peak)
and marked: a green cross at the analytic main spot, magenta and blue ones at the ghosts.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["preview_image", "spot_previews"]

_COLOURS = {"main": (80, 220, 80), "ghost": (220, 80, 220), "ghost2": (220, 160, 60)}  # BGR


def preview_image(
    irradiance: NDArray[np.floating],
    roi: tuple[int, int, int, int],
    spots: dict[str, tuple[float, float]],
    size_px: int = 512,
) -> NDArray[np.uint8]:
    """A BGR uint8 image of ``irradiance[roi]`` magnified to about ``size_px``, spots marked.

    ``roi = (x0, y0, width, height)``; spots are pixel positions (column, row), METHOD.md §7.
    """
    import cv2

    x0, y0, w, h = roi
    crop = np.asarray(irradiance[y0 : y0 + h, x0 : x0 + w], dtype=np.float64)
    peak = float(crop.max()) if crop.size and crop.max() > 0 else 1.0
    grey = np.sqrt(np.clip(crop / peak, 0.0, 1.0))
    zoom = max(1, size_px // max(w, h))
    big = np.kron((grey * 255).round().astype(np.uint8), np.ones((zoom, zoom), dtype=np.uint8))
    out = cv2.cvtColor(big, cv2.COLOR_GRAY2BGR)
    arm = max(4, zoom)
    for name, (x, y) in spots.items():
        # Pixel centre (integer position) ↦ middle of its magnified block.
        cx, cy = round((x - x0 + 0.5) * zoom), round((y - y0 + 0.5) * zoom)
        colour = _COLOURS.get(name, (80, 80, 255))
        cv2.line(out, (cx - arm, cy), (cx + arm, cy), colour, 1)
        cv2.line(out, (cx, cy - arm), (cx, cy + arm), colour, 1)
    return out


def spot_previews(
    irradiance: NDArray[np.floating],
    dn: NDArray[np.integer],
    roi: tuple[int, int, int, int],
    spots: dict[str, tuple[float, float]],
    what: str = "first frame",
) -> list[tuple[str, bytes]]:
    """PNG previews of one frame, (title, PNG bytes) pairs: its rendered ``irradiance`` (W m⁻²)
    and its ``dn`` frame (the median taken off as the bias), both ``img[row, col]``, each the
    ``roi = (x0, y0, width, height)`` magnified with ``spots`` (px, METHOD.md §7) marked."""
    import cv2

    level = np.asarray(dn, dtype=np.float64)
    level = level - float(np.median(level))
    out = []
    for title, img in (("rendered irradiance", irradiance), ("DN frame, as the detector reads it", level)):
        ok, buf = cv2.imencode(".png", preview_image(img, roi, spots))
        if ok:
            out.append((f"{title} ({what}; green cross: analytic spot)", buf.tobytes()))
    return out
