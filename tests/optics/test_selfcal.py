"""Self-calibration's model and estimator (optics/selfcal.py): autodiff against finite differences,
the unobservable combinations against the chain's algebra, and a Monte Carlo over noise seeds in
which the reported σ must match the estimates' scatter."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.optics.geometry import GimbalAngles
from avubench.optics.selfcal import (
    SelfcalModel,
    d_optimal,
    fisher_information,
    fit,
    frame_covariances,
    identifiability,
    jacobian_autodiff,
)
from avubench.optics.units import ARCSEC
from avubench.scenes.variant import autodiff_backend

TRUTH = {"mounting.alpha_arcsec": 75.0, "mounting.gamma_arcsec": -55.0, "mounting.beta_f_arcsec": 120.0}
SIGMA_C = 0.005  # px: the pipeline's centroid noise on the default bench
SIGMA_G = 1.0 * ARCSEC  # the angle sensors' noise


def _setup(names, step_arcsec=3000.0, n=3, frames=1):
    bench = load_bench().with_values(TRUTH)
    truth = bench.geometry()
    known = dataclasses.replace(truth, alpha=0.0, gamma=0.0, beta_f=0.0)
    model = SelfcalModel(known, bench.camera_model(), bench.reticle_m(), tuple(names))
    g0 = bench.design_gimbal()
    ks = np.linspace(-(n - 1) / 2, (n - 1) / 2, n)
    atts = [g0.offset(i * step_arcsec * ARCSEC, j * step_arcsec * ARCSEC, 0.0) for i in ks for j in ks]
    return bench, truth, model, [a for a in atts for _ in range(frames)]


def test_autodiff_matches_finite_differences():
    backend = autodiff_backend()  # before drjit is imported: it points drjit at a libLLVM
    if backend is None:
        pytest.skip("no drjit autodiff backend")
    names = ("alpha", "gamma", "beta_f", "rho_psi", "rho_theta", "zero_psi", "focal_length", "cx")
    _, _, model, reads = _setup(names)
    x = model.nominal() + np.array([30.0, -20.0, 50.0, 5.0, -5.0, 3.0, 10.0, 0.2])
    fd, ad = model.jacobian(x, reads), jacobian_autodiff(model, x, reads, backend)
    # central differences of 1″ on a chain whose second derivatives are ~1e-9 px/″²
    np.testing.assert_allclose(ad, fd, rtol=0, atol=1e-8)
    assert np.abs(fd).max() > 0.01  # the columns are not all zero


def test_zero_phi_trades_against_the_mounting_as_the_chain_says():
    """A φ zero offset δ is the rotation Cy(δ) of the platform frame, ``C_NOM·Cy(δ)·C_NOMᵀ`` in the ПО
    frame: exactly absorbed by (α, γ, β_f). Its first-order rotation vector is the null direction."""
    _, truth, model, reads = _setup(("alpha", "gamma", "beta_f", "zero_phi"))
    J = model.jacobian(model.nominal(), reads)
    cov = frame_covariances(model, model.nominal(), reads, SIGMA_C, [SIGMA_G] * 3)
    info = identifiability(model.names, fisher_information(J, cov))
    assert info.rank == 3 and set(info.unidentifiable) == {"alpha", "gamma", "beta_f", "zero_phi"}
    (combo,) = info.null_combinations
    # zero_phi = δ: the platform is at φ_read − δ, C_NOM·Cy(φ_read − δ) = C_NOM·Cy(−δ)·Cy(φ_read), so the
    # spots stay put when C_FAK = C_NOM·Cy(δ)·C_NOMᵀ ≈ I + [[0, β, −α], [−β, 0, γ], [α, −γ, 0]].
    d = 1e-6
    C = truth.C_NOM() @ np.array([[1, 0, -d], [0, 1, 0], [d, 0, 1]]) @ truth.C_NOM().T
    alpha, gamma, beta = -C[0, 2] / d, C[1, 2] / d, C[0, 1] / d
    expect = {"alpha": alpha, "gamma": gamma, "beta_f": beta}
    for k, v in expect.items():
        assert combo[k] == pytest.approx(v, abs=1e-4), (combo, expect)
    assert combo["zero_phi"] == 1.0


def test_bore_errors_are_not_identifiable_on_the_raster():
    """ρψ, ρθ enter the spot only through products with the raster's ±3000″ turns: with the mounting
    free they trade against it (the issue's near-degeneracy), σ in the hundreds of arcseconds."""
    _, _, model, reads = _setup(("alpha", "gamma", "beta_f", "rho_psi", "rho_theta"), frames=25)
    x = model.nominal()
    info = identifiability(
        model.names,
        fisher_information(
            model.jacobian(x, reads), frame_covariances(model, x, reads, SIGMA_C, [SIGMA_G] * 3)
        ),
    )
    assert info.condition_number > 1e8
    assert min(info.sigma[n] for n in ("rho_psi", "rho_theta")) > 100.0


def test_d_optimal_beats_the_centre():
    """Greedy D-optimal picks from a 5 × 5 grid: its det(F) is at least that of the raster's 9 attitudes
    of the same grid, and its β_f σ is smaller than the 9 attitudes nearest the centre give."""
    _, _, model, reads = _setup(("alpha", "gamma", "beta_f"), step_arcsec=1500.0, n=5)
    x = model.nominal()
    J = model.jacobian(x, reads)
    cov = frame_covariances(model, x, reads, SIGMA_C, [SIGMA_G] * 3)
    per = [fisher_information(J[i : i + 1], cov[i : i + 1]) for i in range(len(reads))]
    chosen = d_optimal(per, 9)
    assert len(set(chosen)) == 9
    grid = np.arange(25).reshape(5, 5)
    raster = list(grid[::2, ::2].ravel())
    centre = list(grid[1:4, 1:4].ravel())

    def logdet(idx):
        return np.linalg.slogdet(np.sum([per[i] for i in idx], axis=0))[1]

    assert logdet(chosen) >= logdet(raster) - 1e-9
    s = {
        k: identifiability(model.names, np.sum([per[i] for i in idx], axis=0)).sigma["beta_f"]
        for k, idx in (("chosen", chosen), ("centre", centre))
    }
    assert s["chosen"] < 0.6 * s["centre"]


def _monte_carlo(seeds, frames):
    """Estimates, reported σ and z-scores of α, γ, β_f over ``seeds`` noise draws on the analytic chain
    (Gaussian centroid noise σ_c and angle-sensor noise σ_g, the true angles jittered by 1″), and the
    σ of β_f the plan expects (Fisher information at the nominal values, before any data)."""
    names = ("alpha", "gamma", "beta_f")
    _, truth, model, atts = _setup(names, frames=frames)
    x_true = np.array([truth.alpha, truth.gamma, truth.beta_f]) / ARCSEC
    sim = SelfcalModel(truth, model.camera, model.reticle_m, names)
    est, sig = [], []
    for seed in range(seeds):
        rng = np.random.default_rng([17, seed])
        true = [a.offset(*(rng.normal(0, 1.0, 3) * ARCSEC)) for a in atts]
        spots = sim.spots(x_true, true) + rng.normal(0.0, SIGMA_C, (len(true), 2))
        reads = [GimbalAngles(*(np.array([g.phi, g.psi, g.theta]) + rng.normal(0, SIGMA_G, 3))) for g in true]
        f = fit(model, reads, spots, SIGMA_C, [SIGMA_G] * 3)
        assert f.success
        est.append(f.values)
        sig.append([f.sigma[n] for n in names])
    est, sig = np.array(est), np.array(sig)
    x0 = model.nominal()
    F = fisher_information(
        model.jacobian(x0, atts), frame_covariances(model, x0, atts, SIGMA_C, [SIGMA_G] * 3)
    )
    return est, sig, (est - x_true) / sig, identifiability(names, F).sigma["beta_f"]


def _check_monte_carlo(seeds, frames):
    from scipy.stats import binom, chi2

    _, sig, z, planned = _monte_carlo(seeds, frames)
    n = z.size
    # every estimate within its 3σ of the truth, or, over many seeds, no more of them outside than
    # 0.27 % of n allows (a binomial tail of 1e-3)
    assert int(np.sum(np.abs(z) >= 3.0)) <= binom.ppf(0.999, n, 0.0027), np.sort(np.abs(z).ravel())[-5:]
    lo, hi = chi2.ppf([0.0005, 0.9995], n)
    assert lo < float(np.sum(z**2)) < hi  # Σz² inside χ²(n)'s 99.9 % band
    # the scatter of the pooled z-scores: 1 within 3.3 times its sampling σ, 1/√(2n)
    assert abs(np.std(z, ddof=1) - 1.0) < 3.3 / math.sqrt(2 * n)
    # the reported σ of β_f is the one the plan expects
    assert math.isclose(float(np.mean(sig[:, 2])), planned, rel_tol=0.1)
    return z


def test_monte_carlo_sigma_matches_scatter():
    """12 seeds, 9 attitudes × 3 frames: the reported σ match the estimates' scatter (module
    docstring; the bands scale with the 36 estimates; the slow test below takes 200 seeds)."""
    z = _check_monte_carlo(12, 3)
    assert np.all(np.abs(z) < 3.0), np.abs(z).max()  # each of the 36 estimates within its 3σ


@pytest.mark.slow
def test_monte_carlo_sigma_matches_scatter_many_seeds():
    """The same with 200 seeds, 9 attitudes × 5 frames."""
    _check_monte_carlo(200, 5)


def test_estimate_shift_is_the_refit_of_moved_spots():
    """:func:`estimate_shift` (first order) against an independent nonlinear refit: the noise-free
    spots of the truth, moved by a fixed pattern of up to 0.01 px per frame, fitted by :func:`fit`
    from the nominal start; the two moves of (α, γ, β_f) agree to 1 % of the move."""
    from avubench.optics.selfcal import estimate_shift

    _, _, model, reads = _setup(("alpha", "gamma", "beta_f"), frames=2)
    x_true = np.array([75.0, -55.0, 120.0])
    clean = model.spots(x_true, reads)
    dspots = 0.01 * np.sin(np.arange(2 * len(reads)).reshape(-1, 2) * 1.7)
    sig = [SIGMA_G] * 3
    base = fit(model, reads, clean, SIGMA_C, sig)
    moved = fit(model, reads, clean + dspots, SIGMA_C, sig)
    cov = frame_covariances(model, base.values, reads, SIGMA_C, sig)
    pred = estimate_shift(model.jacobian(base.values, reads), cov, base.info.covariance, dspots)
    refit = moved.values - base.values
    assert np.abs(refit).max() > 0.1  # the pattern moves β_f by a part of an arcsecond
    np.testing.assert_allclose(pred, refit, rtol=0.01, atol=1e-5)
    # a move the model makes itself (J·δx) is read back as δx
    dx = np.array([0.3, -0.2, 4.0])
    J = model.jacobian(base.values, reads)
    np.testing.assert_allclose(estimate_shift(J, cov, base.info.covariance, J @ dx), dx, atol=1e-9)
