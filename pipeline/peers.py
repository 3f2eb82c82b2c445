"""Reference centroids from the tools users know, as plug-ins: photutils and SEP.

So that a user's algorithm is seen beside them, avubench registers two of the field's own
centroids under the entry-point group ``avubench.centroiders`` (``pyproject.toml``); they need
the optional extra ``pip install 'avubench[peers]'``:

- ``photutils-2dg``: ``photutils.centroids.centroid_2dg``, a 2-D Gaussian least-squares fit, on a
  15 × 15 cutout about the detected candidate, less the median of the cutout's border;
- ``sep-windowed``: SEP's windowed position (``sep.winpos``, SExtractor's ``XWIN_IMAGE``,
  ``YWIN_IMAGE``) on the frame less SEP's own background map, the window's σ from the spot's
  half-flux radius (``2·r½/2.35``, as SExtractor sets it).

Both follow the plug-in contract (:mod:`avubench.pipeline.plugins`): ``fn(frame, hint)`` with the
frame in DN and the hint in the project's pixel convention, which is theirs too (0-based, integer
at pixel centres: METHOD.md §7). A plug-in may list the modules it needs in
``__avubench_requires__``; :func:`avubench.pipeline.plugins.resolve_method` checks them before any
frame is measured.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["photutils_2dg", "sep_windowed"]

#: Half-width of photutils' cutout, px.
HALF_PX = 7


def photutils_2dg(frame: NDArray[np.float64], hint: tuple[float, float]) -> tuple[float, float]:
    """photutils' 2-D Gaussian fit about ``hint`` (module docstring); ``(x_px, y_px)``."""
    from photutils.centroids import centroid_2dg

    cx, cy = round(hint[0]), round(hint[1])
    h, w = frame.shape
    x0, y0 = max(0, cx - HALF_PX), max(0, cy - HALF_PX)
    cut = frame[y0 : min(h, cy + HALF_PX + 1), x0 : min(w, cx + HALF_PX + 1)]
    border = np.concatenate([cut[0], cut[-1], cut[1:-1, 0], cut[1:-1, -1]])
    x, y = centroid_2dg(cut - np.median(border))
    return float(x) + x0, float(y) + y0


def sep_windowed(frame: NDArray[np.float64], hint: tuple[float, float]) -> tuple[float, float]:
    """SEP's windowed position about ``hint`` (module docstring); ``(x_px, y_px)``."""
    import sep

    data = np.ascontiguousarray(frame, dtype=np.float64)
    sub = data - sep.Background(data)
    x, y = np.array([hint[0]]), np.array([hint[1]])
    r_half, _ = sep.flux_radius(sub, x, y, np.array([6.0]), 0.5, subpix=5)
    wx, wy, _ = sep.winpos(sub, x, y, np.maximum(2.0 * r_half / 2.35, 0.3))
    return float(wx[0]), float(wy[0])


def _requires(fn: Any, *modules: str) -> None:
    fn.__avubench_requires__ = modules


_requires(photutils_2dg, "photutils")
_requires(sep_windowed, "sep")
