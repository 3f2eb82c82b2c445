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
"""

from __future__ import annotations

import math

import numpy as np

from avubench.pipeline.psf import gaussian_pixels, gaussian_pixels_grad

__all__ = ["crb", "mortensen_lsq", "mortensen_mle", "thompson"]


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
