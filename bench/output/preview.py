"""PNG previews of a frame: the ROI magnified, or the spot as a zoomed crop with a scale bar.

A person looks at these, so they are stretched (square root of the irradiance over its peak)
and marked: a green cross at the analytic main spot, magenta and blue ones at the ghosts.
:func:`preview_image` magnifies a render's ROI (``avubench render``'s preview);
:func:`spot_crop_png` is the spot the campaign and replay reports show: a crop about the analytic
spot just large enough for its light (:func:`crop_window`), the analytic spot's cross and the
measured centroid marked, the CCD's pixel columns and rows on the axes, and a scale bar in px and
arcsec (``arcsec_per_px``: the pixel pitch over the focal length,
:attr:`avubench.optics.camera.Camera.pixel_angle_rad`). Pixel positions are (column, row) with
integer positions at pixel centres (METHOD.md §7), images ``img[row, col]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["crop_window", "preview_image", "spot_crop_png", "spot_previews"]

_COLOURS = {"main": (80, 220, 80), "ghost": (220, 80, 220), "ghost2": (220, 160, 60)}  # BGR
#: How :func:`spot_crop_png` marks each named position: its legend label, colour, marker and size
#: (pt; the measured centroid's x smaller than the analytic spot's cross, so both show where they meet).
_MARKS = {
    "main": ("analytic spot", "#50dc50", "+", 22),
    "ghost": ("ghost (analytic)", "#dc50dc", "+", 22),
    "ghost2": ("second ghost (analytic)", "#3ca0dc", "+", 22),
    "measured": ("measured centroid", "#ff4040", "x", 8),
}
#: Light above this share of the spot's peak is the spot's (:func:`crop_window`).
_LIGHT_SHARE = 0.05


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


def crop_window(
    image: NDArray[np.floating], centre_px: tuple[float, float], min_half_px: int = 6, max_half_px: int = 32
) -> tuple[int, int, int, int]:
    """The square window ``(x0, y0, x1, y1)`` (columns ``x0 … x1 − 1``, rows ``y0 … y1 − 1``, within
    the image) about ``centre_px`` (column, row) that holds the spot's light: the connected pixels
    above :data:`_LIGHT_SHARE` of the peak near the centre (the median of the window taken as
    background), with as much again around it; its half-width between ``min_half_px`` and
    ``max_half_px`` (a dark frame: the least)."""
    from scipy import ndimage

    h, w = image.shape
    cx, cy = round(float(centre_px[0])), round(float(centre_px[1]))
    x0, y0 = max(0, cx - max_half_px), max(0, cy - max_half_px)
    win = np.asarray(image[y0 : cy + max_half_px + 1, x0 : cx + max_half_px + 1], dtype=np.float64)
    half = min_half_px
    if win.size and np.isfinite(win).all():
        light = win - float(np.median(win))
        ny, nx = max(0, cy - y0 - 3), max(0, cx - x0 - 3)
        near = light[ny : max(0, cy - y0 + 4), nx : max(0, cx - x0 + 4)]
        if near.size and near.max() > 0:
            py, px = np.unravel_index(int(np.argmax(near)), near.shape)
            labels, _ = ndimage.label(light > _LIGHT_SHARE * near.max())
            ys, xs = np.nonzero(labels == labels[ny + py, nx + px])
            reach = int(max(np.abs(xs + x0 - cx).max(), np.abs(ys + y0 - cy).max()))
            half = int(np.clip(2 * reach + 2, min_half_px, max_half_px))
    return max(0, cx - half), max(0, cy - half), min(w, cx + half + 1), min(h, cy + half + 1)


def spot_crop_png(
    image: NDArray[np.floating],
    spots: dict[str, tuple[float, float]],
    arcsec_per_px: float,
    title: str,
    window: tuple[int, int, int, int] | None = None,
) -> bytes:
    """``image`` (``img[row, col]``, any unit; its zero the background) about ``spots["main"]`` as a
    PNG: the ``window`` ``(x0, y0, x1, y1)`` (default :func:`crop_window` of ``image``), stretched
    by the square root, the CCD's columns and rows on its axes (px), each of ``spots`` inside it
    marked (:data:`_MARKS`: ``main``, the analytic spot, a cross; ``measured``, the centroid, an
    x), a scale bar of a round count of px with its length in arcsec (``arcsec_per_px``), and
    ``title`` above."""
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    from avubench.bench.output.report import figure_png, pyplot

    x0, y0, x1, y1 = window if window is not None else crop_window(image, spots["main"])
    crop = np.asarray(image[y0:y1, x0:x1], dtype=np.float64)
    finite = crop[np.isfinite(crop)]
    peak = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    grey = np.sqrt(np.clip(np.nan_to_num(crop) / peak, 0.0, 1.0))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(3.6, 3.8))
    ax.imshow(grey, cmap="gray", vmin=0.0, vmax=1.0, interpolation="nearest",
              extent=(x0 - 0.5, x1 - 0.5, y1 - 0.5, y0 - 0.5))  # fmt: skip
    for name, (x, y) in spots.items():
        label, colour, marker, size = _MARKS.get(name, (name, "#5050ff", "+", 22))
        if np.isfinite(x) and np.isfinite(y) and x0 - 0.5 <= x <= x1 - 0.5 and y0 - 0.5 <= y <= y1 - 0.5:
            ax.plot([x], [y], marker, color=colour, ms=size, mew=1.5, label=label, ls="none")
    ax.set_xlim(x0 - 0.5, x1 - 0.5)
    ax.set_ylim(y1 - 0.5, y0 - 0.5)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=5, integer=True))  # whole pixels: their centres
    ax.set_xlabel("CCD column, px")
    ax.set_ylabel("CCD row, px")
    bar = next(n for n in (1, 2, 5, 10, 20, 50) if n >= (x1 - x0) / 5)
    ax.add_artist(AnchoredSizeBar(ax.transData, bar, f"{bar} px = {bar * arcsec_per_px:.4g}″", "lower left",
                                  color="white", frameon=False, size_vertical=0.15, pad=0.4))  # fmt: skip
    ax.legend(fontsize=7, loc="upper right", framealpha=0.6)
    ax.set_title(title, fontsize=9)
    return figure_png(fig)


def spot_previews(
    irradiance: NDArray[np.floating],
    dn: NDArray[np.integer],
    spots: dict[str, tuple[float, float]],
    arcsec_per_px: float,
    what: str = "first frame",
) -> list[tuple[str, bytes]]:
    """The spot of one frame, (title, PNG bytes) pairs (:func:`spot_crop_png`): its rendered
    ``irradiance`` (W m⁻²) and its ``dn`` frame (the median taken off as the bias), both
    ``img[row, col]``, cropped alike about ``spots["main"]`` (the window that holds the rendered
    spot's light), ``spots`` (px, METHOD.md §7) marked, a scale bar at ``arcsec_per_px``."""
    level = np.asarray(dn, dtype=np.float64)
    level = level - float(np.median(level))
    window = crop_window(np.asarray(irradiance, dtype=np.float64), spots["main"])
    return [
        (f"{title} ({what})", spot_crop_png(img, spots, arcsec_per_px, title, window))
        for title, img in (("rendered irradiance", irradiance), ("DN frame, as the detector reads it", level))
    ]
