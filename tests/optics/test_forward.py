"""The analytic forward model and its inverse (METHOD.md §7), with the sign test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from numpy.testing import assert_allclose

from avubench.optics.camera import Camera
from avubench.optics.forward import (
    normal_from_return,
    normal_from_spot,
    predict_spot,
    reflect,
    source_direction,
)
from avubench.optics.geometry import design_attitude
from tests.strategies import geometries, offsets, reticles

CAM = Camera(0.05, 13e-6, 1024, 1024)


def _spot_for_normal(n, reticle=(0.0, 0.0)):
    s = source_direction(CAM, reticle)
    return CAM.direction_to_pixel(reflect(np.asarray(n, float), s))


def test_source_leaves_opposite_the_reticle():
    s = source_direction(CAM, (1e-4, -2e-4))
    assert_allclose(s, np.array([-1e-4, 2e-4, 0.05]) / np.linalg.norm([-1e-4, 2e-4, 0.05]), atol=1e-15)


def test_square_on_mirror_returns_point_symmetric_to_the_reticle():
    r = (1.3e-4, -2.6e-4)  # (+10, −20) px
    assert_allclose(_spot_for_normal([0, 0, 1], r), [511.5 - 10, 511.5 + 20], rtol=0, atol=1e-9)


@pytest.mark.parametrize("eps_arcsec", [1.0, 60.0, 600.0])
def test_sign_tilt_towards_plus_X_PO_moves_spot_to_minus_X_PZS(eps_arcsec):
    eps = math.radians(eps_arcsec / 3600)
    x, y = _spot_for_normal([math.sin(eps), 0.0, math.cos(eps)])
    # The return turns by 2ε towards +X_PO and the inverted image moves by −f·tan 2ε.
    assert x == pytest.approx(511.5 - 0.05 * math.tan(2 * eps) / 13e-6, abs=1e-9)
    assert x < 511.5 and y == pytest.approx(511.5, abs=1e-12)
    x2, y2 = _spot_for_normal([0.0, math.sin(eps), math.cos(eps)])
    assert y2 < 511.5 and x2 == pytest.approx(511.5, abs=1e-12)


def test_tilt_moves_spot_by_2_f_epsilon():
    eps = math.radians(10 / 3600)
    x, _ = _spot_for_normal([math.sin(eps), 0.0, math.cos(eps)])
    assert (511.5 - x) * 13e-6 == pytest.approx(2 * 0.05 * eps, rel=1e-9)


@given(geometries, offsets, reticles)
def test_spot_inverts_to_the_true_normal(geom, off, ret):
    g = design_attitude(geom).offset(*off)
    pred = predict_spot(geom, g, CAM, ret)
    n = normal_from_spot(CAM, pred.spot_px, ret)
    # 1e-12 rad: round-off through a pixel position of ~500 with 1e-13 relative precision.
    assert_allclose(n, geom.mirror_normal_PO(g), rtol=0, atol=1e-12)
    assert_allclose(normal_from_return(pred.u_PO, pred.s_PO), pred.n_PO, rtol=0, atol=1e-15)


def test_the_reticle_stays_in_the_focal_plane_when_the_ccd_is_defocused():
    import dataclasses

    out = dataclasses.replace(CAM, defocus_m=-40e-6)
    assert_allclose(source_direction(out, (1e-4, 2e-4)), source_direction(CAM, (1e-4, 2e-4)), atol=0)
