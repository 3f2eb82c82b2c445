"""Sensitivities of α̂, γ̂: drjit autodiff against central differences, and their physics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.optics.arrays import NUMPY, namespace
from avubench.optics.chain import C_TGS, fak_angles, pzs_angles
from avubench.optics.sensitivity import (
    PARAMETERS,
    OperatingPoint,
    estimate,
    jacobian_autodiff,
    jacobian_finite_difference,
)
from avubench.optics.solvers import method_error
from avubench.optics.units import ARCSEC
from avubench.scenes.variant import autodiff_backend

BACKEND = autodiff_backend()
needs_ad = pytest.mark.skipif(BACKEND is None, reason="no drjit autodiff backend (no usable libLLVM)")


def _op(overrides: list[str] | None = None) -> OperatingPoint:
    b = load_bench(None, overrides)
    return OperatingPoint(b.geometry(), b.gimbal_angles(), b.camera_model(), b.reticle_m())


def _close(ad: dict[str, dict[str, float]], fd: dict[str, dict[str, float]]) -> None:
    for angle in ("alpha", "gamma"):
        scale = max(abs(v) for v in fd[angle].values())
        for name, v in ad[angle].items():
            # FD's round-off: ~1e-16 rad over a 0.02-unit step, about 1e-9 arcsec per unit.
            assert v == pytest.approx(fd[angle][name], rel=1e-6, abs=1e-7 + 1e-9 * scale), (angle, name)


def test_zero_errors_solve_the_truth() -> None:
    op = _op()
    for solver in ("paper", "exact"):
        a, g = estimate(op, {}, solver)
        assert a / ARCSEC == pytest.approx(60.0, abs=1e-6) and g / ARCSEC == pytest.approx(-40.0, abs=1e-6)


def test_unknown_parameter_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown sensitivity parameters: nope"):
        estimate(_op(), {"nope": 1.0}, "exact")


@needs_ad
@pytest.mark.parametrize("solver", ["paper", "exact"])
@pytest.mark.parametrize(
    "overrides",
    [
        [],
        ["gimbal.offset_phi_arcsec=900", "gimbal.offset_psi_arcsec=-700", "gimbal.offset_theta_arcsec=400"],
        [
            "mounting.nominal_A_deg=-30",
            "mounting.nominal_h_deg=20",
            "mounting.beta_f_arcsec=200",
            "source.reticle_x_um=150",
            "camera.defocus_um=0",
        ],
    ],
)
def test_autodiff_matches_central_differences(solver: str, overrides: list[str]) -> None:
    op = _op(overrides)
    _close(jacobian_autodiff(op, solver, BACKEND), jacobian_finite_difference(op, solver))


@needs_ad
def test_sensitivities_have_the_physics_of_the_method() -> None:
    b = load_bench()
    jac = jacobian_autodiff(_op(), "exact", BACKEND)
    # The normal turns by half the return: half a pixel's angle per pixel of centroid.
    half_pixel = 0.5 * b.camera.pixel_pitch_um * 1e-6 / b.camera_model().image_distance_m / ARCSEC
    assert jac["alpha"]["centroid_x"] == pytest.approx(half_pixel, rel=1e-6)
    assert jac["gamma"]["centroid_y"] == pytest.approx(-half_pixel, rel=1e-6)
    # A passport error passes one to one into the solved angle it rotates; the other is blind to it.
    assert jac["alpha"]["passport_A"] == pytest.approx(1.0, abs=1e-6)
    assert jac["gamma"]["passport_h"] == pytest.approx(1.0, abs=1e-6)
    assert abs(jac["alpha"]["passport_h"]) < 1e-9 and abs(jac["gamma"]["passport_A"]) < 1e-9
    # At the design attitude the normal lies along the line of sight: the roll β_f is unseen.
    assert abs(jac["alpha"]["roll_beta_f"]) < 1e-9 and abs(jac["gamma"]["roll_beta_f"]) < 1e-9


def test_paper_estimate_carries_the_method_error_off_design() -> None:
    op = _op(["gimbal.offset_phi_arcsec=1000", "gimbal.offset_psi_arcsec=800"])
    d_alpha, d_gamma = method_error(op.geometry, op.gimbal)
    assert abs(d_alpha) > 1.0 * ARCSEC  # well off design: seconds of method error
    a, g = estimate(op, {}, "paper")
    assert a - op.geometry.alpha == pytest.approx(d_alpha, abs=1e-9 * ARCSEC)
    assert g - op.geometry.gamma == pytest.approx(d_gamma, abs=1e-9 * ARCSEC)


def test_numpy_path_keeps_plain_floats() -> None:
    # The generic chain must give numpy callers floats, not drjit or 0-d arrays.
    assert namespace(1.0, np.float64(2.0)) is NUMPY
    a, g = fak_angles(C_TGS(0.1, 0.2, 0.3))
    phi, psi = pzs_angles(np.array([0.1, -0.2, 1.0]))
    assert all(type(v) is float for v in (a, g, phi, psi))
    assert math.isclose(a, 0.1) and math.isclose(g, 0.2)


def test_every_parameter_has_a_unit_and_a_meaning() -> None:
    assert len({p.name for p in PARAMETERS}) == len(PARAMETERS)
    assert all(p.unit in ("arcsec", "px", "um") and p.si > 0 and p.doc for p in PARAMETERS)
