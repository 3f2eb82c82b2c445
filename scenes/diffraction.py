"""Diffraction by the circular entrance pupil: the Airy pattern (a clipped pupil's own pattern:
:mod:`avubench.scenes.farfield`).

Two ways of applying it. The render's own (:func:`airy_deviations`): each traced sample's CCD
position is moved by a deviation drawn from the Airy pattern, ``r`` from the inverse of its
encircled energy ``EE(v) = 1 − J₀(v)² − J₁(v)²``, untruncated, so sub-pixel positions and the
wings' flux are kept exactly. The region-of-interest path's (``render.trace = "roi"``): the geometric
irradiance is rendered on pixels split ``k × k`` and convolved with the Airy point-spread
function of the pupil, ``[2 J₁(v)/v]²`` with ``v = π D r / (λ z_i)`` (pupil diameter D, image
distance ``z_i``, radius ``r`` on the CCD), integrated over each fine pixel; then the fine
pixels are summed back into the CCD's (:func:`bin_pixels`). That kernel reaches out to
``rings`` dark rings and is normalised to one: the wings' flux goes back into the core, and the
fine grid snaps a resolved spot's sub-pixel position.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray
from scipy.special import j0, j1

__all__ = [
    "airy_deviations",
    "airy_kernel",
    "airy_radius_px",
    "airy_scale_px",
    "airy_v_draws",
    "airy_v_quantile",
    "bin_pixels",
    "diffract",
]


def airy_kernel(
    fine_pitch_m: float,
    wavelength_m: float,
    pupil_diameter_m: float,
    image_distance_m: float,
    rings: int = 12,
) -> NDArray[np.float64]:
    """The Airy PSF integrated over fine pixels of ``fine_pitch_m`` (metres), normalised to sum 1."""
    first_zero = 1.21967 * wavelength_m * image_distance_m / pupil_diameter_m
    half = int(np.ceil((rings + 0.25) * first_zero / 1.2197 / fine_pitch_m)) + 1
    n_sub = 7
    sub = (np.arange(n_sub) + 0.5) / n_sub - 0.5
    grid = np.arange(-half, half + 1)
    x = (grid[:, None] + sub[None, :]).ravel() * fine_pitch_m
    r = np.hypot(x[:, None], x[None, :])
    v = np.pi * pupil_diameter_m * r / (wavelength_m * image_distance_m)
    with np.errstate(invalid="ignore", divide="ignore"):
        psf = np.where(v > 1e-12, (2.0 * j1(v) / v) ** 2, 1.0)
    m = 2 * half + 1
    kernel = psf.reshape(m, n_sub, m, n_sub).sum(axis=(1, 3))
    return kernel / kernel.sum()


def bin_pixels(fine: NDArray[np.floating], k: int) -> NDArray[np.float64]:
    """Mean of each ``k × k`` block: fine irradiance back onto the CCD's pixels."""
    h, w = fine.shape[0] // k, fine.shape[1] // k
    return np.asarray(fine, dtype=np.float64)[: h * k, : w * k].reshape(h, k, w, k).mean(axis=(1, 3))


def diffract(fine: NDArray[np.floating], kernel: NDArray[np.float64]) -> NDArray[np.float64]:
    """``fine`` convolved with ``kernel`` (same size, zero outside): light diffracted out of the
    block is lost, so the block should reach a few Airy radii beyond the spot."""
    # Imported here: scipy.signal takes seconds to import, and only this render path needs it.
    from scipy.signal import fftconvolve

    # An FFT's round-off leaves tiny negative values where there is no light: clip them.
    return np.maximum(fftconvolve(np.asarray(fine, dtype=np.float64), kernel, mode="same"), 0.0)


# --- per-sample diffraction: each traced sample deviated by a draw from the Airy pattern ---------

#: The tabulated radial CDF reaches this far in v; beyond it ``1 − EE = 2/(π v)``
#: (to O(v⁻²): 10⁻⁴ of the tail there).
_V_TABLE = 5000.0


@functools.lru_cache(maxsize=1)
def _ee_table() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(v, EE(v))``: the Airy encircled energy ``1 − J₀(v)² − J₁(v)²`` on a fine grid of v."""
    v = np.linspace(0.0, _V_TABLE, 1_000_001)
    ee = np.maximum.accumulate(1.0 - j0(v) ** 2 - j1(v) ** 2)
    return v, ee


def airy_v_quantile(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """The v whose encircled energy is ``u`` (0 ≤ u < 1): the inverse of ``1 − J₀² − J₁²``, untruncated."""
    v, ee = _ee_table()
    u = np.asarray(u, dtype=np.float64)
    tail = u > ee[-1]
    out = np.interp(u, ee, v)
    out[tail] = 2.0 / (np.pi * np.maximum(1.0 - u[tail], 1e-300))
    return out


#: Below this encircled energy the draws' table is uniform in √u; above it, in 1/(1 − u).
_U_CORE = 0.99
#: Intervals of each of the two tables.
_N_TABLE = 1 << 18


@functools.lru_cache(maxsize=1)
def _inverse_tables() -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    """``(core, tail, s0, s1)``: :func:`airy_v_quantile` on uniform grids, for lookup by index.

    ``core[i]`` at ``√u = i·√0.99 / N`` (v ≈ 2√u near the centre: smooth in √u); ``tail[i]``
    at ``s = 1/(1 − u) = s0 + i·(s1 − s0)/N`` from u = 0.99 to the end of the EE table (there
    v ≈ 2s/π: nearly linear in s). Linear interpolation between neighbours stays between two
    exact quantiles, so a draw's encircled energy is off by at most one interval (≤ 8·10⁻⁶ in u).
    """
    q = np.linspace(0.0, np.sqrt(_U_CORE), _N_TABLE + 1)
    s0, s1 = 1.0 / (1.0 - _U_CORE), 1.0 / (1.0 - _ee_table()[1][-1])
    s = np.linspace(s0, s1, _N_TABLE + 1)
    return airy_v_quantile(q * q), airy_v_quantile(1.0 - 1.0 / s), s0, s1


def _lookup(table: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``table`` linearly interpolated at the fractional indices ``x`` (0 ≤ x ≤ len − 1)."""
    i = np.minimum(x.astype(np.int64), len(table) - 2)
    lo = table[i]
    return lo + (x - i) * (table[i + 1] - lo)


def airy_v_draws(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`airy_v_quantile` by index into :func:`_inverse_tables` (no search): the draws' fast path.

    Beyond the tables (u above the EE table's end) the tail ``v = 2/(π(1 − u))``, as there.
    """
    core, tail, s0, s1 = _inverse_tables()
    u = np.asarray(u, dtype=np.float64)
    out = np.empty_like(u)
    inner = u < _U_CORE
    out[inner] = _lookup(core, np.sqrt(u[inner]) * (_N_TABLE / np.sqrt(_U_CORE)))
    s = 1.0 / (1.0 - u[~inner])
    far = s >= s1
    v = _lookup(tail, (np.minimum(s, s1) - s0) * (_N_TABLE / (s1 - s0)))
    v[far] = 2.0 * s[far] / np.pi
    out[~inner] = v
    return out


def airy_scale_px(
    pixel_pitch_m: float, wavelength_m: float, pupil_diameter_m: float, image_distance_m: float
) -> float:
    """CCD pixels per unit of ``v = π D r / (λ z_i)``: ``λ z_i / (π D p)``."""
    return wavelength_m * image_distance_m / (np.pi * pupil_diameter_m * pixel_pitch_m)


def airy_radius_px(fraction: float, scale_px: float) -> float:
    """Radius (px) of the circle that holds ``fraction`` of the Airy pattern's flux."""
    return float(airy_v_quantile(np.array([fraction]))[0]) * scale_px


def airy_deviations(
    rng: np.random.Generator, n: int, scale_px: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``n`` deviations ``(dx, dy)`` (px) drawn from the Airy PSF, wings untruncated.

    The radius is the inverse of the encircled energy ``EE(v) = 1 − J₀(v)² − J₁(v)²``
    (:func:`airy_v_draws`); the azimuth uniform. ``scale_px``: :func:`airy_scale_px`.
    """
    r = airy_v_draws(rng.random(n)) * scale_px
    # The azimuth's sine and cosine in float32 (2⁻²⁴ of a turn): numpy's float64 ones are
    # unvectorised, 25 times slower.
    phi = (rng.random(n) * (2.0 * np.pi)).astype(np.float32)
    return r * np.cos(phi), r * np.sin(phi)
