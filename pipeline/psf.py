"""The pixel-integrated Gaussian spot: the model that the fits and the Cramér–Rao bound share.

Pixel positions follow METHOD.md §7: ``(x_px, y_px)`` = (column, row), integer at pixel
centres, ``img[row, col]``. A spot of ``N`` counts, centre ``(x0, y0)`` and width σ (px) on a
background of ``b`` counts per pixel gives pixel ``(x, y)`` the mean

``μ = N · ΔE_x · ΔE_y + b``, ``ΔE_x = ½[erf((x + ½ − x0)/(√2σ)) − erf((x − ½ − x0)/(√2σ))]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.special import erf

__all__ = [
    "gaussian_pixels",
    "gaussian_pixels_and_grad",
    "gaussian_pixels_derivatives",
    "gaussian_pixels_grad",
]

_SQRT2 = np.sqrt(2.0)
_SQRT2PI = np.sqrt(2.0 * np.pi)


def _edges(c: NDArray[np.float64], c0: float, sigma: float) -> tuple[NDArray, NDArray]:
    return (c - 0.5 - c0) / sigma, (c + 0.5 - c0) / sigma


def _factors(x: NDArray[np.float64], y: NDArray[np.float64], x0: float, y0: float, sigma: float) -> tuple:
    """The pixel edges in σ and the Gaussian's share of each column and row, ``ΔE_x``, ``ΔE_y``."""
    ax, bx = _edges(x, x0, sigma)
    ay, by = _edges(y, y0, sigma)
    ex = 0.5 * (erf(bx / _SQRT2) - erf(ax / _SQRT2))
    ey = 0.5 * (erf(by / _SQRT2) - erf(ay / _SQRT2))
    return ax, bx, ay, by, ex, ey


def gaussian_pixels(
    x: NDArray[np.float64], y: NDArray[np.float64], x0: float, y0: float, sigma: float, N: float, b: float
) -> NDArray[np.float64]:
    """Mean counts ``μ`` at pixel positions ``x``, ``y`` (arrays that broadcast), see the module docstring."""
    *_, ex, ey = _factors(x, y, x0, y0, sigma)
    return N * ex * ey + b


def gaussian_pixels_grad(
    x: NDArray[np.float64], y: NDArray[np.float64], x0: float, y0: float, sigma: float, N: float
) -> dict[str, NDArray[np.float64]]:
    """``∂μ/∂x0``, ``∂μ/∂y0``, ``∂μ/∂σ``, ``∂μ/∂N`` and ``∂μ/∂b`` at the pixels, in closed form."""
    return _grad(_factors(x, y, x0, y0, sigma), sigma, N)


def gaussian_pixels_and_grad(
    x: NDArray[np.float64], y: NDArray[np.float64], x0: float, y0: float, sigma: float, N: float, b: float
) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    """:func:`gaussian_pixels` and :func:`gaussian_pixels_grad` together, the same floats, the erf once."""
    f = _factors(x, y, x0, y0, sigma)
    return N * f[4] * f[5] + b, _grad(f, sigma, N)


def _grad(f: tuple, sigma: float, N: float) -> dict[str, NDArray[np.float64]]:
    ax, bx, ay, by, ex, ey = f
    gx_a, gx_b = np.exp(-0.5 * ax * ax) / _SQRT2PI, np.exp(-0.5 * bx * bx) / _SQRT2PI
    gy_a, gy_b = np.exp(-0.5 * ay * ay) / _SQRT2PI, np.exp(-0.5 * by * by) / _SQRT2PI
    dex_dx0 = (gx_a - gx_b) / sigma
    dey_dy0 = (gy_a - gy_b) / sigma
    dex_ds = (ax * gx_a - bx * gx_b) / sigma
    dey_ds = (ay * gy_a - by * gy_b) / sigma
    return {
        "x0": N * dex_dx0 * ey,
        "y0": N * ex * dey_dy0,
        "sigma": N * (dex_ds * ey + ex * dey_ds),
        "N": ex * ey,
        "b": np.ones_like(ex * ey),
    }


def gaussian_pixels_derivatives(
    x: NDArray[np.float64], y: NDArray[np.float64], x0: float, y0: float, sigma: float, N: float, b: float
) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]], dict[tuple[str, str], NDArray[np.float64]]]:
    """:func:`gaussian_pixels_and_grad` (the same floats) and the second derivatives of ``μ``: a dict
    ``{(p, q): ∂²μ/∂p∂q}`` over ``p, q`` in ``x0, y0, sigma, N`` (``p`` before ``q`` in that order;
    every pair with ``b``, and ``(N, N)``, is zero and left out). Px and counts as the parameters."""
    f = _factors(x, y, x0, y0, sigma)
    ax, bx, ay, by, ex, ey = f
    g = _grad(f, sigma, N)
    x1, xs, xxx, xxs, xss = _edge_terms(ax, bx, sigma)
    y1, ys, yyy, yys, yss = _edge_terms(ay, by, sigma)
    h = {
        ("x0", "x0"): N * xxx * ey,
        ("x0", "y0"): N * x1 * y1,
        ("x0", "sigma"): N * (xxs * ey + x1 * ys),
        ("x0", "N"): x1 * ey,
        ("y0", "y0"): N * ex * yyy,
        ("y0", "sigma"): N * (xs * y1 + ex * yys),
        ("y0", "N"): ex * y1,
        ("sigma", "sigma"): N * (xss * ey + 2.0 * xs * ys + ex * yss),
        ("sigma", "N"): xs * ey + ex * ys,
    }
    return N * ex * ey + b, g, h


def _edge_terms(a: NDArray[np.float64], b: NDArray[np.float64], sigma: float) -> tuple[NDArray, ...]:
    """One axis' share ``ΔE = Φ(b) − Φ(a)`` (edges ``a``, ``b`` in σ): ``∂ΔE/∂c0``, ``∂ΔE/∂σ``,
    ``∂²ΔE/∂c0²``, ``∂²ΔE/∂c0∂σ``, ``∂²ΔE/∂σ²`` (``c0`` the centre, px)."""
    pa, pb = np.exp(-0.5 * a * a) / _SQRT2PI, np.exp(-0.5 * b * b) / _SQRT2PI
    s2 = sigma * sigma
    return (
        (pa - pb) / sigma,
        (a * pa - b * pb) / sigma,
        (a * pa - b * pb) / s2,
        ((a * a - 1.0) * pa - (b * b - 1.0) * pb) / s2,
        ((a**3 - 2.0 * a) * pa - (b**3 - 2.0 * b) * pb) / s2,
    )
