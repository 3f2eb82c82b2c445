"""Scorecards (issue 14): a deliberately biased plug-in scored as such, the frames' Cramér–Rao
bound checked against the scatter of the maximum-likelihood fit, benchmark suites, and the
scorecard page in headless Chromium."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies import suites
from avubench.bench.studies.dataset import EDGE_MAX_FRACTION, LIT_MIN_FRACTION, _lit, plan_frames, run_dataset
from avubench.bench.studies.dataset_reader import load_dataset
from avubench.bench.studies.score import frame_bound
from avubench.pipeline.measure import measure
from avubench.scenes.detector import detect_frame
from tests.bench.test_report_browser import BLUE, CHROMIUM, ORANGE, _colour, _screenshot

TINY = ["camera.width_px=64", "camera.height_px=64", "render.spp=49"]
PLUGINS = "tests.pipeline.plugin_examples"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("score") / "set"
    bench = load_bench(overrides=TINY)
    run_dataset(bench, root, plan_frames(bench, 4, "random", seed=3), workers=1)
    return root


def _frames_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_a_biased_plug_in_is_scored_with_its_bias_and_its_cost_in_alpha(dataset, tmp_path, capsys):
    # Issue 14, done when: a plug-in with a deliberate +0.1 px bias in x is scored as such.
    out = tmp_path / "ev"
    assert main(["centroid-eval", "--dataset", str(dataset), "--out", str(out), "--json", "--methods",
                 "mle", f"{PLUGINS}:unbiased", f"{PLUGINS}:biased"]) == 0  # fmt: skip
    capsys.readouterr()
    card = json.loads((out / "score.json").read_text())
    fair, bias = card["methods"][f"{PLUGINS}:unbiased"], card["methods"][f"{PLUGINS}:biased"]
    assert bias["bias_x_px"] - fair["bias_x_px"] == pytest.approx(0.1, abs=1e-9)
    assert bias["bias_y_px"] == pytest.approx(fair["bias_y_px"], abs=1e-12)
    assert bias["time_per_frame_s"] > 0 and bias["failures"] == 0 and bias["frames"] == 4
    # Its cost in α, frame by frame through the exact solver: 0.1 px × 26.8″ per px.
    rows = _frames_csv(out / "score_frames.csv")
    alpha = {m: np.array([float(r["alpha_error_arcsec"]) for r in rows if r["method"] == m])
             for m in (f"{PLUGINS}:unbiased", f"{PLUGINS}:biased")}  # fmt: skip
    cost = alpha[f"{PLUGINS}:biased"] - alpha[f"{PLUGINS}:unbiased"]
    assert cost == pytest.approx(np.full(4, 2.68), abs=0.05)
    # Every method has its bound on the same frames and its efficiency against it.
    for s in card["methods"].values():
        assert 0 < s["crb_rms_px"] < 0.01 and s["efficiency"] == pytest.approx(s["rms_px"] / s["crb_rms_px"])
    assert {"score_s_curve.png", "score_error_vs_signal.png", "score.html"} <= {p.name for p in out.iterdir()}


def test_the_frame_bound_is_what_the_maximum_likelihood_fit_reaches(dataset):
    # An independent check of the bound: 60 noise draws of one frame's irradiance, each measured
    # by the MLE; its scatter (about its own mean: the render's offset is not noise) meets the bound.
    ds = load_dataset(dataset)
    bench = ds.frame_bench(0).with_values({"sensor_models.prnu": False, "sensor_models.hot_pixels": False})
    inst = bench.instrument()
    irr = ds.image(0, "irradiance")
    xy = np.array([(c.x, c.y) for c in (measure(detect_frame(inst, irr, seed).dn, inst, "mle", solve=False)
                                         .centroid for seed in range(60))])  # fmt: skip
    b = frame_bound(ds, 0)
    # The bound's window (±8 px) holds the spot but for the Airy wings beyond it: less than what lies
    # outside the circle it holds (r = 8.5 px, 0.24 % at f/2, 650 nm, 13 µm pixels), yet some.
    held = b.signal_e / ds.truth(0)["spot_mean_electrons_e"]
    assert 1 - 0.0024 < held < 0.9995
    assert 0.55 < b.width_px < 0.75  # the default spot's Gaussian-equivalent RMS width
    scatter = np.std(xy, axis=0, ddof=1)
    assert scatter / np.array([b.crb_x_px, b.crb_y_px]) == pytest.approx([1.0, 1.0], abs=0.25)


def test_suites_are_fixed_plans_named_in_the_set_and_in_its_score(dataset, tmp_path, capsys, monkeypatch):
    # A suite's plan depends on its seed alone (every suite is planned in the slow test below).
    _, bench, edge = suites.suite_plan("field-edge", 2)
    assert edge == suites.suite_plan("field-edge", 2)[2] != suites.suite_plan("field-edge", 1)[2]
    # field-edge's spots lie on the lit field's rim (the plan's own lit field): lit, but under
    # 30 % of the beam back.
    back = _lit(bench, {}).at(*np.array([s.target_px for s in edge]).T)
    assert np.all((back >= LIT_MIN_FRACTION) & (back < EDGE_MAX_FRACTION))
    # A suite fixes its bench and plan: other plan flags are refused in one line.
    for extra in (["--frames", "4"], ["--set", "render.spp=49"], ["--sampling", "grid"]):
        assert main(["dataset", "--suite", "nominal", "--out", str(tmp_path / "x"), *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--suite fixes the bench and the plan" in err
    assert main(["dataset", "--suite", "no-such", "--out", str(tmp_path / "x")]) == 2
    assert "the suites are nominal, low-snr" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    # A tiny suite, rendered through the CLI: plan.json names it and so does the score.
    tiny = suites.Suite("tiny", 3, "a test suite", tuple((k, float(v)) for k, v in
                        (o.split("=") for o in TINY)), 2, "random")  # fmt: skip
    monkeypatch.setitem(suites.SUITES, "tiny", tiny)
    assert main(["dataset", "--suite", "tiny", "--seed", "5", "--workers", "1", "--out", str(tmp_path / "t"),
                 "--json"]) == 0  # fmt: skip
    capsys.readouterr()
    assert json.loads((tmp_path / "t" / "plan.json").read_text())["suite"] == {"name": "tiny", "version": 3,
                                                                              "seed": 5}  # fmt: skip
    ds = load_dataset(tmp_path / "t")
    truths = [ds.truth(i) for i in range(len(ds))]
    lines = ["stem,x_px,y_px"] + [f"{t['stem']},{t['spot_x_px']},{t['spot_y_px']}" for t in truths]
    (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
    assert main(["score", str(tmp_path / "t"), str(tmp_path / "r.csv"), "--json"]) == 0
    card = json.loads(capsys.readouterr().out)
    assert card["suite"] == {"name": "tiny", "version": 3, "seed": 5}
    assert card["methods"]["r"]["rms_px"] == 0.0
    assert main(["score", str(tmp_path / "t"), str(tmp_path / "r.csv")]) == 0
    assert "suite tiny v3" in capsys.readouterr().out


@pytest.mark.slow
def test_every_suite_plans_on_the_shipped_bench():
    for name, suite in suites.SUITES.items():
        s, bench, specs = suites.suite_plan(name, seed=1)
        assert s is suite and s.version >= 1 and len(specs) >= 50
        assert bench.to_dict() == s.bench().to_dict()
        assert all(spec.target_px is not None for spec in specs)


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
def test_the_scorecard_page_opens_in_chromium_with_its_plots(dataset, tmp_path, capsys):
    out = tmp_path / "ev"
    assert main(["centroid-eval", "--dataset", str(dataset), "--out", str(out), "--json", "--methods",
                 "com", "mle"]) == 0  # fmt: skip
    capsys.readouterr()
    img = _screenshot(tmp_path, out / "score.html")
    # Both methods' S-curves and error points are drawn, in matplotlib's first two colours (how
    # many pixels each keeps depends on how the four frames' points overlap: 277 to 400 here).
    assert _colour(img, BLUE) > 200 and _colour(img, ORANGE) > 200
