"""The detector models, each against its own physics, on synthetic irradiance frames."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.scenes.detector import MODELS, detect_frame, photo_electrons
from avubench.scenes.diffraction import airy_kernel, bin_pixels

ALL_OFF = [f"sensor_models.{m}=false" for m in MODELS]


def bench_with(*on: str, extra: tuple[str, ...] = ()):
    return load_bench(overrides=[*ALL_OFF, *(f"sensor_models.{m}=true" for m in on), *extra])


def electrons_to_irradiance(bench, e: float) -> float:
    """The irradiance (W m⁻²) that gives ``e`` photo-electrons per pixel."""
    return e / float(photo_electrons(bench.instrument(), np.ones((1, 1)))[0, 0])


def test_photo_electrons_from_power():
    b = load_bench()
    e = photo_electrons(b.instrument(), np.array([[1.0]]))[0, 0]
    # 1 W m⁻² on 13 µm pixels for 10 ms at QE 0.9 and 650 nm: E·A·t·QE·λ/(hc).
    assert e == pytest.approx(
        1.0 * (13e-6) ** 2 * 0.01 * 0.9 * 650e-9 / (6.62607015e-34 * 299792458.0), rel=1e-12
    )


def test_photometry_in_electrons_scales_the_frame():
    b = load_bench(overrides=['sensor.photometry="electrons"', "sensor.spot_electrons_e=12345"])
    img = np.zeros((8, 8))
    img[3:5, 3:5] = [[1, 2], [3, 4]]
    e = photo_electrons(b.instrument(), img)
    assert e.sum() == pytest.approx(12345) and e[4, 4] == pytest.approx(4 * 12345 / 10)


def test_all_models_off_is_the_mean_signal():
    b = bench_with()
    img = np.full((16, 16), electrons_to_irradiance(bench_with(), 1000.0))
    f = detect_frame(b.instrument(), img, seed=1)
    assert np.all(f.dn == 1000) and f.info["models_on"] == []


def test_shot_noise_is_poisson():
    b = bench_with("shot_noise")
    img = np.full((256, 256), electrons_to_irradiance(b, 400.0))
    e = detect_frame(b.instrument(), img, seed=3).electrons
    assert e.mean() == pytest.approx(400, rel=0.005) and e.var() == pytest.approx(400, rel=0.03)
    assert np.all(e == np.rint(e))
    assert not np.array_equal(e, detect_frame(b.instrument(), img, seed=4).electrons)


def test_dark_current_dsnu_and_its_fixed_pattern():
    b = bench_with("dark_current", extra=("sensor.dark_current_e_per_s=2000", "sensor.dsnu_percent=20"))
    dark = np.zeros((256, 256))
    e = detect_frame(b.instrument(), dark, seed=1).electrons
    assert e.mean() == pytest.approx(20.0, rel=0.01)  # 2000 e⁻/s × 10 ms
    quiet = bench_with("dark_current", extra=("sensor.dark_current_e_per_s=2000", "sensor.dsnu_percent=20"))
    # Without shot noise the dark signal is the pattern itself: relative σ = DSNU, same every frame.
    a, c = (
        detect_frame(quiet.instrument(), dark, seed=1).electrons,
        detect_frame(quiet.instrument(), dark, seed=2).electrons,
    )
    assert np.array_equal(a, c) and a.std() / a.mean() == pytest.approx(0.20, rel=0.03)


def test_prnu_gain_pattern():
    b = bench_with("prnu", extra=("sensor.prnu_percent=2",))
    img = np.full((256, 256), electrons_to_irradiance(b, 10000.0))
    e = detect_frame(b.instrument(), img, seed=1).electrons
    assert e.std() / e.mean() == pytest.approx(0.02, rel=0.03)
    other = load_bench(
        overrides=[*ALL_OFF, "sensor_models.prnu=true", "sensor.prnu_percent=2", "sensor.sensor_seed=8"]
    )
    assert not np.array_equal(e, detect_frame(other.instrument(), img, seed=1).electrons)


def test_full_well_blooms_along_the_column_and_keeps_the_charge():
    b = bench_with("full_well", extra=("sensor.full_well_e=1000",))
    img = np.zeros((40, 9))
    img[20, 4] = electrons_to_irradiance(b, 5500.0)
    f = detect_frame(b.instrument(), img, seed=1)
    col = f.electrons[:, 4]
    assert col.max() <= 1000 + 1e-9 and col.sum() == pytest.approx(5500.0)
    assert np.count_nonzero(col >= 999.999) >= 5 and f.saturated[:, 4].sum() >= 5
    assert np.all(np.delete(f.electrons, 4, axis=1) == 0)  # no charge leaves the column


def test_frame_transfer_smear_streaks_the_column():
    b = bench_with("smear", extra=("sensor.transfer_ms=1.0",))
    img = np.zeros((100, 5))
    img[50, 2] = electrons_to_irradiance(b, 1e6)
    e = detect_frame(b.instrument(), img, seed=1).electrons
    # Each pixel of the column sees the spot for transfer/H of the exposure: 1e6 · 1 ms/(100 · 10 ms).
    assert e[0, 2] == pytest.approx(1e6 * 1.0 / (100 * 10.0))
    assert e[50, 2] == pytest.approx(1e6 * (1 + 1.0 / 1000)) and e[:, 0].max() == 0


def test_read_noise_and_adc():
    b = bench_with(
        "read_noise", "adc", extra=("sensor.read_noise_e=6", "sensor.gain_e_per_dn=2", "sensor.offset_dn=100")
    )
    f = detect_frame(b.instrument(), np.zeros((300, 300)), seed=5)
    assert f.electrons.std() == pytest.approx(6.0, rel=0.02)
    assert f.dn.mean() == pytest.approx(100.0, abs=0.1) and f.dn.std() == pytest.approx(3.0, rel=0.05)
    bright = bench_with("adc", extra=("sensor.adc_bits=12", "sensor.gain_e_per_dn=2", "sensor.offset_dn=100"))
    g = detect_frame(bright.instrument(), np.full((4, 4), electrons_to_irradiance(bright, 1e6)), seed=1)
    assert np.all(g.dn == 4095) and g.saturated.all()
    h = detect_frame(bright.instrument(), np.full((4, 4), electrons_to_irradiance(bright, 1001.0)), seed=1)
    assert np.all(h.dn == 600)  # round(1001/2 + 100) = round(600.5) = 600 (to even)


def test_hot_pixels():
    b = bench_with("hot_pixels", extra=("sensor.hot_pixel_count=10", "sensor.hot_pixel_e_per_s=20000"))
    f = detect_frame(b.instrument(), np.zeros((64, 64)), seed=1)
    assert f.hot.sum() == 10 and np.all(f.electrons[f.hot] == pytest.approx(200.0))
    assert np.all(f.electrons[~f.hot] == 0)
    assert np.array_equal(
        f.hot, detect_frame(b.instrument(), np.zeros((64, 64)), seed=9).hot
    )  # a fixed pattern


def test_airy_kernel_encircled_energy_at_the_first_dark_ring():
    # f/2 at 650 nm: first dark ring at 1.22·λ·N = 1.586 µm, holding 83.8 % of the light.
    pitch = 0.1e-6
    k = airy_kernel(pitch, 650e-9, 25e-3, 50e-3, rings=30)
    half = k.shape[0] // 2
    y, x = np.mgrid[-half : half + 1, -half : half + 1] * pitch
    inside = np.hypot(x, y) <= 1.21967 * 650e-9 * 2.0
    assert k[inside].sum() / k.sum() == pytest.approx(0.838, abs=0.01)
    assert bin_pixels(np.ones((8, 8)), 4).shape == (2, 2)


def test_diffraction_keeps_the_spots_flux_and_centre():
    from avubench.scenes.render import render_frame
    from avubench.scenes.validate import centroid

    base = ["camera.width_px=96", "camera.height_px=96", "render.spp=4489", 'source.reticle_shape="gaussian"']
    geo = render_frame(*load_bench(overrides=[*base, "sensor_models.diffraction=false"]).render_inputs())
    dif = render_frame(*load_bench(overrides=base).render_inputs())
    (x0, y0, f0), (x1, y1, f1) = centroid(geo.irradiance), centroid(dif.irradiance)
    assert f1 == pytest.approx(f0, rel=0.005) and np.hypot(x1 - x0, y1 - y0) < 0.005
    assert dif.irradiance.max() < geo.irradiance.max()  # the Airy disk spreads the peak


def test_fixed_patterns_are_kept_per_sensor_and_change_nothing():
    from avubench.scenes.detector import fixed_patterns

    b = load_bench(overrides=["camera.width_px=64", "camera.height_px=48"])
    inst = b.instrument()
    img = np.full((48, 64), 1e-5)
    fixed_patterns.cache_clear()
    first = detect_frame(inst, img, seed=4)
    assert fixed_patterns.cache_info().misses == 1
    again = detect_frame(inst, img, seed=4)
    assert fixed_patterns.cache_info().hits >= 1
    assert np.array_equal(first.dn, again.dn) and np.array_equal(first.electrons, again.electrons)
    fixed_patterns.cache_clear()  # drawn anew: the same bytes
    assert np.array_equal(detect_frame(inst, img, seed=4).dn, first.dn)
    gain, dark, hot = fixed_patterns(inst.sensor, (48, 64))
    assert not gain.flags.writeable and not dark.flags.writeable and hot.sum() == 10


def test_expected_dn_is_the_mean_of_many_frames():
    """Every model that adds noise on (shot, dark, read, PRNU, diffusion, smear, ADC, hot pixels): the
    mean DN over 400 frame seeds of a spot with a gradient lies within 4 standard errors of
    :func:`expected_dn` in every pixel (and the fixed patterns are the same: PRNU and hot pixels are
    not averaged away)."""
    from avubench.scenes.detector import expected_dn

    b = load_bench(overrides=["sensor_models.full_well=false"])
    inst = b.instrument()
    y, x = np.mgrid[0:12, 0:12]
    img = electrons_to_irradiance(b, 1.0) * (3000.0 * np.exp(-((x - 5.3) ** 2 + (y - 6.1) ** 2) / 8.0) + 50.0)
    frames = np.array([detect_frame(inst, img, seed=s).dn for s in range(400)], dtype=float)
    mean, se = frames.mean(axis=0), frames.std(axis=0, ddof=1) / np.sqrt(len(frames))
    exp = expected_dn(inst, img)
    assert exp.dtype == np.float64 and exp.shape == img.shape
    assert np.all(np.abs(mean - exp) <= 4.0 * np.maximum(se, 0.3 / np.sqrt(len(frames))))
    # the mean is not flat-fielded: the PRNU is in it (a frame with PRNU off differs by ~1 %)
    flat = expected_dn(load_bench(overrides=["sensor_models.full_well=false", "sensor_models.prnu=false"])
                       .instrument(), img)  # fmt: skip
    assert np.abs(exp - flat).max() > 5.0
