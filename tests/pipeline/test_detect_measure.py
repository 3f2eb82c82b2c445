"""Finding the right spot, flags, and the whole pipeline on rendered frames."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.pipeline.background import Background, estimate_background
from avubench.pipeline.detect import choose_spot, find_candidates
from avubench.pipeline.measure import measure
from avubench.pipeline.psf import gaussian_pixels
from avubench.scenes.detector import detect_frame
from avubench.scenes.render import render_frame

SMALL = ["camera.width_px=128", "camera.height_px=128", "render.spp=1369"]


def _synthetic(rng):
    y, x = np.mgrid[0:128, 0:128].astype(float)
    img = gaussian_pixels(x, y, 60.3, 70.7, 1.2, 1e5, 100.0)
    img += gaussian_pixels(x, y, 75.1, 64.2, 1.2, 4e3, 0.0)  # a 4 % ghost
    for k in range(10):  # ten hot pixels, brighter than the spot's peak, spread over the frame
        img[10 + 11 * k, 5 + 12 * k] += 6000.0
    return rng.poisson(img).astype(float)


def test_detection_picks_the_spot_over_a_ghost_and_hot_pixels():
    img = _synthetic(np.random.default_rng(3))
    bg = estimate_background(img)
    assert bg.level == pytest.approx(100, abs=2) and bg.sigma == pytest.approx(10, rel=0.1)
    cands = find_candidates(img, bg)
    assert len(cands) >= 12  # the spot, the ghost, the hot pixels
    for expected in (None, (60.0, 70.0), (75.0, 64.0)):
        spot, notes = choose_spot(cands, expected)
        assert spot is not None and abs(spot.x - 60.3) < 0.3 and abs(spot.y - 70.7) < 0.3, expected
        assert "hot_pixels_rejected:10" in notes and "faint_candidates_rejected:1" in notes


def test_pipeline_on_a_rendered_second_surface_frame_with_hot_pixels():
    # A 300″ wedge puts the 5 % front ghost and the 3.7 % inner ghost 17 px from the spot;
    # the detector adds its 10 hot pixels, smear, dark current and noise.
    bench = load_bench(overrides=[*SMALL, "effects.second_surface=true", "mirror.wedge_arcsec=300"])
    frame = render_frame(*bench.render_inputs())
    dn = detect_frame(bench.instrument(), frame.irradiance, frame.seed).dn
    truth = frame.spots["main"]
    for expected in (truth, None):
        m = measure(dn, bench.instrument(), "mle", expected)
        assert np.hypot(m.centroid.x - truth[0], m.centroid.y - truth[1]) < 0.05
        assert any(n.startswith("hot_pixels_rejected:") for n in m.notes)
        assert not {"no_spot", "saturated", "truncated"} & set(m.flags)
    # α, γ from the measured spot, by the exact solver, within a few tenths of an arcsecond.
    sol = m.solution.solutions["exact"]
    assert abs(sol.alpha_error_arcsec) < 1.0 and abs(sol.gamma_error_arcsec) < 1.0


def test_flags_for_a_saturated_and_a_truncated_spot():
    bright = load_bench(overrides=[*SMALL, "sensor.exposure_ms=200"])
    frame = render_frame(*bright.render_inputs())
    m = measure(detect_frame(bright.instrument(), frame.irradiance, 1).dn, bright.instrument())
    assert "saturated" in m.flags
    edge = load_bench(overrides=[*SMALL, "gimbal.offset_psi_arcsec=1700", "gimbal.offset_phi_arcsec=1100"])
    frame = render_frame(*edge.render_inputs())
    assert min(frame.spots["main"]) < 2 or max(frame.spots["main"]) > 125
    m = measure(detect_frame(edge.instrument(), frame.irradiance, 1).dn, edge.instrument())
    assert "truncated" in m.flags


def test_an_empty_frame_is_no_spot():
    m = measure(np.zeros((64, 64)))
    assert m.flags == ("no_spot",) and m.centroid is None
    m = measure(np.random.default_rng(1).normal(100.0, 5.0, (64, 64)))
    assert "no_spot" in m.flags


def test_non_finite_pixels_are_masked():
    img = _synthetic(np.random.default_rng(4))
    img[10:20, 10:20] = np.nan
    img[5, 100] = np.inf
    m = measure(img)
    assert "nonfinite_masked" in m.flags and abs(m.centroid.x - 60.3) < 0.05


def test_a_frame_clipped_at_zero_keeps_its_noise():
    # No bias offset: read noise rounded and clipped at 0, as the detector writes it with adc off.
    rng = np.random.default_rng(5)
    img = np.clip(np.rint(rng.normal(0.0, 5.0, (256, 256))), 0, None)
    bg = estimate_background(img)
    assert bg.level == 0.0 and bg.sigma == pytest.approx(5.0, rel=0.1)
    # A noiseless frame keeps σ = 0: its only pixels above the level are the spot's.
    spot = np.zeros((256, 256))
    spot[100:104, 100:104] = 50.0
    assert estimate_background(spot) == Background(0.0, 0.0)


def test_read_noise_alone_without_adc_is_measured_quickly():
    # A bench with only read noise on and the ADC off (the budget's "read noise" run) once
    # thresholded at σ = 0 and took the whole frame as its spot.
    sets = [f"sensor_models.{m}=false" for m in ("shot_noise", "dark_current", "prnu", "full_well", "smear",
                                                 "adc", "hot_pixels")]  # fmt: skip
    bench = load_bench(overrides=[*sets, "render.spp=529"])
    g = bench.gimbal_angles()
    frame = render_frame(*bench.render_inputs(), g, seed=3)
    dn = detect_frame(bench.instrument(), frame.irradiance, 3).dn
    m = measure(dn, bench.instrument(), "mle", frame.spots["main"], g)
    assert "truncated" not in m.flags and m.spot.width < 30
    assert np.hypot(m.centroid.x - frame.spots["main"][0], m.centroid.y - frame.spots["main"][1]) < 0.1


def test_a_candidate_larger_than_any_spot_gets_a_capped_cutout():
    # A noiseless plateau joins the spot into one 200-pixel-wide candidate: the cutout is capped and
    # flagged, so the centroid stays fast and sits on the spot, not on the plateau.
    y, x = np.mgrid[0:512, 0:512].astype(float)
    img = np.zeros((512, 512))
    img[150:350, 150:350] = 1.0  # 15 % of the frame: the level stays 0, σ 0
    img += gaussian_pixels(x, y, 250.4, 249.7, 1.2, 1e5, 0.0)
    m = measure(img, None, "com", (250.0, 250.0))
    assert "cutout_capped" in m.flags and m.spot.width == 200
    assert abs(m.centroid.x - 250.4) < 0.2 and abs(m.centroid.y - 249.7) < 0.2
