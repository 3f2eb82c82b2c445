"""Frames: seeds, ROI against full frame, units and metadata."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.scenes.render import render_frame, sampler_spp
from avubench.scenes.validate import centroid
from tests.scenes.conftest import small_bench


def test_same_seed_same_bytes_other_seed_other_noise():
    bench = small_bench()
    a, b = render_frame(*bench.render_inputs(), seed=11), render_frame(*bench.render_inputs(), seed=11)
    c = render_frame(*bench.render_inputs(), seed=12)
    assert a.irradiance.tobytes() == b.irradiance.tobytes()
    assert not np.array_equal(a.irradiance, c.irradiance)
    assert a.seed == 11 and c.seed == 12


def test_roi_frame_matches_the_full_frame():
    bench = small_bench("camera.width_px=48", "camera.height_px=40")
    roi, full = (
        render_frame(*bench.render_inputs(), spp=400),
        render_frame(*bench.render_inputs(), spp=400, full=True),
    )
    assert (full.roi.width, full.roi.height) == (48, 40)
    r = roi.roi
    assert r.width < 48 and r.height < 40
    # Nothing falls outside the ROI, and inside it both estimate the same irradiance.
    outside = full.irradiance.copy()
    outside[r.slices()] = 0
    assert outside.max() == 0.0
    a, b = roi.irradiance[r.slices()].sum(), full.irradiance[r.slices()].sum()
    assert a == pytest.approx(b, rel=0.01)


def test_irradiance_scale_is_the_beam_power_over_the_spot():
    # On axis at focus, a perfect mirror, no clipping: the pinhole's image holds the source's
    # power P spread over π(30 µm)², i.e. E = P / A inside the disk (which covers whole pixels).
    bench = small_bench("camera.defocus_um=0", "effects.reflectance=false", "effects.vignetting=false",
                        "mounting.alpha_arcsec=0", "mounting.gamma_arcsec=0",
                        "source.reticle_diameter_um=60")  # fmt: skip
    frame = render_frame(*bench.render_inputs())
    P = bench.source.power_nw * 1e-9
    E = P / (np.pi * (30e-6) ** 2)
    assert frame.irradiance.max() == pytest.approx(E, rel=0.01)
    assert frame.irradiance.sum() * (13e-6) ** 2 == pytest.approx(P, rel=2e-3)
    assert frame.irradiance.dtype == np.float32
    assert frame.metadata()["irradiance_unit"] == "W/m^2"


def test_orthogonal_sampler_takes_prime_squares():
    assert sampler_spp("orthogonal", 4489) == 4489 == 67**2
    assert sampler_spp("orthogonal", 1000) == 37**2
    assert sampler_spp("independent", 1000) == 1000


def test_a_spot_off_the_ccd_is_a_clear_error():
    bench = small_bench("gimbal.offset_phi_arcsec=20000")
    with pytest.raises(ValueError, match=r"is off the 160×160 CCD; render the full frame"):
        render_frame(*bench.render_inputs())


def test_the_scalar_fallback_renders_the_same_frame():
    # The fallback variant traces one sample at a time: a small spot, few samples.
    bench = small_bench(
        'source.reticle_shape="gaussian"', "effects.vignetting=false", "render.roi_margin_px=0"
    )
    scalar = render_frame(*bench.render_inputs(), variant="scalar_rgb", spp=16, seed=3)
    jit = render_frame(*bench.render_inputs(), spp=16, seed=3)
    assert scalar.variant == "scalar_rgb" and jit.variant != "scalar_rgb"
    (xs, ys, fs), (xj, yj, fj) = (centroid(f.irradiance) for f in (scalar, jit))
    assert np.hypot(xs - xj, ys - yj) < 0.02 and fs == pytest.approx(fj, rel=0.02)


@pytest.mark.slow  # the scalar variant traces the prescription one sample at a time: about 10 s
def test_the_scalar_fallback_renders_through_a_prescription():
    # numpy scalars once reached drjit's scalar select (a TypeError behind a lens).
    bench = load_bench("star-camera-real-objective", [
        "camera.width_px=64", "camera.height_px=64", 'source.reticle_shape="gaussian"',
        "effects.vignetting=false", "render.roi_margin_px=0",
    ])  # fmt: skip
    scalar = render_frame(*bench.render_inputs(), variant="scalar_rgb", spp=16, seed=3)
    jit = render_frame(*bench.render_inputs(), spp=16, seed=3)
    (xs, ys, fs), (xj, yj, fj) = (centroid(f.irradiance) for f in (scalar, jit))
    # 16 samples a pixel behind the double Gauss: about 0.03 px and 10 % of render noise apart
    assert np.hypot(xs - xj, ys - yj) < 0.1 and fs == pytest.approx(fj, rel=0.2)


@pytest.mark.slow  # an end-to-end job of 15–25 s on 2 cores: run by .ci/run's slow stage
def test_crosshair_reticle_images_as_a_cross_at_the_analytic_spot():
    from avubench.scenes.validate import position_error

    bench = small_bench('source.reticle_shape="crosshair"', "effects.vignetting=false", "camera.defocus_um=0")
    # Bars 0.77 px wide have sharp edges: the reference needs 48² points a pixel (16²: 0.02 px off).
    err, frame = position_error(*bench.render_inputs(), n_sub=48)
    assert err < 0.005
    img = frame.irradiance.astype(np.float64)
    x, y, total = centroid(img)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    # A cross of 120 × 10 µm bars: long in both axes alike, and a hole in each quadrant.
    sxx = (img * (cols - x) ** 2).sum() / total
    syy = (img * (rows - y) ** 2).sum() / total
    assert sxx == pytest.approx(syy, rel=0.05) and sxx > 2.0
    assert img[round(y) + 3, round(x) + 3] == 0.0 and img[round(y), round(x) + 3] > 0.0
