"""A legacy stand's star imaged through the bench's real objective (``camera.objective``): where
the prescription puts the star's light (the traced centre of light of
:func:`avubench.optics.lens.spot.spot`), against the thin reference of the same EFL and pupil."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.optics.lens.spot import spot
from avubench.scenes.objective import objective_of
from avubench.scenes.star import render_star

LENS_BENCH = "benches/star-camera-real-objective.toml"
#: The CCD's corner region (1024² CCD, centre 511.5 px): 500 px from the axis on each axis, the
#: star's ROI still inside the frame; and the middle of the right edge.
CORNER, EDGE = (1011.5, 1011.5), (1011.5, 511.5)
SEEDS = (1, 2, 3)


def _centre_of_light_px(bench, pixel: tuple[float, float], seed: int) -> np.ndarray:
    """The rendered star's irradiance-weighted centre (x, y px; columns, rows, pixel centres at
    integers) for the star whose thin-lens image is at ``pixel``."""
    inst = bench.instrument()
    s = inst.camera.pixel_to_direction(np.asarray(pixel, dtype=float))
    lg = bench.legacy
    frame = render_star(inst, bench.render_settings(), s, lg.star_irradiance_nw_per_m2 * 1e-9,
                        lg.star_radius_arcsec, seed)  # fmt: skip
    im = frame.irradiance.astype(float)
    rows, cols = np.indices(im.shape)
    return np.array([(im * cols).sum(), (im * rows).sum()]) / im.sum()


def _traced_shift_px(bench, pixel: tuple[float, float]) -> np.ndarray:
    """Where the prescription puts the star's light off the thin lens's image at ``pixel``, px: the
    spot diagram's centre of light (uniform radiance over the entrance pupil, Fresnel-weighted,
    vignetted, on the defocused CCD) minus ``image distance · t`` (the thin lens's image, the
    same CCD distance behind the lens of the same EFL)."""
    inst = bench.instrument()
    cam, ob = inst.camera, objective_of(inst)
    u = cam.pixel_to_direction(np.asarray(pixel, dtype=float))
    t = np.array([-u[0] / u[2], -u[1] / u[2]])
    s = spot(ob.lens, tuple(t), ob.wavelength_nm, defocus_m=ob.defocus_m, par=ob.paraxial)
    # The lens frame's x, y run along the CCD's columns and rows: image offset +z_i·t is pixel +Δ.
    assert np.allclose((np.asarray(pixel) - 511.5), cam.image_distance_m * t / cam.pixel_pitch_m)
    return (np.asarray(s.centre_of_light_m) - cam.image_distance_m * t) / cam.pixel_pitch_m


@pytest.mark.parametrize("pixel", [CORNER, EDGE])
def test_the_objective_moves_a_star_where_its_trace_puts_the_light(pixel):
    lens = load_bench(LENS_BENCH)
    thin = lens.thin_reference()
    traced = _traced_shift_px(lens, pixel)
    # Barrel distortion (LENS.md's field map: 1.06 px per axis inside at the very corner) with the
    # defocused CCD's share: the light lands inside the thin image, ~1.35 px per axis here, 0.6 px
    # at the middle of the edge, and not at all across it.
    radial = (np.asarray(pixel) - 511.5) / np.hypot(*(np.asarray(pixel) - 511.5))
    assert traced @ radial < -0.5 and abs(traced[0] * radial[1] - traced[1] * radial[0]) < 1e-9
    lens_c = np.mean([_centre_of_light_px(lens, pixel, s) for s in SEEDS], axis=0)
    thin_c = np.mean([_centre_of_light_px(thin, pixel, s) for s in SEEDS], axis=0)
    # The render's centre-of-light noise at 8464 spp: ~0.04 px (thin), ~0.08 px (lens: a wider spot)
    # per seed, so ≤ 0.05 px for the mean of three; 0.2 px is four of those.
    assert thin_c == pytest.approx(np.asarray(pixel), abs=0.1)
    assert lens_c - np.asarray(pixel) == pytest.approx(traced, abs=0.2)
    assert np.hypot(*(lens_c - thin_c)) > 0.4  # the lens, not the thin reference, shaped the image
