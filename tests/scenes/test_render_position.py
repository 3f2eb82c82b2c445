"""The rendered spot sits where the analytic model puts it, across the field and in defocus.

Like is compared with like: the render's centroid against the centroid, in the same window,
of the analytic spot's pixel-integrated image (:func:`optics.spot_image.spot_image`), which
carries the same S-curve bias of pixelation and the same pupil weighting of a defocused
spot. The source is the Gaussian diffuser spot (σ = 10 µm = 0.77 px), for which that image is
exact to far below the tolerance; vignetting is off, since the analytic model has none.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from optics.spot_image import spot_image
from optics.units import ARCSEC
from scenes.layout import layout
from scenes.render import render_frame
from scenes.source import CollimatedSource
from tests.scenes.conftest import centroid, small_bench

OFFSETS_ARCSEC = (-1600.0, -800.0, 0.0, 800.0, 1600.0)  # spots up to ±60 px from the centre
DEFOCUS_UM = (-30.0, 0.0, 30.0)


def _case(defocus_um: float, d_phi: float, d_psi: float, shape: str = "gaussian", n_sub: int = 6):
    bench = small_bench(
        f'source.reticle_shape="{shape}"',
        "effects.vignetting=false",
        f"camera.defocus_um={defocus_um}",
        f"gimbal.offset_phi_arcsec={d_phi}",
        f"gimbal.offset_psi_arcsec={d_psi}",
    )
    frame = render_frame(bench)
    roi = frame.roi
    lay, src = layout(bench), CollimatedSource.from_bench(bench)
    ref = spot_image(
        bench.camera_model(),
        lay.pupil_radius_m,
        lay.C_PO_O @ lay.passport_normal_O,
        src.reticle,
        src.peak_radiance_W_m2_sr,
        (roi.x0, roi.y0, roi.width, roi.height),
        n_sub=n_sub,
    )
    got = centroid(frame.irradiance[roi.slices()], roi.x0, roi.y0)
    want = centroid(ref, roi.x0, roi.y0)
    return np.hypot(got[0] - want[0], got[1] - want[1]), frame


def test_position_over_the_field_at_three_defocus_values():
    errors, spots = [], []
    for defocus, (d_phi, d_psi) in itertools.product(DEFOCUS_UM, itertools.product(OFFSETS_ARCSEC, repeat=2)):
        err, frame = _case(defocus, d_phi, d_psi)
        errors.append(err)
        spots.append(frame.spots["main"])
    errors = np.array(errors)
    spots = np.array(spots)
    # The grid covers the field: spots reach within 25 px of every edge of the 160 px frame.
    assert spots.min() < 25 and spots.max() > 135
    assert errors.max() <= 0.005, f"worst {errors.max():.4f} px"
    assert np.sqrt(np.mean(errors**2)) <= 0.002, f"RMS {np.sqrt(np.mean(errors**2)):.4f} px"


@pytest.mark.parametrize("defocus_um", DEFOCUS_UM)
def test_position_of_the_default_pinhole(defocus_um):
    # A sharp-edged disk: its reference needs a finer quadrature in the pixel (32²; 16² is
    # still 0.005 px off at focus).
    err, _ = _case(defocus_um, 800.0, -800.0, shape="pinhole", n_sub=32)
    assert err <= 0.005


def test_sign_a_normal_tilted_towards_plus_X_PO_moves_the_spot_to_smaller_columns():
    bench = small_bench("effects.vignetting=false")
    geom, g0 = bench.geometry(), bench.gimbal_angles()
    base = render_frame(bench)
    n0 = geom.mirror_normal_PO(g0)
    # The φ, ψ offsets that tilt the normal by +300″ towards +X_PO (then +Y_PO), to first order.
    J = np.empty((2, 2))
    for k in range(2):
        d = [0.0, 0.0, 0.0]
        d[k] = ARCSEC
        J[:, k] = (geom.mirror_normal_PO(g0.offset(*d)) - n0)[:2] / ARCSEC
    for axis in (0, 1):
        want = np.zeros(2)
        want[axis] = 300 * ARCSEC
        d_phi, d_psi = np.linalg.solve(J, want)
        moved = render_frame(bench, g0.offset(d_phi, d_psi, 0.0))
        (x0, y0, _), (x1, y1, _) = (centroid(f.irradiance) for f in (base, moved))
        shift = (x1 - x0, y1 - y0)
        # METHOD.md §7: the return turns by 2ε towards +X_PO, the inverted image moves by −2fε.
        expect = -2 * 0.05 * 300 * ARCSEC / 13e-6
        assert shift[axis] == pytest.approx(expect, rel=0.01)
        assert abs(shift[1 - axis]) < 0.02
