"""The Cramér–Rao bound on a spot's position, and the closed forms it is checked against.

:func:`crb` sums the Fisher information over pixels for the pixel-integrated Gaussian of
:mod:`pipeline.psf`, with background ``b`` and read noise ``r`` (counts): pixel k has mean
``μ_k = N·ΔE_x·ΔE_y + b`` and variance ``μ_k + r²`` (shot noise plus read noise, the Gaussian
approximation of their sum), so

``I_ij = Σ_k (∂μ_k/∂θ_i)(∂μ_k/∂θ_j) / (μ_k + r²)`` over ``θ = (x0, y0, σ, N, b)``,

and the bound on x0 is ``√(I⁻¹)₀₀`` (all five parameters unknown), or ``1/√I₀₀`` with the
others known. Pixel positions and σ in pixels.

Closed forms for comparison:

- Mortensen et al. 2010 (Nat. Methods 7:377), least squares:
  ``Var = (σ_a²/N)·(16/9 + 8π σ_a² b / (N a²))`` with ``σ_a² = σ² + a²/12`` (a = 1 px);
  and maximum likelihood, which reaches the bound:
  ``Var = (σ_a²/N) / (1 + ∫₀¹ ln t / (1 + t/τ) dt)``, ``τ = 2π σ_a² b / (N a²)``;
- Thompson, Larson & Webb 2002 (Biophys. J. 82:2775):
  ``Var = (σ² + a²/12)/N + 8π σ⁴ b / (a² N²)``.

:func:`fisher_bound` is the bound of the frame's own light, whatever its shape: the noise-free
expected image ``μ_k`` (e⁻, ``img[row, col]``) is the shape, moved as a whole by ``(x, y)`` px,
scaled by a flux factor and lifted by a uniform background, both unknown (nuisance parameters,
the full 4 × 4 Fisher matrix inverted). Each pixel is Gaussian in the approximation above, of
variance ``μ_k + b_k + σ_r² + Δ²/12`` e⁻² (shot noise of the light and of the background ``b_k``,
read noise σ_r, the ADC's rounding of a step Δ e⁻ as uniform noise), and
``F_ij = Σ_k ∂_iμ_k ∂_jμ_k / var_k``. The term ``½ Σ ∂_i var ∂_j var / var²`` that a Gaussian
whose variance follows its mean would add is left out: shot noise is Poisson, whose Fisher
information is ``Σ ∂μ ∂μ / μ`` exactly, and the term would claim information the counts do not
carry (the bound would drop below what an estimator can reach). :func:`shift_derivatives` gives
``∂μ/∂x, ∂μ/∂y`` from the image itself (see there), :func:`binned_derivatives` from the light
sampled finer than the CCD's pixels (a spot a few pixels across needs it); :func:`image_bound`
puts them together with a sensor's noise.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from avubench.optics.instrument import SensorSpec
from avubench.pipeline.psf import gaussian_pixels, gaussian_pixels_grad

__all__ = [
    "binned_derivatives", "crb", "fisher_bound", "image_bound", "mortensen_lsq", "mortensen_mle",
    "shift_derivatives", "thompson",
]  # fmt: skip


def crb(
    sigma_px: float,
    N: float,
    b: float,
    r: float = 0.0,
    x0: float = 0.0,
    y0: float = 0.0,
    half_window: int | None = None,
    all_unknown: bool = True,
) -> tuple[float, float]:
    """Cramér–Rao bounds ``(σ_x, σ_y)``, px, for the pixel-integrated Gaussian (module docstring).

    ``x0, y0``: the spot's position relative to the window's centre pixel (px); the window
    reaches ``half_window`` pixels out (default ``ceil(5σ) + 2``).
    """
    h = half_window if half_window is not None else math.ceil(5 * sigma_px) + 2
    g = np.arange(-h, h + 1, dtype=float)
    x, y = np.meshgrid(g, g)
    mu = gaussian_pixels(x, y, x0, y0, sigma_px, N, b)
    grads = gaussian_pixels_grad(x, y, x0, y0, sigma_px, N)
    names = ("x0", "y0", "sigma", "N", "b") if all_unknown else ("x0", "y0")
    J = np.stack([grads[n].ravel() for n in names])
    var = mu.ravel() + r * r
    # Pixels with neither light nor noise carry no information (and would divide 0 by 0).
    w = np.divide(1.0, var, out=np.zeros_like(var), where=var > 0)
    info = (J * w) @ J.T
    cov = np.linalg.inv(info)
    return float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))


def mortensen_lsq(sigma_px: float, N: float, b: float, a: float = 1.0) -> float:
    """Mortensen et al. 2010's σ (px) of least-squares localisation (module docstring)."""
    sa2 = sigma_px**2 + a * a / 12.0
    return math.sqrt(sa2 / N * (16.0 / 9.0 + 8.0 * math.pi * sa2 * b / (N * a * a)))


def mortensen_mle(sigma_px: float, N: float, b: float, a: float = 1.0) -> float:
    """Mortensen et al. 2010's σ (px) of maximum-likelihood localisation (module docstring)."""
    from scipy.integrate import quad

    sa2 = sigma_px**2 + a * a / 12.0
    if b <= 0.0:
        return math.sqrt(sa2 / N)
    tau = 2.0 * math.pi * sa2 * b / (N * a * a)
    integral, _ = quad(lambda t: math.log(t) / (1.0 + t / tau), 0.0, 1.0)
    return math.sqrt(sa2 / N / (1.0 + integral))


def thompson(sigma_px: float, N: float, b: float, a: float = 1.0) -> float:
    """Thompson, Larson & Webb 2002's σ (px) of localisation (module docstring)."""
    return math.sqrt((sigma_px**2 + a * a / 12.0) / N + 8.0 * math.pi * sigma_px**4 * b / (a * a * N * N))


def shift_derivatives(mu_e: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(∂μ/∂x, ∂μ/∂y)``: how each pixel of the image ``mu_e[row, col]`` changes as its light moves
    by +1 px along the columns (x) or the rows (y), per px, in ``mu_e``'s unit.

    A pixel holds the light between its edges, ``μ_k = C(e_{k+1}) − C(e_k)`` with ``C`` the light's
    cumulative sum along the axis (the whole row's, or column's), so a shift by ``d`` gives
    ``∂μ_k/∂d = ρ(e_k) − ρ(e_{k+1})``, ``ρ = C'`` the light's density at the pixel's edges. The
    cumulative sums of the pixels are ``C`` at the edges exactly; ``ρ`` there is the derivative of
    the cubic spline through them (clamped: no light beyond the image's border, which must hold
    the spot). Central differences of the pixels (``ρ`` as the mean of the two pixels beside an
    edge) would smooth a sharp spot's edges and understate its information, so overstate the
    bound; a Fourier shift would assume a band limit that a pixel-integrated, defocused spot does
    not have, and ring; a re-render would carry the render's own sampling noise into the
    difference. The spline on ``C`` keeps the flux in every pixel and is exact to fourth order in
    a smooth spot (``tests/pipeline/test_crb.py``: a pixel-integrated Gaussian of σ ≥ 0.6 px).
    """
    from scipy.interpolate import CubicSpline

    mu = np.asarray(mu_e, dtype=np.float64)
    if mu.ndim != 2 or min(mu.shape) < 3:
        raise ValueError(f"mu_e must be an image of at least 3 × 3 pixels; got shape {mu.shape}")

    def along(axis: int) -> NDArray[np.float64]:
        n = mu.shape[axis]
        zero = np.zeros_like(np.take(mu, [0], axis=axis))
        cum = np.concatenate([zero, np.cumsum(mu, axis=axis)], axis=axis)
        rho = CubicSpline(np.arange(n + 1.0), cum, axis=axis, bc_type="clamped")(np.arange(n + 1.0), 1)
        return np.take(rho, np.arange(n), axis=axis) - np.take(rho, np.arange(1, n + 1), axis=axis)

    return along(1), along(0)


def fisher_bound(
    mu_e: ArrayLike,
    dmu_dx: ArrayLike,
    dmu_dy: ArrayLike,
    read_noise_e: float = 0.0,
    quant_step_e: float = 0.0,
    background_e: float | ArrayLike = 0.0,
    shot_noise: bool = True,
) -> tuple[float, float]:
    """The Cramér–Rao bounds ``(σ_x, σ_y)``, px, of the position of the light ``mu_e`` (the
    noise-free expected image, e⁻, ``img[row, col]``, without its background) with derivatives
    ``dmu_dx``, ``dmu_dy`` (e⁻ per px: :func:`shift_derivatives`, or exact ones), the flux and
    a uniform background unknown (module docstring).

    ``read_noise_e``: σ_r (e⁻); ``quant_step_e``: the ADC's step Δ (e⁻ per DN; its rounding adds
    Δ²/12); ``background_e``: the expected background of each pixel (e⁻, a number or an image:
    dark current), whose shot noise counts with the light's; ``shot_noise = False``: the sensor
    adds none (the variance is the read noise and rounding alone). NaN where the information is
    singular (no light, no noise).
    """
    mu = np.asarray(mu_e, dtype=np.float64)
    bg = np.broadcast_to(np.asarray(background_e, dtype=np.float64), mu.shape)
    var = (mu + bg if shot_noise else np.zeros_like(mu)) + read_noise_e**2 + quant_step_e**2 / 12.0
    ok = var > 0
    J = np.stack(
        [np.asarray(dmu_dx, dtype=np.float64)[ok], np.asarray(dmu_dy, dtype=np.float64)[ok], mu[ok],
         np.ones(int(ok.sum()))]
    )  # fmt: skip
    info = (J / var[ok]) @ J.T
    try:
        cov = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        return math.nan, math.nan
    if not (cov[0, 0] > 0 and cov[1, 1] > 0):
        return math.nan, math.nan
    return float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))


def binned_derivatives(
    mu_fine: ArrayLike, k: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(μ, ∂μ/∂x, ∂μ/∂y)`` of the CCD pixels from the light sampled on pixels split ``k × k``
    (``mu_fine[row, col]``, fine pixel ``j = k·i … k·i + k − 1`` of CCD pixel ``i``, whole CCD
    pixels): the fine pixels binned, and each CCD pixel's derivative the sum of its fine pixels'
    (:func:`shift_derivatives`, which telescopes to the light's density at the CCD pixel's own
    edges) times ``k`` (per CCD px). ``mu_fine``'s unit; ``k = 1`` is :func:`shift_derivatives`.

    Why finer than the CCD: the default spot is about 2.3 px across with sharp edges (the reticle's
    image, blurred by a 1 px defocus disk), and where its edges lie within a pixel no
    interpolation of the pixels can find; split 4 × 4 it is resolved (the bound of the default
    frame moves under 1 % from k = 4 to k = 8).
    """
    mu = np.asarray(mu_fine, dtype=np.float64)
    if k < 1 or mu.ndim != 2 or mu.shape[0] % k or mu.shape[1] % k:
        raise ValueError(f"mu_fine must be whole pixels split k × k (k ≥ 1); got shape {mu.shape}, k = {k}")
    h, w = mu.shape[0] // k, mu.shape[1] // k
    dx, dy = shift_derivatives(mu)

    def binned(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return a.reshape(h, k, w, k).sum(axis=(1, 3))

    return binned(mu), k * binned(dx), k * binned(dy)


def image_bound(
    mu_e: ArrayLike, sensor: SensorSpec, background_e: float | ArrayLike = 0.0, supersample: int = 1
) -> tuple[float, float]:
    """:func:`fisher_bound` (px) of the noise-free light ``mu_e`` (e⁻, the light alone, ``img[row,
    col]``, a window that holds the spot), sampled on the CCD's pixels split ``supersample ×
    supersample`` (:func:`binned_derivatives`), read by ``sensor``: its read noise, its ADC's
    rounding (a step of ``gain_e_per_dn`` e⁻ with the ``adc`` model on, else 1 e⁻: the read-out
    rounds to whole electrons), and its shot noise when that model is on. ``background_e``: the
    dark charge (e⁻ per CCD pixel, a number or an image of the CCD window)."""
    mu, dx, dy = binned_derivatives(mu_e, supersample)
    step = sensor.gain_e_per_dn if sensor.on("adc") else 1.0
    return fisher_bound(
        mu, dx, dy, sensor.read_noise_counts, step, background_e, shot_noise=sensor.on("shot_noise")
    )
