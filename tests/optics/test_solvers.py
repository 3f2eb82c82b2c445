"""The paper and exact solvers (METHOD.md §5–§6)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from avubench.bench.config import load_bench
from avubench.bench.studies.analysis import method_error_study
from avubench.optics.camera import Camera
from avubench.optics.forward import normal_from_spot, predict_spot
from avubench.optics.geometry import Geometry, design_attitude
from avubench.optics.solvers import solve, solve_exact, solve_paper
from avubench.optics.units import arcsec, deg, to_arcsec
from tests.strategies import geometries, offsets, reticles

CAM = Camera(0.05, 13e-6, 1024, 1024)
DIST = Camera(0.05, 13e-6, 1024, 1024, distortion=(-0.08, 0.02, 1e-3, -5e-4, 0.004))


GEOM = Geometry(deg(40), deg(55), deg(5), arcsec(60), arcsec(-40))


def _err_arcsec(sol, geom):
    return max(abs(to_arcsec(sol.alpha - geom.alpha)), abs(to_arcsec(sol.gamma - geom.gamma)))


@given(geometries, offsets, reticles)
def test_forward_then_exact_solver_recovers_alpha_gamma(geom, off, ret):
    g = design_attitude(geom).offset(*off)
    spot = predict_spot(geom, g, CAM, ret).spot_px
    sol = solve_exact(geom, g, normal_from_spot(CAM, spot, ret), beta_f=geom.beta_f)
    assert _err_arcsec(sol, geom) <= 1e-6


@given(geometries, offsets, reticles)
def test_exact_solver_through_a_distorted_objective(geom, off, ret):
    g = design_attitude(geom).offset(*off)
    spot = predict_spot(geom, g, DIST, ret).spot_px
    sol = solve_exact(geom, g, normal_from_spot(DIST, spot, ret), beta_f=geom.beta_f)
    assert _err_arcsec(sol, geom) <= 1e-6


@given(geometries)
def test_paper_solver_is_exact_at_the_design_attitude(geom):
    g = design_attitude(geom)
    sol = solve_paper(geom, g, normal_from_spot(CAM, predict_spot(geom, g, CAM, (0, 0)).spot_px, (0, 0)))
    assert _err_arcsec(sol, geom) <= 1e-6


@given(geometries, offsets)
def test_solvers_ignore_the_truth_they_are_given(geom, off):
    g = design_attitude(geom).offset(*off)
    n = geom.mirror_normal_PO(g)
    blind = Geometry(**{**geom.__dict__, "alpha": 0.0, "gamma": 0.0})
    for name in ("paper", "exact"):
        a = solve(name, geom, g, n, geom.beta_f)
        b = solve(name, blind, g, n, geom.beta_f)
        assert (a.alpha, a.gamma) == (b.alpha, b.gamma)


# --- the method error, against METHOD.md §6 ---------------------------------------------
# METHOD.md §6: five random nominal geometries, α = 60″, γ = −40″. At the design attitude
# the paper's formula is exact; 300″ off on all axes costs 0.2–0.7″, 1000″ off 2–8″,
# growing with the square of the offset; ψ or θ alone ≈ exact; φ alone up to ≈ 0.1″.
# METHOD.md does not say how its geometries were drawn, so its ranges are compared with the
# quartiles of the 200 seeded draws of `avubench method-error` (no mirror or bore errors).
@pytest.fixture(scope="module")
def study():
    zero = [
        "mirror.ke_A_arcsec=0",
        "mirror.ke_h_arcsec=0",
        "gimbal.rho_psi_arcsec=0",
        "gimbal.rho_theta_arcsec=0",
    ]
    bench = load_bench(overrides=["mounting.alpha_arcsec=60", "mounting.gamma_arcsec=-40", *zero])
    cases = method_error_study(bench, draws=200).cases
    return {k: np.array(v["errors_arcsec"]) for k, v in cases.items()}


def test_method_error_zero_at_design(study):
    assert study["design"].max() < 1e-9


def test_method_error_at_300_and_1000_arcsec_matches_method_md(study):
    e300, e1000 = study["300″ on φ, ψ, θ"], study["1000″ on φ, ψ, θ"]
    # The interquartile ranges sit on METHOD.md's 0.2–0.7″ and 2–8″, within 0.1″ and 1″.
    assert np.allclose(np.percentile(e300, [25, 75]), [0.2, 0.7], atol=0.1)
    assert np.allclose(np.percentile(e1000, [25, 75]), [2.0, 8.0], atol=1.0)
    # Second order: the ratio is (1000/300)² = 11.1; its median within 1 %, and within 5 %
    # wherever the error is not near a zero of its second-order term (≥ 0.05″ at 300″).
    ratio = e1000 / e300
    assert np.median(ratio) == pytest.approx((1000 / 300) ** 2, rel=0.01)
    assert np.allclose(ratio[e300 >= 0.05], (1000 / 300) ** 2, rtol=0.05)


def test_method_error_per_axis(study):
    assert study["300″ on θ"].max() < 1e-9  # θ alone: exact
    assert study["300″ on ψ"].max() < 1e-3  # ψ alone: below 0.001″ (third order)
    phi = study["300″ on φ"]
    assert 0.05 < np.median(phi) < 0.2 and phi.max() < 0.3  # φ alone: ≈ 0.1″


@given(geometries, offsets)
def test_exact_solver_removes_the_method_error(geom, off):
    g = design_attitude(geom).offset(*off)
    sol = solve_exact(geom, g, geom.mirror_normal_PO(g), beta_f=geom.beta_f)
    assert _err_arcsec(sol, geom) <= 1e-6


def test_unknown_solver_is_refused():
    with pytest.raises(ValueError, match="solver must be one of paper, exact"):
        solve("magic", GEOM, design_attitude(GEOM), np.array([0, 0, 1.0]))  # type: ignore[arg-type]


@given(st.floats(arcsec(-600), arcsec(600)))
def test_beta_f_is_not_observable_at_design(beta_f):
    geom = Geometry(deg(40), deg(55), deg(5), arcsec(60), arcsec(-40), beta_f)
    g = design_attitude(geom)
    sol = solve_exact(geom, g, geom.mirror_normal_PO(g), beta_f=0.0)
    assert _err_arcsec(sol, geom) <= 1e-6
