"""The footprint path (issue 12, item 6): only the bounces and the pixels the spots need."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from avubench.scenes.layout import layout
from avubench.scenes.render import footprint_corners, render_frame, spot_radius_px
from avubench.scenes.source import CollimatedSource
from avubench.scenes.validate import centroid
from tests.scenes.conftest import small_bench


def _frames(*overrides: str, spp: int = 4489):
    inst, s = small_bench("gimbal.offset_phi_arcsec=600", *overrides).render_inputs()
    return (
        inst,
        s,
        {tr: render_frame(inst, dataclasses.replace(s, trace=tr), spp=spp) for tr in ("roi", "footprint")},
    )


def test_one_bounce_is_exact_for_a_first_surface_mirror():
    inst, s = small_bench("gimbal.offset_phi_arcsec=600").render_inputs()
    one, eight = (
        render_frame(inst, dataclasses.replace(s, trace="roi", max_bounces=b), spp=400) for b in (1, 8)
    )
    assert one.irradiance.tobytes() == eight.irradiance.tobytes()


def _lit_outside_footprint(frame, inst) -> tuple[int, int, int]:
    """(lit pixels, pixels in the footprint, lit pixels outside it) of a region-of-interest frame."""
    radius = spot_radius_px(inst, layout(inst), CollimatedSource.of(inst), frame.spots)
    cx, cy = footprint_corners(frame.roi, frame.spots, radius, 1)
    mask = np.zeros(frame.irradiance.shape, dtype=bool)
    mask[(cy + 0.5).astype(int), (cx + 0.5).astype(int)] = True
    lit = frame.irradiance > 0
    return int(lit.sum()), int(mask.sum()), int(lit[~mask].sum())


def test_the_footprint_holds_every_lit_pixel_and_the_same_spot():
    inst, s, f = _frames()
    whole, new = f["roi"], f["footprint"]
    lit, inside, outside = _lit_outside_footprint(whole, inst)
    assert lit > 5 and outside == 0
    assert inside < 0.3 * whole.roi.size  # the point: most of the ROI is not traced
    a, b = centroid(whole.irradiance), centroid(new.irradiance)
    assert b[2] == pytest.approx(a[2], rel=3e-3)  # flux, within render noise
    assert np.hypot(a[0] - b[0], a[1] - b[1]) < 0.012  # 67² samples: about 0.003 px of noise each
    assert new.irradiance.tobytes() == render_frame(inst, s, spp=4489).irradiance.tobytes()  # seeded


def test_the_tight_footprint_holds_a_field_edge_spot():
    # 5.3° off the axis (355 px on the default 1024² CCD, the pupil not clipped): the
    # reticle's image stretches by 1/cos²θ, the footprint by 1/cos³θ.
    inst, s = small_bench(
        "camera.width_px=1024",
        "camera.height_px=1024",
        "gimbal.offset_phi_arcsec=12000",
        "effects.vignetting=false",
    ).render_inputs()
    whole = render_frame(inst, dataclasses.replace(s, trace="roi"), spp=400)
    assert np.hypot(*np.subtract(whole.spots["main"], inst.camera.c_px)) > 300
    lit, inside, outside = _lit_outside_footprint(whole, inst)
    assert lit > 5 and outside == 0 and inside < 0.3 * whole.roi.size


def test_a_second_surface_mirror_keeps_its_ghosts():
    _, _, f = _frames("effects.second_surface=true", "mirror.wedge_arcsec=600", spp=1681)
    for name in ("ghost", "ghost2"):
        x, y = f["roi"].spots[name]
        win = (slice(round(y) - 3, round(y) + 4), slice(round(x) - 3, round(x) + 4))
        a, b = f["roi"].irradiance[win].sum(), f["footprint"].irradiance[win].sum()
        # Each sample picks the front face's reflection or refraction: at 41² samples a ghost's
        # flux is noisy to about 3 % (a ghost left out of the footprint would be 0).
        assert a > 0 and b == pytest.approx(a, rel=0.12)
