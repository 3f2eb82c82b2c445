"""Diffraction by the circular entrance pupil: the Airy pattern, applied to a supersampled render.

The geometric irradiance is rendered on pixels split ``k × k`` and convolved with the Airy
point-spread function of the pupil, ``[2 J₁(v)/v]²`` with ``v = π D r / (λ z_i)`` (pupil
diameter D, image distance ``z_i``, radius ``r`` on the CCD), integrated over each fine pixel;
then the fine pixels are summed back into the CCD's (:func:`bin_pixels`). Flux is kept: the
kernel reaches out to ``rings`` dark rings and is normalised to one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.signal import fftconvolve
from scipy.special import j1

__all__ = ["airy_kernel", "bin_pixels", "diffract"]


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
    # An FFT's round-off leaves tiny negative values where there is no light: clip them.
    return np.maximum(fftconvolve(np.asarray(fine, dtype=np.float64), kernel, mode="same"), 0.0)
