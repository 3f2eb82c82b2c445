"""Per-sample diffraction against GalSim's Airy profile (issue 12, items 1–2)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import j0, j1

from avubench.bench.config import load_bench
from avubench.optics.units import ARCSEC
from avubench.scenes.diffraction import airy_deviations, airy_v_draws, airy_v_quantile
from avubench.scenes.render import render_frame

galsim = pytest.importorskip("galsim")

#: A resolved point source at focus, nothing clipped, a perfect mirror.
POINT = [
    "effects.defocus=false",
    "effects.vignetting=false",
    "effects.reflectance=false",
    "source.reticle_diameter_um=0.5",
    "sensor.supersample=4",
    "sensor_models.diffraction=true",
]


def render_and_galsim(overrides: list[str]) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    """(render, GalSim image, truth spot px): both normalised to sum 1 on the same CCD."""
    bench = load_bench(overrides=[*POINT, *overrides])
    inst, settings = bench.render_inputs()
    frame = render_frame(inst, settings)
    cam = inst.camera
    x, y = frame.spots["main"]
    scale = cam.pixel_pitch_m / cam.image_distance_m / ARCSEC  # arcsec per pixel
    lod = inst.source.wavelength_m / inst.entrance_pupil_m / ARCSEC
    pin = inst.source.reticle.diameter_m / 2.0 / cam.focal_length_m / ARCSEC
    prof = galsim.Convolve(galsim.Airy(lam_over_diam=lod), galsim.TopHat(radius=pin))
    h, w = frame.irradiance.shape
    ref = prof.drawImage(nx=w, ny=h, scale=scale, offset=(x - (w - 1) / 2.0, y - (h - 1) / 2.0)).array
    img = frame.irradiance.astype(np.float64)
    return img / img.sum(), ref / ref.sum(), (x, y)


def ee_and_moments(img: np.ndarray, c: tuple[float, float]) -> tuple[list[float], tuple[float, float]]:
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    dx, dy = cols - c[0], rows - c[1]
    r = np.hypot(dx, dy)
    ee = [float(img[r <= k].sum()) for k in (1.0, 2.0, 3.0)]
    win = (np.abs(dx) <= 5.5) & (np.abs(dy) <= 5.5)
    return ee, (float((img * dx * dx)[win].sum()), float((img * dy * dy)[win].sum()))


def phase_overrides(j: int) -> list[str]:
    """A resolved point source (f/50, 4 µm pixels) at sub-pixel phase ``j`` of six."""
    return [
        "camera.entrance_pupil_mm=1.0",
        "camera.pixel_pitch_um=4.0",
        "camera.width_px=256",
        "camera.height_px=256",
        "render.spp=33856",  # 46² a fine pixel: the 0.5 µm pinhole lights few samples
        "mounting.alpha_arcsec=0",
        "mounting.gamma_arcsec=0",
        f"camera.principal_offset_x_px={j / 6:.6f}",
        f"camera.principal_offset_y_px={-j / 12:.6f}",
    ]


def phase_error(j: int) -> float:
    """The whole frame's centre of mass, render against GalSim on the same frame (px), at phase ``j``."""
    img, ref, _ = render_and_galsim(phase_overrides(j))
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    got = np.array([(img * cols).sum(), (img * rows).sum()])
    want = np.array([(ref * cols).sum(), (ref * rows).sum()])  # the same frame's truncation
    return float(np.hypot(*(got - want)))


def test_airy_draws_follow_the_encircled_energy_untruncated():
    u = np.array([0.1, 0.5, 0.8378, 0.95, 0.999, 0.99999])
    v = airy_v_quantile(u)
    assert 1 - j0(v[:4]) ** 2 - j1(v[:4]) ** 2 == pytest.approx(u[:4], abs=1e-6)
    assert v[2] == pytest.approx(3.8317, abs=0.1)  # 83.8 % inside the first dark ring
    assert v[4] == pytest.approx(2.0 / (np.pi * 1e-3), rel=0.01) and v[5] > 6e4  # wings kept
    dx, dy = airy_deviations(np.random.default_rng(1), 200_000, 1.0)
    assert np.mean(np.hypot(dx, dy) <= 3.8317) == pytest.approx(0.8378, abs=0.003)


def test_the_draws_table_keeps_the_exact_quantiles():
    # By index instead of a search: each draw's encircled energy within one table interval
    # (8e-6) of its uniform number, the tail beyond the tables analytic.
    u = np.random.default_rng(2).random(200_000)
    u = np.concatenate([u, [0.0, 0.99, 1 - 1e-4, 1 - 1e-6]])
    v = airy_v_draws(u)
    assert np.all(np.abs(1 - j0(v) ** 2 - j1(v) ** 2 - u) <= 8e-6)
    assert v[-1] == pytest.approx(2.0 / (np.pi * 1e-6), rel=1e-6)
    exact = airy_v_quantile(u)
    # Off by more than 0.1 % only in the cells where the dark rings make v(u) steep.
    assert np.median(np.abs(v - exact)) < 1e-6 and np.mean(np.abs(v - exact) > 1e-3 * exact) < 1e-3


def test_encircled_energy_and_second_moments_match_galsim():
    # The default f/2 objective and 13 µm pixels: the Airy core is a tenth of a pixel, the
    # wings hold 0.5 % beyond 3 px (the truncated kernel had 0.02 %). A sharp spot's second
    # moments in the ±5.5 px window are carried by the few draws that land in the wings: at the
    # default 2¹⁹ draws they scatter by 1–3 % from seed to seed, at 2²³ by a quarter of that, so
    # the physics is checked there, on the mean of three seeds.
    runs = [
        render_and_galsim(["camera.width_px=96", "camera.height_px=96", f"render.seed={seed}",
                           "render.diffraction_draws=8388608"])
        for seed in (1, 2, 3)
    ]  # fmt: skip
    got = [ee_and_moments(img, c) for img, _, c in runs]
    want = [ee_and_moments(ref, c) for _, ref, c in runs]
    for (ee, _), (ee_ref, _) in zip(got, want, strict=True):
        for g, w in zip(ee, ee_ref, strict=True):
            assert g == pytest.approx(w, rel=0.01) and (1 - g) == pytest.approx(1 - w, rel=0.15)
    for axis in (0, 1):
        ratio = np.mean([m[axis] / m_ref[axis] for (_, m), (_, m_ref) in zip(got, want, strict=True)])
        assert ratio == pytest.approx(1.0, abs=0.01), axis


def test_a_resolved_point_source_keeps_its_sub_pixel_position():
    # f/50, 4 µm pixels: the Airy core spans 20 px; the old fine-grid convolution snapped the
    # centroid by up to 0.09 px. Six sub-pixel phases, the whole frame's centre of mass.
    errors = [phase_error(j) for j in range(6)]
    assert max(errors) <= 0.002, errors
