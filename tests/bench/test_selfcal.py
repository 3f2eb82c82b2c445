"""``avubench selfcal``: the plan before rendering, the whole chain on a small raster, files, errors."""

from __future__ import annotations

import csv
import json

import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies.selfcal import plan_selfcal

#: Truth the test chooses (α, γ, β_f), set on the bench with --set (BenchConfig.with_values underneath).
TRUTH = {"alpha_arcsec": 75.0, "gamma_arcsec": -55.0, "beta_f_arcsec": 90.0}


def test_plan_only_prints_the_expected_sigma_and_renders_nothing(capsys, tmp_path):
    assert main(["selfcal", "--plan-only", "--json", "--set", "selfcal.frames_per_attitude=25"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert len(plan["attitudes"]) == 9 and plan["rejected"] == {}
    sigma = plan["expected"]["sigma"]
    # the figure on the default bench: σ(β_f) ≤ 20″, α and γ to a tenth of an arcsecond
    assert sigma["beta_f"] <= 20.0 and max(sigma["alpha"], sigma["gamma"]) < 0.1
    assert set(plan["identifiable"]) == {"alpha", "gamma", "beta_f"}
    assert not list(tmp_path.iterdir())


def test_plan_respects_the_lit_field_and_d_optimal_choice():
    bench = load_bench().with_values({"selfcal.raster_size": 5, "selfcal.raster_step_arcsec": 2500.0})
    plan = plan_selfcal(bench)
    # ±5000″ corners return too little of the beam: the lit field rejects them
    assert plan.rejected.get("not lit", 0) > 0
    assert all(a.lit_fraction >= bench.selfcal.min_lit_fraction for a in plan.attitudes)
    opt = plan_selfcal(bench.with_values({"selfcal.optimise": True, "selfcal.attitudes": 6}))
    assert len(opt.attitudes) == 6 and opt.optimised
    assert opt.expected.sigma["beta_f"] < plan.expected.sigma["beta_f"] * (len(plan.attitudes) / 6) ** 0.5


def test_selfcal_recovers_the_chosen_truth_through_the_whole_chain(capsys, tmp_path):
    out = tmp_path / "sc"
    argv = ["selfcal", "--out", str(out), "--json", "--set", "selfcal.raster_size=2",
            "--set", "selfcal.frames_per_attitude=1"]  # fmt: skip
    for k, v in TRUTH.items():
        argv += ["--set", f"mounting.{k}={v}"]
    assert main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    on_disk = json.loads((out / "selfcal.json").read_text())
    assert on_disk["estimates"] == rep["estimates"]
    assert {"estimates", "attitudes", "frames", "condition_number", "correlations", "identifiable",
            "unidentifiable"} <= set(rep)  # fmt: skip
    assert rep["attitudes"] == 4 and rep["frames"] == 4
    planned = plan_selfcal(load_bench(overrides=[a for a in argv[5::2]]))
    assert rep["rank"] == planned.expected.rank == 3  # what --plan-only says is what the run has
    for key, truth in TRUTH.items():
        e = rep["estimates"][key]
        assert e["truth"] == truth and e["sigma"] > 0
        assert abs(e["value"] - truth) <= 3.0 * e["sigma"], (key, e)
    # the fit started from the nominal mounting, not from the truth
    assert all(rep["estimates"][k]["start"] == 0.0 for k in TRUTH)
    with open(out / "selfcal_frames.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 and {"x_px", "residual_x_px", "vignetting_shift_x_px"} <= set(rows[0])
    html = (out / "selfcal.html").read_text()
    assert html.count("data:image/png;base64,") >= 2
    # the whole error: the fit's σ and more (the centroid's systematic, the per-instrument errors)
    budget = {r["source"]: r for r in rep["uncertainty_budget"]}
    for key in TRUTH:
        res = rep["result"][key]
        # the fit, corrected for the centroid's systematic error the noise-free frames show
        assert res["value"] == pytest.approx(rep["estimates"][key]["value"] + rep["corrections"][key])
        assert res["u"] > rep["estimates"][key]["sigma"] and res["U"] == pytest.approx(res["k"] * res["u"])
        assert res["u"] ** 2 == pytest.approx(sum(r[f"contribution_{key}"] ** 2 for r in budget.values()))
    # the mirror's passport passes one to one into α (h_KE into γ), as the chain says
    assert budget["mirror passport A_KE"]["sensitivity_alpha"] == pytest.approx(1.0, abs=1e-3)
    assert budget["mirror passport h_KE"]["sensitivity_gamma"] == pytest.approx(1.0, abs=1e-3)
    sys_px = rep["systematic_px"]
    assert len(sys_px) == 4 and all(0 < abs(v) < 0.2 for xy in sys_px for v in xy)
    assert "Uncertainty budget of the self-calibration" in html


def test_an_attitude_whose_noise_free_frame_has_no_centroid_is_flagged_not_zeroed(
    capsys, tmp_path, monkeypatch
):
    # Where the method finds nothing on an attitude's noise-free frame its systematic is unknown: it
    # is named (systematic_missing, null, the table's note), left out of the budget's RMS, and its
    # frames are not corrected, rather than taken as a systematic of exactly 0 px.
    from avubench.bench.studies import selfcal

    real = selfcal.attitude_systematics

    def first_unknown(*args, **kwargs):
        out = real(*args, **kwargs)
        out[0] = float("nan")
        return out

    monkeypatch.setattr(selfcal, "attitude_systematics", first_unknown)
    argv = ["selfcal", "--out", str(tmp_path / "sc"), "--set", "selfcal.raster_size=2",
            "--set", "selfcal.frames_per_attitude=1"]  # fmt: skip
    assert main(argv) == 0
    assert "NOT corrected at 1 attitude(s) whose noise-free frame gave no centroid" in capsys.readouterr().out
    rep = json.loads((tmp_path / "sc" / "selfcal.json").read_text())
    assert rep["systematic_missing"] == [0] and rep["systematic_px"][0] == [None, None]
    known = [xy for xy in rep["systematic_px"][1:]]
    u_sys = (sum(x * x + y * y for x, y in known) / len(known)) ** 0.5
    row = next(r for r in rep["uncertainty_budget"] if r["source"].startswith("centroid systematic"))
    assert row["u"] == pytest.approx(u_sys, rel=1e-12)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["selfcal"], "give --out DIR"),
        (["selfcal", "--plan-only", "--set", "selfcal.estimate=['alpha','alpha']"], "distinct names"),
        (["selfcal", "--plan-only", "--set", "selfcal.min_lit_fraction=1.0"], "no candidate attitude"),
        # A degenerate raster: refused before rendering, the parameters it cannot determine named.
        (["selfcal", "--out", "x", "--set", "selfcal.raster_size=1"],
         "the plan's 1 attitudes cannot determine alpha_arcsec, gamma_arcsec, beta_f_arcsec (rank 2 of 3"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line(capsys, tmp_path, argv, message, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())  # nothing rendered, nothing written


def test_plan_only_and_the_run_agree_on_rank(capsys):
    assert main(["selfcal", "--plan-only", "--json", "--set", "selfcal.raster_size=1"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["expected"]["rank"] == 2 and plan["expected"]["condition_number"] is None  # inf: not JSON
    assert plan["identifiable"] == []  # and the run refuses it (test_bad_input_is_one_line)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [31, 32, 33])
def test_the_whole_error_covers_the_whole_chain_over_seeds(capsys, tmp_path, seed):
    """The default raster, 5 frames per attitude, β_f = 0: for each seed, α̂, γ̂, β̂_f lie within their
    U of the truth (the issue's three default-plan runs gave β̂_f −1.97, −4.16, −1.47″ against a
    fit σ of 3.85″ and a systematic of −3.7″ the fit's σ leaves out)."""
    out = tmp_path / "sc"
    argv = ["selfcal", "--out", str(out), "--json", "--set", "selfcal.frames_per_attitude=5",
            "--set", f"selfcal.seed={seed}"]  # fmt: skip
    assert main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    for key in ("alpha_arcsec", "gamma_arcsec", "beta_f_arcsec"):
        res, truth = rep["result"][key], rep["estimates"][key]["truth"]
        assert abs(res["value"] - truth) <= res["U"], (key, res, truth)


def test_selfcal_fits_the_focal_length_behind_the_real_objective():
    # The real-objective bench derives camera.focal_length_mm from its prescription: the fitted bench
    # that renders the centroid systematics keeps the lens's (a fitted f cannot go into a
    # prescription), where it used to set the fit's value and be refused in one line.
    from avubench.bench.studies.selfcal import run_selfcal, selfcal_model
    from avubench.bench.studies.selfcal_uncertainty import fitted_bench

    lens = load_bench("benches/star-camera-real-objective.toml").with_values({
        "selfcal.raster_size": 2, "selfcal.frames_per_attitude": 1, "selfcal.raster_step_arcsec": 2000.0,
        "selfcal.estimate": ["alpha", "gamma", "beta_f", "focal_length"],
    })  # fmt: skip
    model = selfcal_model(lens)
    x = model.nominal().copy()
    x[model.names.index("focal_length")] += 40.0  # µm
    kept = fitted_bench(lens, model, x)
    assert kept.camera.objective == "double-gauss-50" and kept.camera == lens.camera
    thin = lens.thin_reference()
    assert fitted_bench(thin, selfcal_model(thin), x).camera.focal_length_mm == pytest.approx(
        lens.camera.focal_length_mm + 0.040, abs=1e-9
    )
    rep = run_selfcal(lens).to_json()
    f = rep["estimates"]["focal_length_um"]
    assert f["truth"] == pytest.approx(lens.camera.focal_length_mm * 1e3, rel=1e-12)  # the derived EFL
    for key in ("alpha_arcsec", "gamma_arcsec", "focal_length_um"):
        e = rep["estimates"][key]
        assert e["sigma"] > 0 and abs(e["value"] - e["truth"]) <= 3.0 * e["sigma"], (key, e)
    assert not rep["systematic_missing"]
