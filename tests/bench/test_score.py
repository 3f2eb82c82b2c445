"""Scorecards (issues 14 and 24): a deliberately biased plug-in scored as such, a results file off
the chief ray scored with its cost in α and γ, identical methods compared, one form for ``score``
and ``centroid-eval --dataset``, the frames' Gaussian-equivalent bound checked against the scatter
of the maximum-likelihood fit, benchmark suites whole and in part, and the scorecard page in
headless Chromium. (The issue's tests on sets of their own are in ``test_scorecard.py``, slow.)"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies import suites
from avubench.bench.studies.dataset import EDGE_MAX_FRACTION, LIT_MIN_FRACTION, _lit, plan_frames, run_dataset
from avubench.bench.studies.dataset_reader import load_dataset
from avubench.bench.studies.score import frame_bound
from avubench.optics.forward import predict_spot
from avubench.pipeline.measure import gimbal_of_truth, measure
from avubench.scenes.detector import detect_frame
from tests.bench.test_report_browser import BLUE, CHROMIUM, ORANGE, _colour, _screenshot

TINY = ["camera.width_px=64", "camera.height_px=64", "render.spp=49"]
PLUGINS = "tests.pipeline.plugin_examples"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, dask_scheduler):
    root = tmp_path_factory.mktemp("score") / "set"
    bench = load_bench(overrides=TINY)
    run_dataset(bench, root, plan_frames(bench, 4, "random", seed=3), scheduler=dask_scheduler)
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
    assert bias["light_bias_x_px"] - fair["light_bias_x_px"] == pytest.approx(0.1, abs=1e-9)
    assert 0 < bias["time_per_frame_s"] < bias["pipeline_time_per_frame_s"]
    assert bias["failures"] == 0 and bias["frames"] == 4 and bias["flagged_frames"] == 0
    # Its cost in α, frame by frame through the exact solver: 0.1 px × 26.8″ per px.
    rows = _frames_csv(out / "score_frames.csv")
    alpha = {m: np.array([float(r["alpha_error_arcsec"]) for r in rows if r["method"] == m])
             for m in (f"{PLUGINS}:unbiased", f"{PLUGINS}:biased")}  # fmt: skip
    cost = alpha[f"{PLUGINS}:biased"] - alpha[f"{PLUGINS}:unbiased"]
    assert cost == pytest.approx(np.full(4, 2.68), abs=0.05)
    # Every method has the bound of the same frames' light and its efficiency against it, and the
    # Gaussian-equivalent bound beside it.
    for s in card["methods"].values():
        assert 0 < s["crb_rms_px"] < 0.01 and s["efficiency"] == pytest.approx(
            s["crb_rms_px"] / s["light_rms_px"]
        )
        assert 0 < s["crb_gauss_rms_px"] < 0.01
        # Its interval: the χ² one of the light RMS over 4 frames (8 dof), √(χ²₀.₀₂₅(8)/8) and
        # √(χ²₀.₉₇₅(8)/8) times the figure.
        lo, hi = s["efficiency_ci95"]
        assert lo == pytest.approx(s["efficiency"] * 0.52198, rel=1e-4) and hi == pytest.approx(
            s["efficiency"] * 1.48048, rel=1e-4
        )
    assert card["pairs"] and {(p["a"], p["b"]) for p in card["pairs"]} == {
        ("mle", f"{PLUGINS}:unbiased"),
        ("mle", f"{PLUGINS}:biased"),
        (f"{PLUGINS}:unbiased", f"{PLUGINS}:biased"),
    }
    assert {"score_s_curve.png", "score_error_vs_signal.png", "score.html"} <= {p.name for p in out.iterdir()}


def _cost_per_px(ds, i):
    """∂(α, γ)/∂(spot x, y), arcsec per px, at frame i, from the forward model (not the solver):
    the spot's response to α and γ inverted."""
    bench, g = ds.frame_bench(i), gimbal_of_truth(ds.truth(i))
    m = bench.mounting
    d = 1.0  # arcsec

    def spot(da, dg):
        b = bench.with_values({"mounting.alpha_arcsec": m.alpha_arcsec + da, "mounting.gamma_arcsec":
                               m.gamma_arcsec + dg})  # fmt: skip
        return np.array(predict_spot(b.geometry(), g, b.camera_model(), b.reticle_m()).spot_px)

    J = np.column_stack([(spot(d, 0) - spot(-d, 0)) / (2 * d), (spot(0, d) - spot(0, -d)) / (2 * d)])
    return np.linalg.inv(J)


def test_a_results_file_off_the_chief_ray_scores_that_bias_and_its_cost_in_alpha_gamma(
    dataset, tmp_path, capsys
):
    # Done when, 1: a results file offset from the chief-ray spot by (dx, dy) scores bias = (dx, dy)
    # and α, γ means = their cost through the solver (about 26.8″ per px on the default bench).
    ds = load_dataset(dataset)
    dx, dy = 0.2, -0.1
    lines = ["stem,x_px,y_px"] + [f"{ds.truth(i)['stem']},{ds.spot_px(i)[0] + dx!r},{ds.spot_px(i)[1] + dy!r}"
                                  for i in range(len(ds))]  # fmt: skip
    (tmp_path / "mine.csv").write_text("\n".join(lines) + "\n")
    assert main(["score", str(dataset), str(tmp_path / "mine.csv"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)["methods"]["mine"]
    assert s["bias_x_px"] == pytest.approx(dx, abs=1e-9) and s["bias_y_px"] == pytest.approx(dy, abs=1e-9)
    assert s["bias_x_ci95_px"] == pytest.approx([dx, dx], abs=1e-9)
    expected = np.mean([_cost_per_px(ds, i) @ (dx, dy) for i in range(len(ds))], axis=0)
    assert s["alpha_mean_arcsec"] == pytest.approx(expected[0], rel=0.01)
    assert s["gamma_mean_arcsec"] == pytest.approx(expected[1], rel=0.01)
    lo, hi = s["alpha_mean_ci95_arcsec"]
    assert lo <= s["alpha_mean_arcsec"] <= hi
    # Sign and size: the plate scale halved by the autocollimation, 13 µm / (2 · 50 mm) = 26.8″ per px.
    scale = math.hypot(s["alpha_mean_arcsec"], s["gamma_mean_arcsec"]) / math.hypot(dx, dy)
    assert scale == pytest.approx(26.8, rel=0.03)
    assert s["time_per_frame_s"] is None and s["pipeline_time_per_frame_s"] is None and s["pull_rms"] is None


def test_two_identical_results_files_differ_by_exactly_nothing(dataset, tmp_path, capsys):
    # Done when, 3: two methods that give identical centroids show a difference of exactly 0 and no
    # significance (p = 1): two identical results files side by side through score.
    ds = load_dataset(dataset)
    text = "stem,x_px,y_px\n" + "".join(
        f"{ds.truth(i)['stem']},{ds.light_px(i)[0] + 0.01},{ds.spot_px(i)[1]}\n" for i in range(len(ds))
    )
    for name in ("a.csv", "b.csv"):
        (tmp_path / name).write_text(text)
    capsys.readouterr()
    assert main(["score", str(dataset), str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--json"]) == 0
    [pair] = json.loads(capsys.readouterr().out)["pairs"]
    assert (pair["a"], pair["b"], pair["mean_difference_px2"], pair["p_value"]) == ("a", "b", 0.0, 1.0)
    assert (
        pair["mean_difference_ci95_px2"] == [0.0, 0.0]
        and pair["significant"] is False
        and pair["frames"] == 4
    )


def test_score_and_centroid_eval_write_one_form(dataset, tmp_path, capsys):
    # One form: the same tables, score.json keys, score_frames.csv columns and files from both commands.
    out = tmp_path / "ev"
    assert (
        main(["centroid-eval", "--dataset", str(dataset), "--out", str(out), "--json", "--methods", "mle"])
        == 0
    )
    card = json.loads(capsys.readouterr().out)
    assert card == json.loads((out / "score.json").read_text())
    rows = [r for r in _frames_csv(out / "score_frames.csv") if r["method"] == "mle"]
    lines = ["stem,x_px,y_px,sigma_px"] + [
        f"{r['stem']},{r['x_px']},{r['y_px']},{r['sigma_x_px']}" for r in rows
    ]
    (tmp_path / "mle.csv").write_text("\n".join(lines) + "\n")
    assert (
        main(["score", str(dataset), str(tmp_path / "mle.csv"), "--out", str(tmp_path / "sc"), "--json"]) == 0
    )
    capsys.readouterr()
    again = json.loads((tmp_path / "sc" / "score.json").read_text())
    assert set(again) == set(card) == {"dataset", "suite", "frames", "plan_frames", "methods", "pairs",
                                       "flat_field"}  # fmt: skip
    assert card["flat_field"] == "none" and again["flat_field"] is None  # a results file's pipeline: its own
    mine, theirs = again["methods"]["mle"], card["methods"]["mle"]
    assert set(mine) == set(theirs)
    for key in ("light_bias_x_px", "light_rms_px", "bias_y_px", "rms_px", "crb_rms_px", "efficiency",
                "alpha_mean_arcsec", "gamma_rms_arcsec"):  # fmt: skip
        assert mine[key] == pytest.approx(theirs[key], rel=1e-9), key
    assert sorted(p.name for p in (tmp_path / "sc").iterdir()) == sorted(p.name for p in out.iterdir())
    assert _frames_csv(tmp_path / "sc" / "score_frames.csv")[0].keys() == rows[0].keys()
    # The printed tables: the same titles from both commands.
    assert main(["score", str(dataset), str(tmp_path / "mle.csv")]) == 0
    printed = capsys.readouterr().out
    assert f"centroids scored on {dataset} (4 of 4 frames), against each frame's light" in printed
    assert "against the chief ray, through the exact solver" in printed
    assert not (out / "centroid_eval_dataset.json").exists()


def test_centroid_eval_flat_fields_the_frames_with_the_sensor_s_master_flat(dataset, tmp_path, capsys):
    # The set's sensor has the shipped 1 % PRNU: its master flat moves every frame's MLE, and the
    # scorecard says which flat the methods saw.
    cards = {}
    for choice in ("none", "sensor"):
        out = tmp_path / choice
        args = ["centroid-eval", "--dataset", str(dataset), "--methods", "mle", "--flat-field", choice]
        assert main([*args, "--out", str(out)]) == 0
        printed = capsys.readouterr().out
        assert ("flat-fielded by the sensor's master flat" in printed) == (choice == "sensor")
        cards[choice] = json.loads((out / "score.json").read_text())
        assert cards[choice]["flat_field"] == choice
    rows = {c: _frames_csv(tmp_path / c / "score_frames.csv") for c in cards}
    pairs = zip(rows["none"], rows["sensor"], strict=True)
    moved = [abs(float(a["x_px"]) - float(b["x_px"])) for a, b in pairs]
    assert len(moved) == 4 and min(moved) > 1e-5 and max(moved) < 0.05
    # The set's own bench says none (the default): without --flat-field the frames are read as they are.
    plain = ["centroid-eval", "--dataset", str(dataset), "--methods", "mle", "--out", str(tmp_path / "d")]
    assert main(plain) == 0
    capsys.readouterr()

    def untimed(rows):
        return [{k: v for k, v in r.items() if not k.endswith("time_s")} for r in rows]

    assert untimed(_frames_csv(tmp_path / "d" / "score_frames.csv")) == untimed(rows["none"])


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


@pytest.mark.slow  # an end-to-end job of 15–25 s on 2 cores: run by .ci/run's slow stage
def test_suites_are_fixed_plans_named_in_the_set_and_in_its_score(dataset, tmp_path, capsys, monkeypatch):
    # A suite's plan depends on its seed alone (every suite is planned in the slow test below).
    _, bench, edge, _ = suites.suite_plan("field-edge", 2)
    assert edge == suites.suite_plan("field-edge", 2)[2] != suites.suite_plan("field-edge", 1)[2]
    # field-edge's spots lie on the lit field's rim (the plan's own lit field): lit, but under
    # 30 % of the beam back.
    back = _lit(bench, {}).at(*np.array([s.target_px for s in edge]).T)
    assert np.all((back >= LIT_MIN_FRACTION) & (back < EDGE_MAX_FRACTION))
    # A suite fixes its bench and plan: other plan flags are refused in one line.
    for extra in (["--set", "render.spp=49"], ["--sampling", "grid"]):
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
    assert "suite tiny v3, 2 of 2 frames" in capsys.readouterr().out
    # The suite in part: its first frame, the very frame the whole suite begins with; the set and its
    # score say "1 of 2".
    assert main(["dataset", "--suite", "tiny", "--seed", "5", "--frames", "1", "--workers", "1", "--out",
                 str(tmp_path / "t1"), "--json"]) == 0  # fmt: skip
    capsys.readouterr()
    part = json.loads((tmp_path / "t1" / "plan.json").read_text())
    assert part["suite"] == {"name": "tiny", "version": 3, "seed": 5, "frames": 1, "plan_frames": 2}
    one = load_dataset(tmp_path / "t1")
    assert len(one) == 1 and one.truth(0)["dn_exr_sha256"] == ds.truth(0)["dn_exr_sha256"]
    assert (
        main(["score", str(tmp_path / "t1"), str(tmp_path / "r.csv"), "--json"]) == 2
    )  # frame 1 is not in it
    assert "frames not in" in capsys.readouterr().err
    (tmp_path / "r1.csv").write_text("\n".join(lines[:2]) + "\n")
    assert main(["score", str(tmp_path / "t1"), str(tmp_path / "r1.csv")]) == 0
    assert "suite tiny v3, 1 of 2 frames" in capsys.readouterr().out
    assert main(["dataset", "--suite", "tiny", "--frames", "3", "--out", str(tmp_path / "t3")]) == 2
    assert "the suite tiny has 2 frames" in capsys.readouterr().err


@pytest.mark.slow
def test_every_suite_plans_on_the_shipped_bench():
    for name, suite in suites.SUITES.items():
        s, bench, specs, tag = suites.suite_plan(name, seed=1)
        assert tag == {"name": name, "version": s.version, "seed": 1}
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


def test_a_fits_only_set_is_scored_from_its_fits_frames(dataset, tmp_path, capsys, dask_scheduler):
    # Issue 27: `dataset --files dn_fits,record_json`, then score and centroid-eval on what is there.
    # On the session's cluster: the local cluster's start is not what this test is about.
    tiny = [a for s in TINY for a in ("--set", s)]
    plan = ["dataset", "--frames", "4", "--sampling", "random", "--seed", "3", "--scheduler", dask_scheduler,
            *tiny]  # fmt: skip
    fits_set = tmp_path / "fits"
    assert main([*plan, "--out", str(fits_set), "--files", "dn_fits,record_json", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["rendered"] == 4
    frames = sorted(p.name for p in fits_set.glob("frame_*"))
    assert frames == [f"frame_{i:06d}{s}" for i in range(4) for s in (".json", "_dn.fits")]
    ds, full = load_dataset(fits_set), load_dataset(dataset)
    assert ds.files == ("record_json", "dn_fits") and ds.verify() == []
    assert not [c for c in ds.rows[0] if c.startswith(("dn_png", "dn_exr", "irradiance", "preview"))]
    for i in range(4):  # the same plan: the same DN as the full set's EXR, read from the FITS
        assert ds.truth(i)["dn_fits_sha256"] and ds.intact(i)
        assert np.array_equal(ds.image(i, "dn"), full.image(i, "dn"))
        assert ds.truth(i)["light_x_px"] == full.truth(i)["light_x_px"]
    with pytest.raises(ValueError, match="has no irradiance_exr file"):
        ds.image(0, "irradiance")
    # A results file scored against it; the Gaussian-equivalent bound needs the irradiance: none.
    lines = ["stem,x_px,y_px"] + [
        f"{t['stem']},{t['light_x_px'] + 0.1!r},{t['light_y_px']!r}" for t in (ds.truth(i) for i in range(4))
    ]
    (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
    assert (
        main(["score", str(fits_set), str(tmp_path / "r.csv"), "--out", str(tmp_path / "sc"), "--json"]) == 0
    )
    r = json.loads(capsys.readouterr().out)["methods"]["r"]
    assert (r["frames"], r["failures"]) == (4, 0) and r["light_bias_x_px"] == pytest.approx(0.1, abs=1e-9)
    assert 0 < r["crb_rms_px"] < 0.01 and r["crb_gauss_rms_px"] is None
    # centroid-eval on the FITS frames finds what it finds on the full set's EXR frames.
    for name, where in (("ev_fits", fits_set), ("ev_full", dataset)):
        assert main(["centroid-eval", "--dataset", str(where), "--out", str(tmp_path / name), "--json",
                     "--methods", "mle"]) == 0  # fmt: skip
        capsys.readouterr()
    xy = [[(r["x_px"], r["y_px"]) for r in _frames_csv(tmp_path / n / "score_frames.csv")]
          for n in ("ev_fits", "ev_full")]  # fmt: skip
    assert xy[0] == xy[1] and all(math.isfinite(float(x)) for x, _ in xy[0])
    # The same command resumes; the same plan with other files is another plan, refused in one line.
    assert main([*plan, "--out", str(fits_set), "--files", "record_json,dn_fits", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["resumed"] == 4
    assert json.loads((fits_set / "plan.json").read_text())["files"] == ["record_json", "dn_fits"]
    assert main([*plan, "--out", str(fits_set)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "files record_json,dn_fits → default" in err
    assert "files" not in json.loads((dataset / "plan.json").read_text())  # the default: as before --files
    # Rendered anew with the default files, it keeps no FITS frame of the other plan.
    assert main([*plan, "--out", str(fits_set), "--overwrite", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["rendered"] == 4
    assert not list(fits_set.glob("*.fits")) and load_dataset(fits_set).files == full.files


def test_a_set_without_dn_frames_is_refused_by_score_and_centroid_eval(tmp_path, capsys):
    tiny = [a for s in TINY for a in ("--set", s)]
    root = tmp_path / "irr"
    assert main(["dataset", "--frames", "1", "--workers", "1", *tiny, "--out", str(root), "--json",
                 "--files", "irradiance_exr,record_json"]) == 0  # fmt: skip
    capsys.readouterr()
    (tmp_path / "r.csv").write_text("stem,x_px,y_px\nframe_000000,30,30\n")
    ev = ["centroid-eval", "--dataset", str(root), "--out", str(tmp_path / "ev"), "--methods", "com"]
    for args in (["score", str(root), str(tmp_path / "r.csv")], ev):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "the set has no DN frames" in err and "dn_exr, dn_png, dn_fits" in err
