"""Pixel convention and camera geometry (METHOD.md §7)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from avubench.optics.camera import Camera

CAM = Camera(0.05, 13e-6, 1024, 768)
DIST = Camera(0.05, 13e-6, 1024, 768, distortion=(-0.08, 0.02, 1e-3, -5e-4, 0.004))


def test_default_principal_point_is_the_array_centre():
    assert CAM.c_px == (511.5, 383.5)
    assert Camera(0.05, 13e-6, 10, 10, cx_px=3.0, cy_px=4.0).c_px == (3.0, 4.0)


def test_on_axis_direction_lands_on_the_principal_point():
    assert_allclose(CAM.direction_to_pixel([0.0, 0.0, 1.0]), CAM.c_px, rtol=0, atol=0)


def test_image_is_inverted_columns_along_plus_X_PZS():
    # An object towards +X_PO images towards −X_PZS, i.e. at a smaller column.
    u = np.array([1e-3, 0.0, 1.0])
    x, y = CAM.direction_to_pixel(u)
    assert x == pytest.approx(511.5 - CAM.focal_px * 1e-3, abs=1e-12)
    assert y == 383.5
    # A positive CCD coordinate is a larger column / row.
    assert_allclose(CAM.pixel_to_ccd([512.5, 384.5]), [13e-6, 13e-6], rtol=1e-12)


@given(st.floats(-400, 400), st.floats(-300, 300))
def test_pixel_ccd_direction_round_trip(dx, dy):
    px = np.array(CAM.c_px) + [dx, dy]
    assert_allclose(CAM.ccd_to_pixel(CAM.pixel_to_ccd(px)), px, rtol=0, atol=1e-10)
    u = CAM.pixel_to_direction(px)
    assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)
    assert_allclose(CAM.direction_to_pixel(u), px, rtol=0, atol=1e-10)
    # The CCD point is −f·(u_x/u_z, u_y/u_z) (METHOD.md §7).
    assert_allclose(CAM.pixel_to_ccd(px), -0.05 * u[:2] / u[2], rtol=0, atol=1e-15)


def test_opencv_path_with_zero_distortion_matches_closed_form():
    import cv2

    u = np.array([[3e-3, -2e-3, 1.0], [-0.05, 0.04, 1.0]])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    obj = np.stack([-u[:, 0], -u[:, 1], u[:, 2]], axis=-1).reshape(-1, 1, 3)
    px, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), CAM.camera_matrix(), np.zeros(5))
    assert_allclose(px.reshape(-1, 2), CAM.direction_to_pixel(u), rtol=0, atol=1e-9)


@given(st.floats(-400, 400), st.floats(-300, 300))
def test_distorted_round_trip_converges(dx, dy):
    px = np.array(DIST.c_px) + [dx, dy]
    # Iterated undistortion run to convergence: 1e-8 px, far below any centroid error.
    assert_allclose(DIST.direction_to_pixel(DIST.pixel_to_direction(px)), px, rtol=0, atol=1e-8)


def test_distortion_moves_off_axis_points_only():
    assert_allclose(DIST.direction_to_pixel([0.0, 0.0, 1.0]), DIST.c_px, rtol=0, atol=1e-12)
    u = np.array([0.1, 0.0, 1.0])
    assert DIST.direction_to_pixel(u)[0] != pytest.approx(CAM.direction_to_pixel(u)[0], abs=0.1)


def test_direction_behind_the_objective_is_refused():
    with pytest.raises(ValueError, match="u_z ≤ 0"):
        CAM.direction_to_pixel([0.0, 0.0, -1.0])


def test_in_frame_edges():
    assert CAM.in_frame((-0.5, -0.5)) and CAM.in_frame((1023.5, 767.5))
    assert not CAM.in_frame((1023.6, 0.0)) and not CAM.in_frame((0.0, -0.6))


def test_defocus_scales_the_image_by_the_image_distance():
    import dataclasses

    out = dataclasses.replace(CAM, defocus_m=50e-6)
    u = np.array([0.01, -0.02, 1.0])
    d0 = CAM.direction_to_pixel(u) - CAM.c_px
    d1 = out.direction_to_pixel(u) - out.c_px
    assert_allclose(d1, d0 * (0.05 + 50e-6) / 0.05, rtol=1e-12)
    assert out.at_focus() == CAM


def test_one_pixel_spans_the_pitch_over_the_image_distance():
    # 13 µm at 50 mm: 2.6e-4 rad, 53.63″ (the default bench's 53.6″ per pixel); defocus lengthens it.
    assert CAM.pixel_angle_rad == pytest.approx(2.6e-4, rel=1e-12)
    far = Camera(0.05, 13e-6, 1024, 768, defocus_m=1e-3)
    assert far.pixel_angle_rad == pytest.approx(13e-6 / 0.051, rel=1e-12)
    # A pixel's length in the image is that angle between the directions of its two edges.
    u = CAM.pixel_to_direction(np.array([CAM.c_px[0] + 0.5, CAM.c_px[1]]))
    assert np.arctan2(-u[0], u[2]) * 2 == pytest.approx(CAM.pixel_angle_rad, rel=1e-7)
