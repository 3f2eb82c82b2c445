"""The Cramér–Rao bound against FIELD.md's figures and the closed forms of Mortensen and Thompson; the
Fisher bound of any spot's light (``fisher_bound``) against them, its derivatives from the image."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avubench.pipeline.crb import (
    binned_derivatives,
    crb,
    fisher_bound,
    mortensen_lsq,
    mortensen_mle,
    shift_derivatives,
    thompson,
)
from avubench.pipeline.psf import gaussian_pixels, gaussian_pixels_grad

CASES = [
    (1.5, 1e4, 10.0, 3.0),
    (1.0, 1e3, 5.0, 3.0),
    (0.7, 2000.0, 2.0, 0.0),
    (2.0, 5e4, 50.0, 5.0),
    (0.5, 1e3, 1.0, 2.0),
]


@pytest.mark.parametrize(("case", "want"), [((1.5, 1e4, 10.0, 3.0), 0.0173), ((1.0, 1e3, 5.0, 3.0), 0.0429)])
def test_reference_figures(case, want):
    sx, sy = crb(*case)
    assert sx == pytest.approx(want, abs=5e-5) and sy == pytest.approx(sx, rel=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_bound_matches_mortensens_mle_closed_form(case):
    sigma, N, b, r = case
    # Read noise enters as extra background variance: b + r².
    assert crb(sigma, N, b, r)[0] == pytest.approx(mortensen_mle(sigma, N, b + r * r), rel=0.005)


@pytest.mark.parametrize("sigma", [0.8, 1.0, 2.0])
def test_no_background_limit_is_the_pixelated_width_over_root_N(sigma):
    # Thompson's first term, and Mortensen's MLE without background: (σ² + a²/12)/N.
    assert crb(sigma, 1e4, 0.0, 0.0)[0] == pytest.approx(math.sqrt((sigma**2 + 1 / 12) / 1e4), rel=1e-3)


@pytest.mark.parametrize("case", CASES)
def test_least_squares_and_thompson_bracket_the_bound(case):
    sigma, N, b, r = case
    bound = crb(sigma, N, b, r)[0]
    assert mortensen_lsq(sigma, N, b + r * r) >= bound  # LSQ cannot beat the bound
    # Thompson's closed form is an approximation: within 25 % of the bound here.
    assert thompson(sigma, N, b + r * r) == pytest.approx(bound, rel=0.25)


def test_fewer_unknowns_lower_the_bound():
    assert crb(1.0, 1e3, 5.0, 3.0, all_unknown=False)[0] <= crb(1.0, 1e3, 5.0, 3.0)[0]


def _gaussian(sigma, x0, y0, N, k=1, h=None):
    """A pixel-integrated Gaussian (σ, x0, y0 in CCD px) on a window of CCD pixels ±h about 0,
    sampled on pixels split k × k: the fine image and, on the CCD's pixels, its exact gradient."""
    h = h if h is not None else math.ceil(5 * sigma) + 4
    g = np.arange(-h, h + 1.0)
    fine = (np.arange(-h * k, (h + 1) * k) - (k - 1) / 2.0) / k  # fine pixel centres, CCD px
    xf, yf = np.meshgrid(fine, fine)
    mu_fine = gaussian_pixels(xf * k, yf * k, x0 * k, y0 * k, sigma * k, N, 0.0)
    x, y = np.meshgrid(g, g)
    return mu_fine, gaussian_pixels(x, y, x0, y0, sigma, N, 0.0), gaussian_pixels_grad(x, y, x0, y0, sigma, N)


@pytest.mark.parametrize(("sigma", "x0"), [(0.6, 0.0), (1.0, 0.3), (1.5, -0.2)])
def test_fisher_bound_of_a_gaussian_is_mortensens_closed_form(sigma, x0):
    # With the exact gradient, flux and background unknown: Mortensen's MLE variance (read noise
    # as background variance, b + r²) within 1 %, and the pixel-integrated Gaussian's own bound.
    N, b, r = 1e4, 2.0, 3.0
    _, mu, grad = _gaussian(sigma, x0, 0.1, N)
    bx, by = fisher_bound(mu, grad["x0"], grad["y0"], r, 0.0, b)
    assert bx == pytest.approx(mortensen_mle(sigma, N, b + r * r), rel=0.01)
    h = math.ceil(5 * sigma) + 4
    assert (bx, by) == pytest.approx(crb(sigma, N, b, r, x0, 0.1, h, all_unknown=False), rel=1e-6)
    # Quantisation is read noise of Δ²/12: a step of √12·r is one more r² of variance.
    assert fisher_bound(mu, grad["x0"], grad["y0"], r, math.sqrt(12) * r, b)[0] == pytest.approx(
        fisher_bound(mu, grad["x0"], grad["y0"], math.sqrt(2) * r, 0.0, b)[0], rel=1e-12
    )


@pytest.mark.parametrize(("sigma", "x0"), [(1.0, 0.0), (1.0, 0.3), (1.5, 0.25)])
def test_the_derivatives_from_the_image_give_the_bound_where_the_spot_is_sampled(sigma, x0):
    # From the pixels alone (the spline on their cumulative sums): within 1 % of the exact gradient's
    # bound once the spot's RMS width is a pixel.
    N, b, r = 1e4, 2.0, 3.0
    _, mu, grad = _gaussian(sigma, x0, 0.1, N)
    exact = fisher_bound(mu, grad["x0"], grad["y0"], r, 0.0, b)
    assert fisher_bound(mu, *shift_derivatives(mu), r, 0.0, b) == pytest.approx(exact, rel=0.01)


@pytest.mark.parametrize(("sigma", "x0"), [(0.5, 0.3), (0.6, 0.0), (0.6, 0.3)])
def test_an_undersampled_spot_needs_its_light_sampled_finer(sigma, x0):
    # σ = 0.5–0.6 px: the pixels alone misplace its edges (the bound off by up to 40 %), split 4 × 4
    # (as the render samples it for the bound) within 1 %.
    N, b, r = 1e4, 2.0, 3.0
    mu_fine, mu, grad = _gaussian(sigma, x0, 0.1, N, k=4)
    exact = fisher_bound(mu, grad["x0"], grad["y0"], r, 0.0, b)
    binned, dx, dy = binned_derivatives(mu_fine, 4)
    assert binned == pytest.approx(mu, rel=1e-9, abs=1e-9)
    assert fisher_bound(binned, dx, dy, r, 0.0, b) == pytest.approx(exact, rel=0.01)
    coarse = fisher_bound(mu, *shift_derivatives(mu), r, 0.0, b)
    assert max(abs(c / e - 1) for c, e in zip(coarse, exact, strict=True)) > 0.05
    with pytest.raises(ValueError, match="whole pixels split k × k"):
        binned_derivatives(mu_fine[:-1], 4)


def test_shift_derivatives_sign_and_flux():
    # Light moved +x leaves the pixels on its −x side and enters those on its +x side; the flux
    # is kept (the derivatives sum to 0).
    _, mu, _ = _gaussian(1.2, 0.0, 0.0, 1e4)
    dx, dy = shift_derivatives(mu)
    c = mu.shape[1] // 2
    assert (
        dx[c, c + 1] > 0 > dx[c, c - 1]
        and abs(dx.sum()) < 1e-9 * mu.sum()
        and abs(dy.sum()) < 1e-9 * mu.sum()
    )
    assert dy == pytest.approx(dx.T, abs=1e-9)
