"""Paraxial figures, real rays and Fresnel losses against closed forms; one code on numpy and drjit."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.fresnel import MGF2_QUARTER_WAVE, transmittance
from avubench.optics.lens.glass import refractive_index
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import load_lens, parse_lens
from avubench.optics.lens.spot import launch, polychromatic_spot, pupil_grid, spot
from avubench.optics.lens.trace import Rays, to_plane, trace
from avubench.scenes.variant import autodiff_backend

W = 650.0


def _singlet(r1: float, r2: float, t: float, sd: float = 10.0, conic2: float = 0.0, asph2=()) -> object:
    return parse_lens({"name": "singlet", "surface": [
        {"radius_mm": r1, "thickness_mm": t, "glass": "N-BK7", "semi_diameter_mm": sd, "stop": True},
        {"radius_mm": r2, "thickness_mm": 50.0, "glass": "air", "semi_diameter_mm": sd, "conic": conic2,
         "aspheric": list(asph2)},
    ]})  # fmt: skip


def test_a_thick_singlet_has_the_lensmakers_focal_lengths_and_its_stop_as_pupil():
    r1, r2, t = 60.0, -80.0, 6.0
    n = refractive_index("N-BK7", W)
    c1, c2, tm = 1 / r1, 1 / r2, t
    phi = (n - 1) * (c1 - c2 + (n - 1) * tm * c1 * c2 / n)
    p = paraxial_figures(_singlet(r1, r2, t), W)
    assert p.efl_m * 1e3 == pytest.approx(1 / phi, rel=1e-12)
    assert p.bfl_m * 1e3 == pytest.approx((1 - (n - 1) * tm * c1 / n) / phi, rel=1e-12)
    assert p.ffl_m * 1e3 == pytest.approx((1 + (n - 1) * tm * c2 / n) / phi, rel=1e-12)
    assert p.entrance_pupil_z_m == pytest.approx(0.0, abs=1e-15)
    assert p.entrance_pupil_diameter_m == pytest.approx(20e-3, rel=1e-12)
    assert p.f_number == pytest.approx(p.efl_m / 20e-3, rel=1e-12)


def test_a_plano_hyperbolic_lens_focuses_a_collimated_beam_perfectly():
    # Flat towards the beam, a hyperboloid of conic −n² into air: a Cartesian surface, no aberration.
    n = refractive_index("N-BK7", W)
    R = -30.0
    lens = _singlet(math.inf, R, 5.0, sd=12.0, conic2=-n * n)
    s = spot(lens, (0.0, 0.0), W, n_pupil=41)
    assert s.image_z_m - lens.track_m == pytest.approx(-R / (n - 1) * 1e-3, rel=1e-12)
    assert s.rms_radius_m < 1e-12
    # The same surface as a sphere has spherical aberration of microns.
    assert spot(_singlet(math.inf, R, 5.0, sd=12.0), (0.0, 0.0), W, n_pupil=41).rms_radius_m > 1e-6


def test_rays_land_on_an_even_asphere_and_obey_snell():
    lens = _singlet(40.0, -50.0, 5.0, sd=9.0, conic2=-2.0, asph2=(2e-5, -3e-8, 1e-10))
    par = paraxial_figures(lens, W)
    px, py = pupil_grid(15)
    rec: list[Rays] = []
    out = trace(lens, launch(par, (0.05, -0.03), px, py), W, xp=NUMPY, record=rec)
    s = lens.surfaces[1]
    r2 = out.x**2 + out.y**2
    assert np.max(np.abs(out.z - lens.vertices_m[1] - s.sag(r2))) < 1e-15
    # Snell: n1 (d1 × N) = n2 (d2 × N) with the surface normal N at the hit.
    sp = s.sag_slope(r2)
    N = np.stack([-2 * out.x * sp, -2 * out.y * sp, np.ones_like(sp)])
    N /= np.linalg.norm(N, axis=0)
    d1 = np.stack([rec[0].dx, rec[0].dy, rec[0].dz])
    d2 = np.stack([out.dx, out.dy, out.dz])
    n = refractive_index("N-BK7", W)
    assert np.max(np.abs(n * np.cross(d1, N, axis=0) - np.cross(d2, N, axis=0))) < 1e-14
    assert np.max(np.abs(np.linalg.norm(d2, axis=0) - 1.0)) < 1e-14


def test_a_reverse_trace_retraces_the_forward_ray():
    lens = load_lens("double-gauss-50")
    par = paraxial_figures(lens, W)
    fwd = to_plane(trace(lens, launch(par, (0.1, 0.05), np.array([0.3, -0.5]), np.array([0.2, 0.6])), W,
                         xp=NUMPY), lens.track_m + par.bfl_m)  # fmt: skip
    back = Rays(fwd.x, fwd.y, fwd.z, -fwd.dx, -fwd.dy, -fwd.dz, fwd.alive, np.ones(2), np.zeros(2))
    ret = to_plane(trace(lens, back, W, xp=NUMPY, reverse=True), -0.01)
    assert np.allclose(-ret.dx, 0.1 / math.sqrt(1.0125), atol=1e-13)
    assert np.allclose(-ret.dy, 0.05 / math.sqrt(1.0125), atol=1e-13)
    assert np.all(ret.alive)
    assert np.allclose(ret.throughput, fwd.throughput, rtol=1e-12)


def test_fresnel_transmittance_at_normal_incidence_uncoated_and_coated():
    n = 1.5168
    assert transmittance(1.0, n, 1.0, 1.0, NUMPY) == pytest.approx(1 - ((n - 1) / (n + 1)) ** 2, rel=1e-14)
    # A quarter wave of MgF₂ at its design wavelength: R = ((n₀n₂ − n_f²)/(n₀n₂ + n_f²))².
    nf = MGF2_QUARTER_WAVE.index
    r = ((n - nf * nf) / (n + nf * nf)) ** 2
    assert transmittance(1.0, n, 1.0, 1.0, NUMPY, MGF2_QUARTER_WAVE, 550.0) == pytest.approx(1 - r, rel=1e-12)
    # Off its design wavelength the film reflects more; glass to air is symmetric at normal incidence.
    assert transmittance(1.0, n, 1.0, 1.0, NUMPY, MGF2_QUARTER_WAVE, 800.0) < 1 - r
    assert transmittance(n, 1.0, 1.0, 1.0, NUMPY) == pytest.approx(transmittance(1.0, n, 1.0, 1.0, NUMPY))


def test_the_axial_ray_loses_the_product_of_the_normal_incidence_reflections():
    lens = load_lens("double-gauss-50")
    par = paraxial_figures(lens, W)
    n = lens.indices(W)
    pairs = list(itertools.pairwise(n))
    bare = math.prod(1 - ((b - a) / (b + a)) ** 2 for a, b in pairs)
    nf, cos2d = MGF2_QUARTER_WAVE.index, math.cos(4 * math.pi * MGF2_QUARTER_WAVE.thickness_nm * 1.38 / W)
    coated = 1.0
    for a, b in pairs:
        if (a == 1.0) != (b == 1.0):  # glass-to-air: the film; cemented: bare
            r1, r2 = (a - nf) / (a + nf), (nf - b) / (nf + b)
            coated *= 1 - (r1 * r1 + r2 * r2 + 2 * r1 * r2 * cos2d) / (
                1 + r1 * r1 * r2 * r2 + 2 * r1 * r2 * cos2d
            )
        else:
            coated *= 1 - ((b - a) / (b + a)) ** 2
    ray = launch(par, (0.0, 0.0), np.zeros(1), np.zeros(1))
    assert trace(lens, ray, W, xp=NUMPY).throughput[0] == pytest.approx(bare, rel=1e-13)
    assert trace(lens, ray, W, xp=NUMPY, coating=MGF2_QUARTER_WAVE).throughput[0] == pytest.approx(
        coated, rel=1e-13
    )
    assert 0.5 < bare < coated < 1.0


BACKEND = autodiff_backend()


@pytest.mark.skipif(BACKEND is None, reason="no drjit backend (no usable libLLVM)")
def test_the_one_code_runs_on_drjit_arrays_as_on_numpy():
    import importlib

    mod = importlib.import_module(BACKEND)
    lens = _singlet(40.0, -50.0, 5.0, sd=9.0, conic2=-2.0, asph2=(2e-5, -3e-8))
    par = paraxial_figures(lens, W)
    px, py = pupil_grid(9)
    a = launch(par, (0.05, -0.03), px, py)
    b = Rays(*(mod.Float64(v) for v in (a.x, a.y, a.z, a.dx, a.dy, a.dz)), mod.Bool(a.alive),
             mod.Float64(a.throughput), mod.Float64(a.opl))  # fmt: skip
    wl = mod.Float64(np.full(len(px), W))
    ra = trace(lens, a, W, xp=NUMPY)
    rb = trace(lens, b, wl)
    for k in ("x", "y", "z", "dx", "dy", "dz", "throughput", "opl"):
        assert np.allclose(np.asarray(getattr(rb, k)), getattr(ra, k), rtol=0, atol=1e-15), k
    assert np.array_equal(np.asarray(rb.alive), ra.alive)


def test_a_polychromatic_spot_weighs_its_wavelengths_on_the_design_image_plane():
    lens = load_lens("double-gauss-50")
    t = (0.0, 0.1)
    one = polychromatic_spot(lens, t, [650.0], [3.0], 650.0, n_pupil=24)
    assert one.weights == (1.0,) and one.centroid_m == spot(lens, t, 650.0, n_pupil=24).centroid_m
    two = polychromatic_spot(lens, t, [600.0, 700.0], [1.0, 3.0], 650.0, n_pupil=24)
    (s6, s7), (c6, c7) = two.spots, (two.spots[0].centroid_m[1], two.spots[1].centroid_m[1])
    # Both on the 650 nm image plane, the indices each wavelength's: lateral colour, and the mean 1:3.
    assert s6.image_z_m == s7.image_z_m == one.spots[0].image_z_m and c6 != c7
    assert two.centroid_m[1] == pytest.approx(0.25 * c6 + 0.75 * c7, abs=1e-15)
    assert two.lateral_colour_m[1] == pytest.approx(c7 - c6, abs=1e-15)
    with pytest.raises(ValueError, match="weights"):
        polychromatic_spot(lens, t, [600.0, 700.0], [1.0], 650.0)
