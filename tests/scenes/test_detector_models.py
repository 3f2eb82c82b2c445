"""Charge diffusion, intra-pixel response, smear's own shot noise, the return's transmission
(issue 12, item 5): each against its statistics."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.scenes.detector import detect_frame, diffusion_kernel, intra_pixel_response
from avubench.scenes.render import render_frame
from avubench.scenes.validate import centroid
from tests.scenes.conftest import small_bench
from tests.scenes.test_detector import bench_with, electrons_to_irradiance


def _moments(img: np.ndarray) -> tuple[float, float, float]:
    x, y, total = centroid(img)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    return total, float((img * (cols - x) ** 2).sum() / total), float((img * (rows - y) ** 2).sum() / total)


@pytest.mark.parametrize("sigma_um", [2.0, 6.5, 20.0])
def test_charge_diffusion_widens_the_second_moment_by_sigma_squared(sigma_um):
    b = bench_with("charge_diffusion", extra=(f"sensor.charge_diffusion_um={sigma_um}",))
    inst = b.instrument()
    img = np.zeros((64, 64))
    img[30:33, 29:35] = np.arange(18.0).reshape(3, 6) + 1.0  # an uneven spot
    irr = img * electrons_to_irradiance(b, 1000.0)
    plain = detect_frame(bench_with().instrument(), irr, seed=1).mean_electrons
    spread = detect_frame(inst, irr, seed=1).mean_electrons
    (f0, x0, y0), (f1, x1, y1) = _moments(plain), _moments(spread)
    s2 = (sigma_um / 13.0) ** 2  # px², 13 µm pixels
    assert f1 == pytest.approx(f0, rel=1e-9)  # charge kept (the spot is far from the edges)
    assert x1 - x0 == pytest.approx(s2, rel=1e-6) and y1 - y0 == pytest.approx(s2, rel=1e-6)
    assert diffusion_kernel(sigma_um / 13.0).sum() == pytest.approx(1.0)


def test_smear_carries_its_own_shot_noise():
    # One lit row: every other pixel of each column holds nothing but smear, Poisson of mean
    # transfer/(H·t) × the column's light.
    b = bench_with("shot_noise", "smear", extra=("sensor.transfer_ms=2.0",))
    inst = b.instrument()
    img = np.zeros((200, 200))
    img[100, :] = electrons_to_irradiance(b, 50_000.0)
    e = detect_frame(inst, img, seed=3).electrons
    dark = np.delete(e, 100, axis=0)
    expected = 50_000.0 * 2e-3 / (200 * inst.sensor.exposure_s)  # 50 e⁻
    assert dark.mean() == pytest.approx(expected, rel=0.01)
    assert dark.var() == pytest.approx(dark.mean(), rel=0.03)  # 39 800 pixels: var = mean
    quiet = detect_frame(bench_with("smear", extra=("sensor.transfer_ms=2.0",)).instrument(), img, seed=3)
    assert np.delete(quiet.electrons, 100, axis=0).var() == pytest.approx(0.0, abs=1e-9)


def test_intra_pixel_response_has_mean_one_and_its_edge_loss():
    u = np.random.default_rng(4).random(400_000) - 0.5
    s = intra_pixel_response(u + 7.0, np.zeros_like(u) + 3.0, 0.2)
    assert s.mean() * (1 - 0.2 / 3) == pytest.approx(1.0, abs=2e-3)  # y at a pixel centre: 1/(1 − d/3)
    edge, centre = intra_pixel_response(np.array([7.4999999, 7.0]), np.array([3.0, 3.0]), 0.2)
    assert edge / centre == pytest.approx(0.8, rel=1e-6)
    # The mean over the pixel of both axes is 1: a flat field reads the same.
    v = np.random.default_rng(5).random(400_000) - 0.5
    assert intra_pixel_response(u, v, 0.2).mean() == pytest.approx(1.0, abs=3e-3)


def test_intra_pixel_response_weights_a_sharp_spot_by_its_sub_pixel_place():
    common = [
        "effects.defocus=false",
        "effects.vignetting=false",
        "source.reticle_diameter_um=1",
        "sensor.intra_pixel_edge_loss=0.3",
        "gimbal.offset_phi_arcsec=617",
    ]
    plain = render_frame(*small_bench(*common).render_inputs())
    inst, s = small_bench(*common, "sensor_models.intra_pixel=true").render_inputs()
    weighted = render_frame(inst, s)
    x, y = weighted.spots["main"]
    want = float(intra_pixel_response(np.array([x]), np.array([y]), 0.3)[0])
    assert abs(want - 1.0) > 0.05  # a place in the pixel that tells
    assert centroid(weighted.irradiance)[2] / centroid(plain.irradiance)[2] == pytest.approx(want, rel=0.01)


def test_the_return_is_scaled_by_the_optics_transmission():
    plain = render_frame(*small_bench("render.spp=400").render_inputs())
    lossy = render_frame(
        *small_bench(
            "render.spp=400", "source.objective_transmission=0.9", "source.beam_splitter_transmission=0.5"
        ).render_inputs()
    )
    assert lossy.irradiance.sum() / plain.irradiance.sum() == pytest.approx(0.45, rel=1e-5)
