"""The wavefront error against closed forms: a perfect lens has none; defocus δ gives δ(1 − cos u)."""

from __future__ import annotations

import math

import numpy as np

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.glass import refractive_index
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import load_lens, parse_lens
from avubench.optics.lens.spot import launch, pupil_grid
from avubench.optics.lens.trace import trace
from avubench.optics.lens.wavefront import wavefront

W = 650.0


def _perfect():
    # Flat towards the beam, a hyperboloid of conic −n² into air: a Cartesian surface, no aberration.
    n = refractive_index("N-BK7", W)
    return parse_lens({"name": "plano-hyperbolic", "surface": [
        {"radius_mm": math.inf, "thickness_mm": 5.0, "glass": "N-BK7", "semi_diameter_mm": 12.0,
         "stop": True},
        {"radius_mm": -30.0, "thickness_mm": 50.0, "glass": "air", "semi_diameter_mm": 12.0, "conic": -n * n},
    ]})  # fmt: skip


def test_a_perfect_lens_has_a_flat_wavefront_and_defocus_adds_delta_one_minus_cos_u():
    lens = _perfect()
    assert np.nanmax(np.abs(wavefront(lens, (0.0, 0.0), W, n_pupil=21).opd_waves)) < 1e-9
    delta = 20e-6
    w = wavefront(lens, (0.0, 0.0), W, n_pupil=21, defocus_m=delta)
    par = paraxial_figures(lens, W)
    px, py = pupil_grid(21)
    cos_u = trace(lens, launch(par, (0.0, 0.0), px, py), W, xp=NUMPY).dz
    expected = delta * (1.0 - cos_u) / (W * 1e-9)  # waves; exact to first order in δ/R
    assert np.max(expected) > 0.5
    assert np.max(np.abs(w.opd_waves - expected)) < 1e-3 * np.max(expected)
    assert w.rms_waves > 0.1 and w.peak_to_valley_waves > 0.5


def test_the_reference_sphere_is_centred_on_the_chief_ray_image_and_through_the_exit_pupil():
    lens = load_lens("double-gauss-50")
    par = paraxial_figures(lens, W)
    w = wavefront(lens, (0.1, 0.0), W, n_pupil=16, par=par)
    xp_z = lens.track_m + par.exit_pupil_z_m
    cx, cy, cz = w.centre_m
    assert cz == lens.track_m + par.bfl_m and abs(cy) < 1e-15 and cx > 4e-3
    assert w.radius_m == math.sqrt(cx * cx + (cz - xp_z) ** 2)
    # The chief ray itself has zero OPD: the pupil point nearest it has nearly none.
    assert np.nanmin(np.abs(w.opd_waves)) < 0.05
