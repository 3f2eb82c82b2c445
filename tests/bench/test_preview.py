"""The reports' spot (issue 25): a crop about the analytic spot holding its light, marked, a scale bar."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.output.preview import crop_window, spot_crop_png


def _spot(shape, centre, sigma_px, peak=1000.0, noise=0.0, seed=0):
    """A Gaussian spot of ``sigma_px`` at ``centre`` (column, row) on ``shape``, with Gaussian noise."""
    y, x = np.mgrid[: shape[0], : shape[1]]
    img = peak * np.exp(-((x - centre[0]) ** 2 + (y - centre[1]) ** 2) / (2 * sigma_px**2))
    return img + np.random.default_rng(seed).normal(0.0, noise, shape)


@pytest.mark.parametrize("sigma_px", [0.7, 1.5, 4.0])
def test_the_crop_holds_the_spots_light_and_grows_with_it(sigma_px):
    img = _spot((120, 160), (70.3, 50.8), sigma_px, noise=3.0)
    x0, y0, x1, y1 = crop_window(img, (70.3, 50.8))
    assert x0 <= 70 < x1 and y0 <= 51 < y1 and (x1 - x0) == (y1 - y0)  # square, about the spot
    clean = _spot((120, 160), (70.3, 50.8), sigma_px)
    assert clean[y0:y1, x0:x1].sum() > 0.99 * clean.sum()  # the light is inside
    assert x1 - x0 <= 13 + 10 * sigma_px  # and not a full-frame thumbnail where the spot is a dot


def test_the_crop_stays_inside_the_frame_and_a_dark_frame_gets_the_least():
    x0, y0, x1, y1 = crop_window(_spot((64, 64), (1.2, 62.6), 1.0), (1.2, 62.6))
    assert (x0, y1) == (0, 64) and x1 <= 1 + 33 and y0 >= 63 - 33
    assert crop_window(np.zeros((64, 64)), (30.0, 30.0)) == (24, 24, 37, 37)  # min_half_px = 6


def _pixels(png, bgr, tol=40):
    import cv2

    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    return int(np.all(np.abs(img.astype(int) - bgr) < tol, axis=2).sum())


GREEN, RED = (80, 220, 80), (64, 64, 255)  # the analytic spot's cross, the measured centroid's x, BGR


def test_the_crop_marks_the_analytic_spot_and_the_centroid_inside_it_only():
    img = _spot((100, 100), (50.0, 40.0), 1.0)
    both = spot_crop_png(img, {"main": (50.0, 40.0), "measured": (50.6, 40.4)}, 53.6, "spot")
    assert both[:8] == b"\x89PNG\r\n\x1a\n"
    assert _pixels(both, GREEN) > 40 and _pixels(both, RED) > 10
    # A centroid outside the crop is not drawn (nor in the legend): no red at all.
    away = spot_crop_png(img, {"main": (50.0, 40.0), "measured": (90.0, 90.0)}, 53.6, "spot")
    assert _pixels(away, GREEN) > 40 and _pixels(away, RED) == 0
