"""The pupil function of a field point (optics/lens/pupil.py): its flux, its grid, its far field's sign.

optiland's FFT PSF checks the far field's figures (tests/optics/test_lens_optiland.py); here what
needs no other code: the flux of the full circle and its Fresnel loss against the traced spot's,
the grid refined where the wavefront is steep, and coma's shift of the PSF on the side of the traced
rays' centroid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import load_lens
from avubench.optics.lens.pupil import DIFFRACTION_REACH, pupil_function, working_f_number
from avubench.optics.lens.spot import spot
from avubench.scenes.farfield import pupil_far_field
from tests.optics.lens_reference import HALF_WIDTH_M, PITCH_M, WAVELENGTH_NM


def corner(lens) -> float:
    """The field slope (each axis) whose paraxial image is the default CCD's corner."""
    return HALF_WIDTH_M / paraxial_figures(lens, WAVELENGTH_NM).efl_m


def test_the_axis_pupil_is_the_full_circle_less_its_fresnel_loss():
    # On the axis the lit cells hold π N²/4 less the share the apertures stop (the traced spot's, 3 %
    # for the Cooke triplet; to the grid's edge cells, 2·10⁻³), and with Fresnel the flux falls by the
    # traced rays' mean throughput.
    lens = load_lens("cooke-triplet-50")
    bare = pupil_function(lens, (0.0, 0.0), WAVELENGTH_NM, fresnel=False)
    n = bare.field.shape[0]
    s = spot(lens, (0.0, 0.0), WAVELENGTH_NM, n_pupil=256)
    assert 0.01 < s.vignetted < 0.05
    assert bare.flux == pytest.approx(math.pi * n * n / 4.0 * (1.0 - s.vignetted), rel=2e-3)
    lossy = pupil_function(lens, (0.0, 0.0), WAVELENGTH_NM)
    assert lossy.flux / bare.flux == pytest.approx(float(np.mean(s.throughput)), rel=1e-3)
    assert lossy.flux < 0.9 * bare.flux
    # The far field's unit: λ times the working F-number (f/5 on the axis, the real marginal rays').
    assert bare.unit_m == pytest.approx(WAVELENGTH_NM * 1e-9 * 5.0, rel=0.01)


def test_a_steep_wavefront_gets_a_finer_grid():
    # The double Gauss's corner throws light some 85 units of λF off the chief ray (38 on the axis):
    # the grid is doubled from 128 until a cell turns the phase by at most a quarter wave, and no
    # further.
    lens = load_lens("double-gauss-50")
    for t, least in ((corner(lens), 64.0), (0.0, 32.0)):
        pf = pupil_function(lens, (t, t), WAVELENGTH_NM, n_grid=128)
        aberration = pf.reach_units - DIFFRACTION_REACH
        n = pf.field.shape[0]
        assert aberration > least and n > 128
        assert n >= 4 * aberration and n // 2 < 4 * aberration


@pytest.mark.parametrize("design", ["double-gauss-50", "cooke-triplet-50"])
@pytest.mark.parametrize("frac", [0.5, 1.0])
def test_coma_moves_the_psf_to_the_side_of_the_traced_rays(design, frac):
    # The far field's centroid (its whole table) is the rays' mean phase slope times λF_w (a theorem of
    # the Fourier transform); the traced spot's centroid is their mean landing. The entrance pupil's
    # grid mapped onto the image's directions by one scale (as optiland and Zemax take it), they
    # agree to 3–17 % of the shift off the chief ray, never with the opposite sign.
    lens = load_lens(design)
    par = paraxial_figures(lens, WAVELENGTH_NM)
    t = frac * corner(lens)
    pf = pupil_function(lens, (t, t), WAVELENGTH_NM, fresnel=False, par=par)
    ff = pupil_far_field(pf.field, pf.unit_m / PITCH_M, pf.flux, pf.reach_units, pf.subsample)
    s = spot(lens, (t, t), WAVELENGTH_NM, n_pupil=256, par=par)
    traced = [(c - o) / PITCH_M for c, o in zip(s.centroid_m, pf.centre_m[:2], strict=True)]
    for got, want in zip(ff.centroid_px(), traced, strict=True):
        assert abs(want) > 0.04
        assert got == pytest.approx(want, rel=0.2)


def test_a_dark_field_point_and_the_working_f_number():
    lens = load_lens("double-gauss-50")
    par = paraxial_figures(lens, WAVELENGTH_NM)
    with pytest.raises(ValueError, match=r"no ray passes .* the pupil is dark"):
        pupil_function(lens, (0.6, 0.6), WAVELENGTH_NM, par=par)
    # f/2 on the axis: the working F-number is the paraxial EFL / EPD within the spherical
    # aberration's 1 %, and grows off the axis as the cone narrows.
    on = working_f_number(lens, par, (0.0, 0.0), WAVELENGTH_NM)
    assert on == pytest.approx(par.efl_m / par.entrance_pupil_diameter_m, rel=0.01)
    assert working_f_number(lens, par, (corner(lens),) * 2, WAVELENGTH_NM) > on
