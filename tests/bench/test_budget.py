"""The error budget: sources switched one at a time, paired with the floor, against the sensitivities."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import BenchConfig, load_bench
from avubench.bench.studies.budget import (
    OBJECTIVE,
    SOURCES,
    BudgetResult,
    _budget_bench,
    _is_on,
    error_budget,
)
from avubench.bench.studies.launch import instrument_draw, plan_launch
from avubench.optics.units import to_arcsec
from tests.bench.conftest import BUDGET_TINY as TINY
from tests.words import misworded


@pytest.fixture
def budget(tiny_budget: BudgetResult) -> BudgetResult:
    return tiny_budget


def _run(budget: BudgetResult, run: str) -> list[dict]:
    return [r for r in budget.frames if r["run"] == run]


def test_a_run_switches_on_only_its_source() -> None:
    bench = load_bench(overrides=TINY)
    noise = next(s for s in SOURCES if s.name == "angle_sensor_noise")
    b = _budget_bench(bench, (noise,))
    assert b.campaign.sensor_noise_arcsec == bench.campaign.sensor_noise_arcsec > 0
    assert b.campaign.jitter_arcsec == b.campaign.restab_arcsec == b.campaign.flicker_percent == 0
    assert not b.sensor_models.shot_noise and not b.sensor_models.read_noise
    assert b.sensor_models.diffraction and b.sensor_models.adc  # the spot's optics and the read-out stay
    assert b.effects.defocus and not b.effects.vignetting and not b.effects.reflectance
    assert b.campaign.frames_per_segment == 2
    everything = _budget_bench(bench, SOURCES)
    assert everything.sensor_models == bench.sensor_models and everything.campaign.thermal_arcsec == 1.0


@pytest.mark.parametrize(
    ("shared", "per_axis", "source"),
    [
        ("campaign.sensor_noise_arcsec", "campaign.sensor_noise_psi_arcsec", "angle_sensor_noise"),
        ("campaign.thermal_arcsec", "campaign.thermal_gamma_arcsec", "thermal"),
        ("campaign.passport_sigma_arcsec", "campaign.passport_h_sigma_arcsec", "passport"),
    ],
)
def test_a_source_whose_values_all_resolve_to_zero_is_not_run(shared, per_axis, source) -> None:
    # The sources the budget runs are those _is_on (error_budget's loop); the per-axis key left
    # absent takes the shared key's 0, so --set shared=0 runs no such source.
    def runs(bench) -> set[str]:
        return {s.name for s in SOURCES if _is_on(bench, s)}

    default = load_bench()
    assert source in runs(default)
    zero = load_bench(overrides=[f"{shared}=0"])
    assert zero.resolved(per_axis) == 0.0
    assert runs(zero) == runs(default) - {source}
    # Files of before: the per-axis key's −1 was "as the shared key", and is still.
    assert source not in runs(load_bench(overrides=[f"{shared}=0", f"{per_axis}=-1"]))
    # The per-axis key set on its own keeps the source on; both at 0 switch it off.
    assert source in runs(zero.with_values({per_axis: 0.5}))
    assert source not in runs(default.with_values({shared: 0.0, per_axis: 0.0}))
    # The floor run (every source off) sets what the source stands for to 0 on both axes.
    off = _budget_bench(default, ())
    assert off.resolved(shared) == off.resolved(per_axis) == 0.0 and not runs(off)


def test_budget_runs_each_source_that_is_on(budget: BudgetResult) -> None:
    names = [e.source for e in budget.sources]
    # Every source, the floor and all together, and vignetting once more with the pipeline's other choice.
    assert names[0] == "floor" and names[-1] == "all" and len(names) == len(SOURCES) + 3
    assert names[names.index("optics_vignetting") + 1] == "optics_vignetting_corrected"
    wander = budget.entry("wander")
    assert not wander.run and wander.note == "off in this bench"  # σ 0 in the default bench
    assert budget.protocol.frames_per_run == 2 * 3 * 2
    off = {e.source for e in budget.sources if not e.run}
    assert off == {
        "wander",
        "optics_second_surface",
        "optics_figure_error",
        "optics_stray_light",
        "detector_charge_diffusion",  # off in the default bench
        "detector_intra_pixel",
        "objective",  # the default bench's objective is the thin lens: its own reference
    }
    assert budget.entry("objective").settings == {"camera.objective": "thin"}
    # The passport error is fixed per instrument: every frame of the run carries the one draw,
    # one to one (A_KE into α, h_KE into γ) and with its sign (the solver believes the passport,
    # so the estimate is off by −d): the mean of the run's paired difference from the floor is −d.
    # (Its RMS also holds the render's own noise, which a spot moved by a few hundredths of an
    # arcsecond samples anew: ≈ 0.04″ here.)
    drawn = instrument_draw(load_bench(overrides=TINY)).passport
    for ang, d in zip(("alpha", "gamma"), drawn, strict=True):
        diff = [p[f"exact_{ang}_error_arcsec"] - f[f"exact_{ang}_error_arcsec"]
                for p, f in zip(_run(budget, "passport"), _run(budget, "floor"), strict=True)]  # fmt: skip
        assert np.mean(diff) == pytest.approx(-d, abs=0.02), ang
    assert budget.protocol.runs == len(SOURCES) + 3 - len(off)
    floor = budget.entry("floor")
    assert floor.contribution_arcsec["exact"]["alpha"] == 0.0
    # Every frame was measured, and none saturated: the floor's brighter spot (no vignetting, a
    # perfect mirror) still fits.
    assert all(e.summary["exact"]["alpha"].lost_frames == 0 for e in budget.sources if e.run)
    assert not budget.saturated_runs
    runs = {e.source for e in budget.sources if e.run}
    assert {"optics_vignetting", "optics_reflectance", "detector_shot_noise"} <= runs
    assert "optics_stray_light" not in runs  # off in the default bench
    # The paper solver's method error at the segments' 300″ offsets is in the floor: 0.1…1″
    # (METHOD.md §6), far above the exact solver's floor there.
    paper, exact = floor.summary["paper"]["alpha"].rms_arcsec, floor.summary["exact"]["alpha"].rms_arcsec
    assert 0.05 < paper < 2.0 and paper > 2 * exact


LENS_BENCH = "benches/star-camera-real-objective.toml"
_lens_cache: dict[str, BudgetResult] = {}


def _objective_only(bench_path: str) -> tuple[BudgetResult, BenchConfig]:
    """The budget of ``bench_path`` under TINY with every source off but the objective (3 runs of
    12 frames: the floor, the objective, all together), and that bench; computed once."""
    objective = next(s for s in SOURCES if s.name == OBJECTIVE)
    bench = _budget_bench(load_bench(bench_path, TINY), (objective,))
    if bench_path not in _lens_cache:
        _lens_cache[bench_path] = error_budget(bench)
    return _lens_cache[bench_path], bench


def test_the_objective_is_a_source_behind_a_prescription_and_its_off_state_is_the_thin_lens() -> None:
    objective = next(s for s in SOURCES if s.name == OBJECTIVE)
    assert not _is_on(load_bench(overrides=TINY), objective)  # the thin lens is its own reference
    lens = load_bench(LENS_BENCH, TINY)
    assert _is_on(lens, objective)
    floor = _budget_bench(lens, ())
    assert floor.camera.objective == "thin" and floor.instrument().objective is None
    # The thin lens of the prescription's EFL and entrance pupil at 650 nm (LENS.md), not the
    # thin default's 50 mm and 25 mm.
    assert floor.camera.focal_length_mm == lens.camera.focal_length_mm == pytest.approx(50.0788, abs=1e-4)
    assert floor.camera.entrance_pupil_mm == lens.camera.entrance_pupil_mm == pytest.approx(24.9671, abs=1e-4)
    assert _budget_bench(lens, (objective,)).camera == lens.camera
    assert _budget_bench(lens, SOURCES).camera == lens.camera


def test_the_objective_runs_in_the_budgets_monte_carlo() -> None:
    budget, bench = _objective_only(LENS_BENCH)
    assert [e.source for e in budget.sources if e.run] == ["floor", "objective", "all"]
    entry = budget.entry("objective")
    assert entry.settings == {"camera.objective": "double-gauss-50"}
    assert all(e.summary["exact"]["alpha"].lost_frames == 0 for e in budget.sources if e.run)
    # The floor is the thin reference's own floor, frame for frame (same seeds, same bench values).
    thin = error_budget(bench.thin_reference())
    for mine, ref in zip(_run(budget, "floor"), _run(thin, "floor"), strict=True):
        assert (mine["x_px"], mine["y_px"]) == (ref["x_px"], ref["y_px"])
    # The objective moves the spot: every frame's centre differs from the floor's (its distortion,
    # its double pass's spherical aberration and the lens's noisier render at these few samples).
    moved = [math.hypot(o["x_px"] - f["x_px"], o["y_px"] - f["y_px"])
             for o, f in zip(_run(budget, "objective"), _run(budget, "floor"), strict=True)]  # fmt: skip
    assert min(moved) > 1e-4
    for ang in ("alpha", "gamma"):
        assert entry.contribution_arcsec["exact"][ang] > 0.0
        # The only source: all together is the objective's run, frame for frame.
        assert budget.entry("all").summary["exact"][ang] == entry.summary["exact"][ang]
    assert "objective = double-gauss-50" in str(budget.table())


def test_the_vignetting_row_with_the_return_shift_taken_off_costs_less(budget: BudgetResult) -> None:
    # At the segments' 300″ offsets the clipped return is off the chief ray by ~0.01 px (~0.3″);
    # the shift the known geometry predicts, taken off, leaves its prediction's error (~0.07″).
    plain, fixed = budget.entry("optics_vignetting"), budget.entry("optics_vignetting_corrected")
    assert fixed.settings == {"effects.vignetting": True, "pipeline.correct_return_shift": True}
    assert "pipeline.correct_return_shift" not in plain.settings
    for ang in ("alpha", "gamma"):
        assert plain.contribution_arcsec["exact"][ang] > 0.15
        assert fixed.contribution_arcsec["exact"][ang] < 0.5 * plain.contribution_arcsec["exact"][ang], ang
    # The floor (no vignetting) takes nothing off even where the bench asks for it: nothing to take off.
    asks = load_bench(overrides=[*TINY, "pipeline.correct_return_shift=true"])
    assert not _budget_bench(asks, ()).pipeline.correct_return_shift


def test_sensor_noise_contribution_is_the_sensitivities_times_the_drawn_noise(budget: BudgetResult) -> None:
    # The sensor-noise run differs from the floor only by the readings (same seeds, same spot):
    # per frame, its error minus the floor's must be Σ ∂α̂/∂(reading_k) · (reading_k − true_k).
    bench = load_bench(overrides=TINY)
    noise = next(s for s in SOURCES if s.name == "angle_sensor_noise")
    b = _budget_bench(bench, (noise,))
    plan = [d for k in range(bench.budget.launches) for d in plan_launch(b, k)]
    frames = {run: [r for r in budget.frames if r["run"] == run] for run in ("floor", noise.name)}
    jac = budget.sensitivities["exact"].best
    for ang in ("alpha", "gamma"):
        got = np.array([s[f"exact_{ang}_error_arcsec"] - f[f"exact_{ang}_error_arcsec"]
                        for s, f in zip(frames[noise.name], frames["floor"], strict=True)])  # fmt: skip
        want = np.array(
            [sum(jac[ang][f"reading_{k}"] * to_arcsec(getattr(d.readings, k) - getattr(d.true_gimbal, k))
                 for k in ("phi", "psi", "theta")) for d in plan]
        )  # fmt: skip
        assert np.abs(want).max() > 0.3  # the noise really is there (σ 1″)
        np.testing.assert_allclose(got, want, atol=0.01)


def test_all_together_is_the_floor_and_the_sources_means_signed_scatter_in_quadrature(
    budget: BudgetResult,
) -> None:
    # The sources fixed per instrument (passport, bore knowledge, sensor zero) are one signed
    # draw per run, shared by every frame: they add to the mean with their signs, and only the
    # scatter about the mean adds in quadrature.
    every = budget.entry("all")
    alone = [e.source for e in budget.sources if e.run and e.source not in ("floor", "all")]

    def err(run: str, solver: str, ang: str) -> np.ndarray:
        return np.array([r[f"{solver}_{ang}_error_arcsec"] for r in budget.frames if r["run"] == run])

    for solver in ("paper", "exact"):
        for ang in ("alpha", "gamma"):
            combined = budget.floor_plus_sources_rss_arcsec[solver][ang]
            rms = every.summary[solver][ang].rms_arcsec
            assert rms == pytest.approx(combined, rel=0.35), (solver, ang)  # 12 frames: loose, but not blind
            # The means add: the all-together run's mean error is the floor's plus each source's
            # paired mean difference (to the sources' interaction, ≈ 0.1″ here), but for the
            # quantisation: alone its error is one fixed offset per frame, with the 1″ sensor noise
            # it is dithered to zero mean (0.5″ step), so it adds no mean all together.
            floor = err("floor", solver, ang)
            linear = [n for n in alone if n != "angle_sensor_quantum"]
            signed = floor.mean() + sum((err(n, solver, ang) - floor).mean() for n in linear)
            assert err("all", solver, ang).mean() == pytest.approx(signed, abs=0.25), (solver, ang)
    # The fixed draws are not small here: γ's mean error all together is far from zero.
    assert abs(err("all", "exact", "gamma").mean()) > 0.5


def test_tables_are_flat(budget: BudgetResult) -> None:
    rows = budget.rows()
    assert len(rows) == len(budget.sources) * 4 and len({tuple(r) for r in rows}) == 1
    sens = budget.sensitivities.rows()
    assert {r["parameter"] for r in sens} >= {"reading_phi", "centroid_x", "roll_beta_f"}
    assert all(math.isfinite(r["d_alpha_finite_difference_arcsec_per_unit"]) for r in sens)
    # The JSON form keeps its keys: a run's summary, a skipped source's note.
    js = budget.to_json()
    keys = {"protocol", "sources", "combined_arcsec", "floor_plus_sources_rss_arcsec", "additivity"}
    assert set(js) == keys | {"sensitivities"}
    # The combination is all together; the sum of the parts stands beside it, labelled, with the gap.
    assert js["combined_arcsec"]["exact"]["alpha"] == budget.entry("all").summary["exact"]["alpha"].rms_arcsec
    gap = js["additivity"]["exact"]["gamma"]
    assert gap["difference_arcsec"] == gap["all_together_rms_arcsec"] - gap["sum_of_parts_arcsec"]
    labels = [r[0] for r in budget.table().rows]
    assert (
        labels[-1].endswith("not the combination")
        and "The combined figure is all together" in budget.table().note
    )
    # A source fixed per instrument says so, and shows its σ (the linear one) beside its one draw.
    passport = next(e for e in js["sources"] if e["source"] == "passport")
    assert passport["fixed_per_instrument"] and passport["linear_sigma_arcsec"]["exact"]["alpha"] > 1.0
    assert not next(e for e in js["sources"] if e["source"] == "flicker")["fixed_per_instrument"]
    assert any(lab.startswith("mirror passport error") and "its σ, linear" in lab for lab in labels)
    assert js["sources"][0]["summary"]["exact"]["alpha"]["rms_arcsec"] == floor_rms(budget)
    assert next(e for e in js["sources"] if not e["run"])["note"] == "off in this bench"


def floor_rms(budget: BudgetResult) -> float:
    return budget.entry("floor").summary["exact"]["alpha"].rms_arcsec


def test_one_table_serves_the_terminal_and_the_report(budget: BudgetResult) -> None:
    from avubench.bench.output.report import html_table

    table = budget.table()
    assert len(table.rows) == len(budget.sources) + 1  # every source, and floor and sources combined
    floor = table.rows[0]
    assert floor[0] == "none (the floor)" and floor[2] == floor_rms(budget)
    page = html_table(table)
    assert page.count("<tr>") == len(table.rows) + 1 and f"{floor_rms(budget):.3f}" in page
    assert misworded("\n".join(str(t) for t in budget.tables())) == []  # titles, columns, rows (issue 22)


def test_budget_cli_writes_tables_and_report(tmp_path, capsys, monkeypatch, budget) -> None:
    """The command's own work: its --set reach the study, whose result (the shared tiny budget, the
    same study: computing another one here cost 12 s) it saves, prints and checks."""
    import avubench.bench.studies.budget as study

    asked = []
    monkeypatch.setattr(study, "run_budget", lambda bench, *a, **k: asked.append(bench) or budget)
    sets = [a for o in [*TINY, "budget.frames_per_segment=2", "campaign.segments=1"] for a in ("--set", o)]
    assert main(["budget", *sets, "--out", str(tmp_path), "--json"]) == 0
    assert [(b.budget.frames_per_segment, b.campaign.segments) for b in asked] == [(2, 1)]
    got = json.loads(capsys.readouterr().out)
    assert got["sources"][0]["source"] == "floor" and "frames" not in got
    assert json.loads((tmp_path / "budget.json").read_text()) == got
    frames = (tmp_path / "budget_frames.csv").read_text().splitlines()
    assert len(frames) == 1 + got["protocol"]["runs"] * got["protocol"]["frames_per_run"]
    assert len((tmp_path / "budget.csv").read_text().splitlines()) == 1 + 4 * len(got["sources"])
    assert "reading_phi" in (tmp_path / "sensitivities.csv").read_text()
    page = (tmp_path / "budget.html").read_text(encoding="utf-8")
    assert "gimbal attitude (gimbal section), exact solver" in page and "Error budget" in page
    assert misworded(page) == []  # the paper, the legacy stand, ПО and КЭ (issue 22)


def test_budget_cli_refuses_a_one_launch_budget(tmp_path, capsys) -> None:
    assert main(["budget", "--set", "budget.launches=1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "budget.launches" in err


def test_sensitivities_fall_back_to_differences_with_a_note(monkeypatch) -> None:
    from avubench.bench.studies import budget as budget_mod

    distorted = load_bench(overrides=["camera.distortion_k1=0.01"])
    sens = budget_mod.sensitivities(distorted)
    assert sens.backend is None and "distortion" in sens.autodiff_note
    assert sens["exact"].autodiff is None and sens["exact"].max_abs_difference is None
    # Distortion changes the plate scale off axis, but the centroid still maps to about half a pixel.
    assert 26.0 < sens["exact"].finite_difference["alpha"]["centroid_x"] < 27.6
    monkeypatch.setattr("avubench.scenes.variant.autodiff_backend", lambda: None)
    plain = budget_mod.sensitivities(load_bench())
    assert plain.backend is None and "no drjit autodiff backend" in plain.autodiff_note
    rows = plain.rows()
    assert all(math.isnan(r["d_alpha_autodiff_arcsec_per_unit"]) for r in rows)
