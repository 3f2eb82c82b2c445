"""Centroid methods on pixel-integrated Gaussian spots: efficiency against the bound, and bias."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.pipeline.centroids import METHODS, Cutout, centroid
from avubench.pipeline.crb import crb
from avubench.pipeline.psf import gaussian_pixels

H = 8
GRID = np.meshgrid(np.arange(-H, H + 1.0), np.arange(-H, H + 1.0))


def _spot(x0, y0, sigma, N, b):
    return gaussian_pixels(GRID[0], GRID[1], x0, y0, sigma, N, b)


@pytest.mark.slow
@pytest.mark.parametrize(("sigma", "N"), [(0.5, 1000.0), (1.0, 1000.0), (1.5, 10000.0)])
def test_mle_reaches_the_bound(sigma, N):
    b, r, trials = 5.0, 3.0, 300
    rng = np.random.default_rng(int(100 * sigma + N))
    err, est = [], []
    for _ in range(trials):
        x0, y0 = rng.uniform(-0.5, 0.5, 2)
        d = rng.poisson(_spot(x0, y0, sigma, N, b)) + rng.normal(0.0, r, GRID[0].shape)
        c = centroid(Cutout(d, -H, -H, b, np.sqrt(b + r * r)), "mle")
        assert not c.flags
        err.append((c.x - x0, c.y - y0))
        est.append(c.sigma_x)
    bound = crb(sigma, N, b, r)[0]
    rms = np.sqrt(np.mean(np.square(err), axis=0))
    assert np.all(rms <= 1.1 * bound), (rms / bound).round(3)
    # Its own uncertainty estimate is the bound at the fit.
    assert np.median(est) == pytest.approx(bound, rel=0.1)


@pytest.mark.parametrize("method", ["gauss", "mle"])
@pytest.mark.parametrize("sigma", [0.5, 1.0, 2.0])
def test_noise_free_fits_have_no_bias(method, sigma):
    worst = 0.0
    for x0 in np.linspace(-0.5, 0.5, 9):
        c = centroid(Cutout(_spot(x0, -0.3, sigma, 1e4, 5.0), -H, -H, 5.0, np.sqrt(14.0)), method)
        worst = max(worst, abs(c.x - x0), abs(c.y + 0.3))
    assert worst <= 0.002


def test_centre_of_mass_s_curve_for_a_narrow_spot():
    # FIELD.md: the noise-free centre of mass of σ = 0.5 px spreads to 2.3e-3 px over the phase.
    worst = max(
        abs(centroid(Cutout(_spot(x0, 0.0, 0.5, 1e4, 0.0), -H, -H, 0.0, 1.0), "com").x - x0)
        for x0 in np.linspace(-0.5, 0.5, 41)
    )
    assert worst == pytest.approx(2.3e-3, rel=0.1)


@pytest.mark.parametrize("method", list(METHODS))
def test_every_method_finds_a_clean_spot(method):
    c = centroid(Cutout(_spot(0.2, -0.1, 1.2, 5e4, 10.0), -H, -H, 10.0, np.sqrt(10.0)), method)
    assert c.method == method and abs(c.x - 0.2) < 0.05 and abs(c.y + 0.1) < 0.05
    assert 0.0 < c.sigma_x < 0.05


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="centroid method must be one of com, tcom, iwcog, gauss, mle"):
        centroid(Cutout(np.zeros((3, 3)), 0, 0, 0.0), "fancy")
