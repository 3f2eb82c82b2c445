"""The scorecard of issue 24 on sets of their own (marked slow: each renders its set and the bound
of every frame's light; ``tests/bench/test_score.py`` holds the fast ones): a known offset scored
as the light's bias within its interval, paired comparisons on a faint set, and the MLE's
efficiency against the bound of default-bench frames.

One small set serves the first: 10 frames on a 64² CCD, the mirror 3 m out (so that the
returned beam is clipped and the light's centre leaves the chief ray by up to a few tenths of a
pixel), a faint source (about 5e3 e⁻ in the spot: read noise counts) and no hot pixels (a fixed
pattern, which a plain centre of mass in its window takes as light).
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies.centroid_eval import run_dataset_evaluation
from avubench.bench.studies.dataset import FrameSpec, frame_seeds, plan_frames, run_dataset
from avubench.bench.studies.dataset_reader import load_dataset
from avubench.pipeline.measure import known_spot
from tests.bench.score_plugins import OFFSET_PX

SHIFTED = ["camera.width_px=64", "camera.height_px=64", "render.spp=49", "mirror.distance_mm=3000",
           "source.power_nw=0.0002", "sensor_models.hot_pixels=false"]  # fmt: skip
PLUGINS = "tests.bench.score_plugins"
pytestmark = pytest.mark.slow
FRAMES = 10


@pytest.fixture(scope="module")
def shifted(tmp_path_factory):
    root = tmp_path_factory.mktemp("scorecard") / "set"
    bench = load_bench(overrides=SHIFTED)
    run_dataset(bench, root, plan_frames(bench, FRAMES, "random", seed=3), workers=1)
    return root


@pytest.fixture(scope="module")
def evaluated(shifted, tmp_path_factory):
    """centroid-eval --dataset of com, mle and the offset centre of mass: (score.json, its folder)."""
    out = tmp_path_factory.mktemp("scorecard") / "ev"
    argv = ["centroid-eval", "--dataset", str(shifted), "--out", str(out), "--json", "--methods", "com",
            "mle", f"{PLUGINS}:offset_com", f"{PLUGINS}:plain_com"]  # fmt: skip
    assert main(argv) == 0
    return json.loads((out / "score.json").read_text()), out


def _rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_the_set_has_vignetting_shifts(shifted):
    ds = load_dataset(shifted)
    shift = np.array([np.subtract(ds.light_px(i), ds.spot_px(i)) for i in range(len(ds))])
    assert np.abs(shift).max() > 0.1  # light minus chief ray: the return's clipping
    assert ds.truth(0)["spot_mean_electrons_e"] < 1e4


def test_a_known_offset_on_a_centre_of_mass_is_its_light_bias_within_its_interval(evaluated, capsys):
    # Done when, 1: a plug-in that adds a known offset to a plain centre of mass scores that offset
    # as light_bias_*_px within its interval.
    card, out = evaluated
    capsys.readouterr()
    moved, plain = card["methods"][f"{PLUGINS}:offset_com"], card["methods"][f"{PLUGINS}:plain_com"]
    for axis, offset in zip("xy", OFFSET_PX, strict=True):
        lo, hi = moved[f"light_bias_{axis}_ci95_px"]
        assert lo < offset < hi, (axis, offset, lo, hi)
        assert hi - lo < abs(offset)  # an interval that tells the offset from none
        assert moved[f"light_bias_{axis}_px"] - plain[f"light_bias_{axis}_px"] == pytest.approx(
            offset, abs=1e-9
        )
        # Against the chief ray the same centroids carry the optics' shift too: the two biases differ
        # by the mean of light minus spot over the frames.
        rows = [r for r in _rows(out / "score_frames.csv") if r["method"] == f"{PLUGINS}:offset_com"]
        shift = np.mean([float(r[f"light_{axis}_px"]) - float(r[f"spot_{axis}_px"]) for r in rows])
        assert moved[f"bias_{axis}_px"] - moved[f"light_bias_{axis}_px"] == pytest.approx(shift, abs=1e-9)
    assert isinstance(moved["frames"], int) and moved["frames"] == FRAMES and moved["failures"] == 0
    assert isinstance(moved["flagged_frames"], int)
    # A plug-in that reports no σ has no pulls; the MLE's σ is near honest.
    assert moved["pull_rms"] is None and 0.5 < card["methods"]["mle"]["pull_rms"] < 2.0
    # The method's own call apart from the pipeline's time; both positive, the first the smaller.
    for s in card["methods"].values():
        assert 0 < s["time_per_frame_s"] < s["pipeline_time_per_frame_s"]
        assert s["efficiency"] == pytest.approx(s["crb_rms_px"] / s["light_rms_px"])
        assert 0 < s["crb_rms_px"] < s["crb_gauss_rms_px"] * 1.5


def test_pairs_tell_the_mle_from_the_centre_of_mass_and_identical_methods_apart(evaluated, shifted, tmp_path,
                                                                                capsys):  # fmt: skip
    # Done when, 3: p < 0.01 for com against mle on a low-signal set; identical centroids give a
    # difference of exactly 0 and no significance.
    card, out = evaluated
    pairs = {(p["a"], p["b"]): p for p in card["pairs"]}
    assert len(pairs) == 6  # every two of the four methods
    p = pairs[("com", "mle")]
    assert p["frames"] == FRAMES and p["p_value"] < 0.01 and p["significant"]
    assert p["mean_difference_px2"] > 0  # the mle is the closer
    # The pipeline's com and the same com as a plug-in: the very same centroids.
    same = pairs[("com", f"{PLUGINS}:plain_com")]
    assert same["mean_difference_px2"] == 0.0 and same["mean_difference_ci95_px2"] == [0.0, 0.0]
    assert same["p_value"] == 1.0 and not same["significant"]
    # The HTML scorecard shows the pairs as a matrix: a row and a column per method.
    page = (out / "score.html").read_text()
    assert "paired comparisons (row minus column" in page and page.count("<th>mle</th>") == 1


def test_the_mle_is_near_and_never_beyond_the_bound_of_the_default_bench_s_frames(tmp_path):
    # Done when, 2, as far as it holds: the MLE's efficiency against the bound of each frame's light on
    # 30 default-bench frames within 40 px of the design spot (the return barely clipped: the light
    # leaves the chief ray by under 0.06 px), the sensor's PRNU off. An efficiency above 1 beyond the
    # RMS's own sampling error (1/√(4n), 2n degrees of freedom) would be a bound that is no bound.
    # Measured: 0.78 (RMS 0.0025 px against a bound of 0.0019 px): the MLE fits a Gaussian to a spot
    # that is not one, and that shape bias is part of its error against the light's centre. The PRNU
    # (a fixed pattern, 1 % of each pixel's gain, not flat-fielded) is no noise the bound can hold; on
    # the default bench it moves the default spot's MLE by 1–3 times the bound (efficiency 0.21 on the
    # first 60 frames of the nominal suite, 0.20 on 48 grid frames over the lit field, PRNU off, where
    # the clipped spots' shape bias reaches 0.03 px).
    n = 30
    bench = load_bench(overrides=["sensor_models.prnu=false"])
    x0, y0 = known_spot(bench.instrument())
    offsets = np.random.default_rng(5).uniform(-40, 40, size=(n, 2))
    seeds = frame_seeds(11, n)
    specs = [FrameSpec(i, f"frame_{i:06d}", (), (x0 + dx, y0 + dy), None, None, int(seeds[i]))
             for i, (dx, dy) in enumerate(offsets)]  # fmt: skip
    run_dataset(bench, tmp_path / "set", specs, workers=1)
    card = run_dataset_evaluation(tmp_path / "set", ["mle"])
    mle = card.methods["mle"]
    assert mle.frames == n and mle.failures == 0
    assert 0.6 < mle.efficiency < 1 + 3 / np.sqrt(4 * n), mle
    # The Gaussian-equivalent bound of the same frames lies above it (the spot's sharp edges carry
    # more information than its equivalent Gaussian).
    assert mle.crb_gauss_rms_px > mle.crb_rms_px


def test_flat_fielded_the_mle_is_efficient_on_the_default_bench_s_campaign_frames(tmp_path):
    # Done when, 2: the frames the default bench takes in its campaign (the paper's protocol, at the
    # design autocollimation attitude, `dataset --sampling campaign`), the sensor as shipped (PRNU on).
    # The PRNU (1 % of each pixel's gain) is a fixed pattern no bound holds: as read, it biases the
    # MLE (measured: efficiency 0.72, pull RMS 1.32). With the sensor's master flat
    # (pipeline.flat_field = sensor) it is gone: measured 0.953, pull RMS 0.99. The efficiency of
    # 100 frames has a sampling error of about 1/√(4n) = 5 %.
    n = 100
    bench = load_bench()
    run_dataset(bench, tmp_path / "set", plan_frames(bench, n, "campaign"), workers=1)
    flat = run_dataset_evaluation(tmp_path / "set", ["mle"], flat_field="sensor").methods["mle"]
    raw = run_dataset_evaluation(tmp_path / "set", ["mle"], flat_field="none").methods["mle"]
    assert flat.frames == raw.frames == n and flat.failures == raw.failures == 0
    assert 0.9 <= flat.efficiency <= 1.1, flat
    assert 0.9 <= flat.pull_rms <= 1.1, flat  # its σ is honest once the pattern is off
    assert raw.efficiency < flat.efficiency - 0.1, (raw, flat)  # the pattern's bias, as read
