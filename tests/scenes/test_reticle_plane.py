"""Where the reticle sits (issue 12, item 4): both planes against the analytic lit-pupil centroid."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.optics.thinlens import conjugate_reticle_distance
from avubench.scenes.lit import vignetting_shift_px
from avubench.scenes.render import render_frame
from avubench.scenes.validate import centroid
from tests.scenes.conftest import small_bench

#: A strongly sheared return (3000″ off the design attitude, 200 µm of defocus) and a smooth
#: reticle (a Gaussian spot, its image σ ≈ 0.6 px, so that a sharp image's pixel phase biases
#: no centroid).
SHEARED = [
    "gimbal.offset_phi_arcsec=3000",
    "camera.defocus_um=200",
    "source.reticle_shape=gaussian",
    "source.reticle_sigma_um=8",
    "render.spp=1681",
]


def offsets(plane: str, *extra: str) -> tuple[dict[bool, np.ndarray], dict[bool, object]]:
    """The render's centroid minus the chief ray's spot (px), and the instrument, vignetting on and off."""
    out, insts = {}, {}
    for vig in (True, False):
        inst, s = small_bench(
            *SHEARED, f"source.reticle_plane={plane}", f"effects.vignetting={str(vig).lower()}", *extra
        ).render_inputs()
        f = render_frame(inst, s)
        x, y, _ = centroid(f.irradiance)
        out[vig], insts[vig] = np.subtract((x, y), f.spots["main"]), inst
    return out, insts


def test_the_conjugate_plane_mirrors_the_focal_plane():
    f, zi = 0.05, 0.05 + 200e-6
    assert conjugate_reticle_distance(f, f, 0.5) == f  # in focus: the focal plane
    # Mirror at the lens: 1/z_r + 1/z_i = 2/f; far: the return's vergence changes the plane.
    assert conjugate_reticle_distance(f, zi, 0.0) == pytest.approx(1.0 / (2.0 / f - 1.0 / zi), rel=1e-12)
    assert conjugate_reticle_distance(f, zi, 0.0) == pytest.approx(f - 200e-6, abs=2e-6)
    assert conjugate_reticle_distance(f, zi, 1.0) < conjugate_reticle_distance(f, zi, 0.0)


def test_focal_reticle_vignetting_moves_the_centroid_as_the_lit_pupil_says():
    # 199² samples a pixel: the centroid's render noise is about 0.0015 px (seeds 1–3 scatter by
    # that), under a fifth of the 1 % asked of the 0.92 px shift.
    off, inst = offsets("focal", "render.spp=39601")
    shift = {vig: np.array(vignetting_shift_px(inst[vig])) for vig in (True, False)}
    assert np.hypot(*shift[True]) > 0.8  # a large bias, to tell the two planes apart
    # The render carries the beam's profile as the analytic model weights it: the clipped return's
    # shift to 1 %, and unclipped, the sheared profile's own (0.10 px here) to the render's noise.
    assert np.hypot(*(off[True] - shift[True])) < 0.01 * np.hypot(*shift[True])
    assert np.hypot(*shift[False]) > 0.05 and np.hypot(*(off[False] - shift[False])) < 0.005


def test_conjugate_reticle_return_is_sharp_and_unbiased_by_vignetting():
    off, inst = offsets("ccd_conjugate")
    shift = np.array(vignetting_shift_px(inst[True]))  # k·h: the chief ray's re-entry, clipped or not
    assert np.hypot(*(off[False] - shift)) < 0.003
    # The clipping weights the reticle's points a little differently: about 1 % of the focal bias.
    assert np.hypot(*(off[True] - off[False])) < 0.01


def _second_moment(img: np.ndarray) -> float:
    x, y, total = centroid(img)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    return float((img * ((cols - x) ** 2 + (rows - y) ** 2)).sum() / total)


def test_conjugate_reticle_return_is_as_sharp_as_in_focus():
    # A wider spot (image σ ≈ 1.5 px) here: the pixels' phase changes no second moment.
    common = [*SHEARED, "effects.vignetting=false", "source.reticle_sigma_um=20"]
    conj = small_bench(*common, "source.reticle_plane=ccd_conjugate").render_inputs()
    focus = small_bench(*common, "effects.defocus=false").render_inputs()
    blurred = small_bench(*common).render_inputs()
    m = [_second_moment(render_frame(*b).irradiance) for b in (conj, focus, blurred)]
    # The reticle's image scales by M = (z_i/z_r)·D/(D + d): the lens puts it virtually
    # D = 1/(1/z_r − 1/f) before itself (12.5 m here), the return comes back from D + d.
    inst = conj[0]
    cam = inst.camera
    f, zi = cam.focal_length_m, cam.image_distance_m
    d = 2.0 * inst.mirror.distance_m
    zr = conjugate_reticle_distance(f, zi, d)
    D = 1.0 / (1.0 / zr - 1.0 / f)
    M = zi / zr * D / (D + d)
    box = 1.0 / 6.0  # the pixels' own second moment
    assert m[0] - box == pytest.approx(M * M * (m[1] - box), rel=0.01) and m[2] > 2 * m[1]
