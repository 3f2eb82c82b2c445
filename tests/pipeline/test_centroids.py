"""Centroid methods on pixel-integrated Gaussian spots: efficiency against the bound, and bias."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from avubench.pipeline.centroids import METHODS, Cutout, centroid
from avubench.pipeline.crb import crb
from avubench.pipeline.psf import gaussian_pixels, gaussian_pixels_and_grad, gaussian_pixels_derivatives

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


def test_the_second_derivatives_match_finite_differences_of_the_first():
    x, y = np.arange(-6, 7.0)[None, :], np.arange(-6, 7.0)[:, None]
    p = np.array([0.31, -0.42, 1.17, 1234.5, 3.0])
    names = ("x0", "y0", "sigma", "N", "b")
    mu, g, h = gaussian_pixels_derivatives(x, y, *p)
    mu1, g1 = gaussian_pixels_and_grad(x, y, *p)
    assert np.array_equal(mu, mu1) and all(np.array_equal(g[n], g1[n]) for n in names)
    for i, a in enumerate(names):
        for j in range(i, 5):
            e = np.zeros(5)
            e[j] = 1e-5 * max(1.0, abs(p[j]))
            num = (
                gaussian_pixels_and_grad(x, y, *(p + e))[1][a]
                - gaussian_pixels_and_grad(x, y, *(p - e))[1][a]
            ) / (2 * e[j])
            ana = h.get((a, names[j]), np.zeros_like(mu))
            assert np.abs(ana - num).max() <= 1e-8 * max(np.abs(num).max(), 1e-3), (a, names[j])


def _reference_mle(c: Cutout, p0: np.ndarray) -> np.ndarray:
    """An independent fit of the same likelihood: scipy's L-BFGS-B on the parameters in units of
    their own spread, from ``p0`` (x0, y0, σ px, N counts, b counts above ``c.background``)."""
    x, y = c.grid()
    r2 = c.noise**2
    d = np.maximum(c.data - c.background + r2, 0.0).ravel()
    scale = np.array([0.01, 0.01, 0.01, np.sqrt(p0[3]), 1.0])

    def nll(u):
        p = p0 + scale * u
        model, g = gaussian_pixels_and_grad(x, y, *p)
        mu = model.ravel() + r2
        J = np.stack([g[n].ravel() for n in ("x0", "y0", "sigma", "N", "b")])
        return float((mu - d * np.log(mu)).sum()), scale * (J @ (1.0 - d / mu))

    fit = minimize(
        nll, np.zeros(5), jac=True, method="L-BFGS-B", options={"ftol": 0.0, "gtol": 1e-10, "maxiter": 5000}
    )
    return p0 + scale * fit.x


def test_mle_is_the_maximum_an_independent_optimiser_finds():
    rng = np.random.default_rng(13)
    worst = 0.0
    for _ in range(20):
        x0, y0 = rng.uniform(-0.5, 0.5, 2)
        sigma, N, b, r = rng.uniform(0.5, 2.0), 10 ** rng.uniform(3, 5), rng.uniform(0, 30), 3.0
        d = rng.poisson(_spot(x0, y0, sigma, N, b)) + rng.normal(0.0, r, GRID[0].shape)
        c = Cutout(d, -H, -H, b, np.sqrt(b + r * r))
        fit = centroid(c, "mle")
        ref = _reference_mle(c, np.array([x0, y0, sigma, N, 0.0]))
        assert not fit.flags
        worst = max(worst, abs(fit.x - ref[0]), abs(fit.y - ref[1]))
    assert worst <= 1e-6
