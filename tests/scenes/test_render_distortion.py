"""Lens distortion rendered on the traced rays (issue 12, item 5), against the analytic distorted spot."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.scenes.render import render_frame
from avubench.scenes.validate import centroid
from tests.scenes.conftest import small_bench

#: 355 px off the axis of the default 1024² CCD (5.3°), the pupil not clipped, defocused; a
#: smooth reticle (a Gaussian spot), whose render noise is a few 1e-4 px.
EDGE = [
    "camera.width_px=1024",
    "camera.height_px=1024",
    "gimbal.offset_phi_arcsec=12000",
    "effects.vignetting=false",
    "source.reticle_shape=gaussian",
    "source.reticle_sigma_um=10",
]
#: Barrel distortion with all five of OpenCV's terms: 0.65 px at the spot.
DISTORTED = [
    "camera.distortion_k1=-0.2",
    "camera.distortion_k2=0.5",
    "camera.distortion_p1=0.0005",
    "camera.distortion_p2=-0.0003",
    "camera.distortion_k3=1.0",
]


def test_a_distorted_spot_lands_where_the_camera_model_puts_it():
    ideal = render_frame(*small_bench(*EDGE).render_inputs())
    bent = render_frame(*small_bench(*EDGE, *DISTORTED).render_inputs())
    (x0, y0, f0), (x1, y1, f1) = centroid(ideal.irradiance), centroid(bent.irradiance)
    want = np.subtract(bent.spots["main"], ideal.spots["main"])  # OpenCV's projectPoints
    assert np.hypot(*want) > 0.5
    # Render minus render (the cos⁴ weighting's own small offset cancels) against the model.
    assert np.hypot(x1 - x0 - want[0], y1 - y0 - want[1]) < 0.005
    assert f1 == pytest.approx(f0, rel=1e-3)  # the area ratio keeps the flux
