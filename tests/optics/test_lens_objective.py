"""A prescription placed in the ПО (:mod:`avubench.optics.lens.objective`): planes, frames, étendue."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.objective import Objective, conjugate_reticle_offset
from avubench.optics.lens.prescription import load_lens
from avubench.optics.thinlens import conjugate_reticle_distance

LENS = load_lens("double-gauss-50")


def test_the_planes_sit_at_the_back_focal_distance():
    ob = Objective(LENS, 650.0, defocus_m=25e-6, reticle_offset_m=-10e-6)
    par = ob.paraxial
    assert ob.focal_plane_z_m == pytest.approx(LENS.track_m + par.bfl_m, abs=1e-15)
    assert ob.image_z_m - ob.focal_plane_z_m == pytest.approx(25e-6, abs=1e-15)
    assert ob.reticle_z_m - ob.focal_plane_z_m == pytest.approx(-10e-6, abs=1e-15)
    # The ПО frame's origin is the entrance pupil; its +Z looks at the object.
    assert ob.po_point(0.0, 0.0, ob.entrance_pupil_z_m) == (0.0, 0.0, 0.0)
    assert (
        ob.po_point(1.0, 2.0, 0.0)[2] == pytest.approx(par.entrance_pupil_z_m)
        and ob.po_direction(0, 0, 1)[2] < 0
    )


@pytest.mark.parametrize("defocus_m", [25e-6, -40e-6, 0.0])
def test_the_conjugate_reticle_is_the_thin_lenss_for_a_lens_of_no_thickness(defocus_m):
    f, path = 0.05, 0.5  # the thin lens: its front focus f ahead, the mirror at path / 2
    z = conjugate_reticle_distance(f, f + defocus_m, path)
    assert f + conjugate_reticle_offset(f, defocus_m, path / 2 - f) == pytest.approx(z, rel=1e-12)


def test_the_etendue_is_the_mean_weight_of_uniform_rays():
    # The quadrature against plain Monte Carlo over the sampling disk, at the axis and off it.
    ob = Objective(LENS, 650.0, defocus_m=25e-6)
    rng = np.random.default_rng(3)
    n = 400_000
    for px, py in ((0.0, 0.0), (1.5e-3, -1.0e-3)):
        rs = ob.sample_radius_m(math.hypot(px, py))
        r, ph = rs * np.sqrt(rng.random(n)), 2.0 * np.pi * rng.random(n)
        rays, g = ob.reverse(NUMPY, px, py, ob.image_z_m, r * np.cos(ph), r * np.sin(ph))
        for power in (0, 1, 2):
            w = np.where(rays.alive, math.pi * rs * rs * g * rays.throughput**power, 0.0)
            sigma = w.std() / math.sqrt(n)
            assert ob.etendue(ob.image_z_m, px, py, power=power) == pytest.approx(w.mean(), abs=4 * sigma)
    # On the axis, about π (D/2f)² (the sine condition), less the uncoated surfaces' losses.
    par = ob.paraxial
    cone = math.pi * (par.entrance_pupil_diameter_m / (2.0 * par.efl_m)) ** 2
    assert ob.etendue(ob.focal_plane_z_m, power=0) == pytest.approx(cone, rel=0.03)
    assert 0.55 < ob.etendue(ob.focal_plane_z_m) / ob.etendue(ob.focal_plane_z_m, power=0) < 0.65


def test_no_ray_beyond_the_sampling_disk_passes_the_lens():
    ob = Objective(LENS, 650.0, defocus_m=25e-6)
    h = 0.5 * 1024 * 13e-6 * math.sqrt(2.0)  # the default CCD's corner
    rs = ob.sample_radius_m(h)
    phi = np.linspace(0.0, 2.0 * np.pi, 721)
    for px, py in ((0.0, 0.0), (h, 0.0), (0.0, -h), (h / math.sqrt(2.0), h / math.sqrt(2.0))):
        for r in (rs * 1.0001, rs * 1.05, rs * 1.3):
            rays, _ = ob.reverse(NUMPY, px, py, ob.image_z_m, r * np.cos(phi), r * np.sin(phi))
            assert not rays.alive.any()
    # ... while the disk is not needlessly wide: from the axis, rays through 0.8 of its radius pass.
    rays, _ = ob.reverse(NUMPY, 0.0, 0.0, ob.image_z_m, 0.8 * rs * np.cos(phi), 0.8 * rs * np.sin(phi))
    assert rays.alive.all()
