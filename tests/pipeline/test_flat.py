"""Flat-fielding (pipeline/flat.py): the master flat takes a fixed gain pattern off the spot."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.pipeline.flat import check_flat, flat_fielded
from avubench.pipeline.measure import measure
from avubench.pipeline.psf import gaussian_pixels
from avubench.scenes.detector import detect_frame, master_flat
from avubench.scenes.render import render_frame


def _spot_and_gain():
    y, x = np.mgrid[0:64, 0:64].astype(float)
    clean = gaussian_pixels(x, y, 31.37, 32.81, 1.1, 2e5, 100.0)
    # A gain pattern of a few per cent, steeper on one side of the spot: a bias of its own.
    gain = 1.0 + 0.03 * np.sin(0.9 * x + 0.4 * y) + 0.02 * (x > 31)
    return clean, 100.0 + (clean - 100.0) * gain, gain


@pytest.mark.parametrize("method", ["com", "mle"])
def test_the_master_flat_gives_back_the_centroid_of_the_unpatterned_spot(method):
    clean, patterned, gain = _spot_and_gain()
    want = measure(clean, method=method, solve=False).centroid
    raw = measure(patterned, method=method, solve=False).centroid
    fixed = measure(patterned, method=method, solve=False, flat=gain).centroid
    # Without the flat the pattern moves the centroid by thousandths of a pixel (the failure this
    # guards against); with it the centroid is the clean spot's to rounding.
    assert abs(raw.x - want.x) > 1e-3
    assert fixed.x == pytest.approx(want.x, abs=1e-9) and fixed.y == pytest.approx(want.y, abs=1e-9)


def test_flat_fielded_divides_the_signal_above_the_level_only():
    block = np.array([[110.0, 130.0], [100.0, 90.0]])
    flat = np.array([[2.0, 0.5, 1.0], [1.0, 4.0, 5.0]])
    got = flat_fielded(block, 100.0, flat, 0, 1)  # the flat's columns 1, 2 under the block
    assert got.tolist() == [[120.0, 130.0], [100.0, 98.0]]


@pytest.mark.parametrize(
    ("flat", "message"),
    [
        (np.ones((3, 4)), "the master flat is (4, 3) px (width, height), the frame (3, 4)"),
        (np.array([[1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]), "not a positive"),
        (np.full((4, 3), np.nan), "not a positive"),
    ],
)
def test_a_master_flat_that_does_not_fit_the_frame_is_refused_in_one_line(flat, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")) as e:
        check_flat(flat, (4, 3))
    assert "\n" not in str(e.value)


def test_the_sensor_flat_takes_the_prnu_bias_off_a_rendered_frame():
    """The default sensor's 1 % PRNU moves the MLE of one frame by the same amount in every draw;
    the sensor's master flat takes that off: over 40 draws the flat-fielded mean sits on the mean
    of the same frames taken without PRNU, to within their standard error."""
    over = ["camera.width_px=64", "camera.height_px=64", "render.spp=400"]
    bench = load_bench(overrides=over)
    inst = bench.instrument()
    frame = render_frame(inst, bench.render_settings())
    plain = load_bench(overrides=[*over, "sensor_models.prnu=false"]).instrument()
    flat = master_flat(inst.sensor, frame.irradiance.shape)
    assert flat is not None and master_flat(plain.sensor, frame.irradiance.shape) is None
    runs = {"raw": [], "flat": [], "no_prnu": []}
    for seed in range(40):
        dn = detect_frame(inst, frame.irradiance, seed).dn
        runs["raw"].append(measure(dn, inst, "mle", solve=False).centroid)
        runs["flat"].append(measure(dn, inst, "mle", solve=False, flat=flat).centroid)
        dn_plain = detect_frame(plain, frame.irradiance, seed).dn
        runs["no_prnu"].append(measure(dn_plain, plain, "mle", solve=False).centroid)
    mean = {k: np.array([[c.x, c.y] for c in v]).mean(axis=0) for k, v in runs.items()}
    err = np.array([[c.x, c.y] for c in runs["no_prnu"]]).std(axis=0, ddof=1) / np.sqrt(40)
    assert np.all(np.abs(mean["flat"] - mean["no_prnu"]) < 3 * np.sqrt(2) * err), (mean, err)
    assert np.max(np.abs(mean["raw"] - mean["no_prnu"])) > np.max(np.abs(mean["flat"] - mean["no_prnu"]))
