"""The rendered spot sits where the analytic model puts it, across the field and in defocus.

Like is compared with like (:func:`scenes.validate.position_error`): the render's centroid
against the centroid, in the same window, of the analytic spot's pixel-integrated image,
which carries the same S-curve bias of pixelation and the same pupil weighting of a
defocused spot. The grid's source is the Gaussian diffuser spot (σ = 10 µm = 0.77 px), for
which that image is exact to far below the tolerance; vignetting is off, since the analytic
model has none.
"""

from __future__ import annotations

import numpy as np
import pytest

from avubench.optics.units import ARCSEC
from avubench.scenes.render import render_frame
from avubench.scenes.validate import POSITION_GRID, centroid, position_error, position_grid
from tests.scenes.conftest import small_bench


@pytest.mark.slow
def test_position_over_the_field_at_three_defocus_values():
    grid = position_grid(*small_bench().render_inputs())
    spots = np.array([c["spot_px"] for c in grid["cases"]])
    assert len(grid["cases"]) == 75 and len(POSITION_GRID["defocus_um"]) == 3
    # The grid covers the field: spots reach within 25 px of every edge of the 160 px frame.
    assert spots.min() < 25 and spots.max() > 135
    assert grid["max_px"] <= 0.005, f"worst {grid['max_px']:.4f} px"
    assert grid["rms_px"] <= 0.002, f"RMS {grid['rms_px']:.4f} px"


@pytest.mark.parametrize("defocus_um", POSITION_GRID["defocus_um"])
def test_position_of_the_default_pinhole(defocus_um):
    # A sharp-edged disk: its reference needs a finer quadrature in the pixel (32²; 16² is
    # still 0.005 px off at focus). Its render noise at 67² samples a pixel is about 0.003 px;
    # tracing only the lit pixels makes 4 × the samples cheap: 134², about 0.0015 px.
    bench = small_bench(
        "render.spp=17956",
        "effects.vignetting=false",
        f"camera.defocus_um={defocus_um}",
        "gimbal.offset_phi_arcsec=800",
        "gimbal.offset_psi_arcsec=-800",
    )
    err, _ = position_error(*bench.render_inputs(), n_sub=32)
    assert err <= 0.005


def test_sign_a_normal_tilted_towards_plus_X_PO_moves_the_spot_to_smaller_columns():
    bench = small_bench("effects.vignetting=false")
    geom, g0 = bench.geometry(), bench.gimbal_angles()
    base = render_frame(*bench.render_inputs())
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
        moved = render_frame(*bench.render_inputs(), g0.offset(d_phi, d_psi, 0.0))
        (x0, y0, _), (x1, y1, _) = (centroid(f.irradiance) for f in (base, moved))
        shift = (x1 - x0, y1 - y0)
        # METHOD.md §7: the return turns by 2ε towards +X_PO, the inverted image moves by −2fε.
        expect = -2 * 0.05 * 300 * ARCSEC / 13e-6
        assert shift[axis] == pytest.approx(expect, rel=0.01)
        assert abs(shift[1 - axis]) < 0.02
