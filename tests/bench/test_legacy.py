"""The legacy star-simulator stand: Wahba's problem, its draws, and ``avubench compare``."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.output.table import interval_text
from avubench.bench.statistics import sigma_ci95
from avubench.bench.studies.compare import run_compare
from avubench.bench.studies.legacy import _small_rotation, nominal_stars, stand_draw, wahba
from tests.words import misworded

TINY = ["camera.width_px=256", "camera.height_px=256", "legacy.ring_radius_deg=1", "legacy.measurements=2",
        "render.spp=1369"]  # fmt: skip


def test_wahba_recovers_a_rotation_from_noisy_directions():
    rng = np.random.default_rng(1)
    C = _small_rotation(np.array([0.3, -0.2, 0.5]))
    ref = rng.normal(size=(6, 3))
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    assert np.allclose(wahba(ref @ C.T, ref), C, atol=1e-12)
    assert np.linalg.det(wahba(ref @ C.T + 1e-3 * rng.normal(size=ref.shape), ref)) == pytest.approx(1.0)


def test_simulators_sit_on_the_line_of_sight_and_a_ring():
    b = load_bench()
    s = nominal_stars(b)
    los = b.geometry().C_NOM().T @ np.array([0.0, 0.0, 1.0])
    assert len(s) == 5 and np.allclose(s[0], los)
    assert np.allclose(np.degrees(np.arccos(s[1:] @ los)), 5.0)


def test_a_perfect_stand_measures_the_mounting_and_an_aligned_one_errs_by_its_alignment():
    exact = stand_draw(load_bench(overrides=[*TINY, "legacy.alignment_sigma_arcsec=0"]), 0)
    # Left: the small star's S-curve and noise, a fraction of an arcsecond.
    assert abs(exact["alpha_error_arcsec"]) < 1.0 and abs(exact["gamma_error_arcsec"]) < 1.0
    errs = [stand_draw(load_bench(overrides=TINY), k)["alpha_error_arcsec"] for k in range(3)]
    assert max(map(abs, errs)) > 2.0  # 15″ of alignment per simulator shows


def test_compare_writes_both_methods(tmp_path, capsys):
    sets = [a for o in [*TINY, "campaign.frames_per_segment=2"] for a in ("--set", o)]
    assert main(["compare", *sets, "--out", str(tmp_path), "--launches", "2", "--draws", "2", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert set(rep) >= {"autocollimation", "legacy_stand"}
    assert rep["autocollimation"]["errors"]["beta"] is None and rep["legacy_stand"]["sees_beta"]
    # self-calibration's β_f beside the stand's: the plan's σ, a few arcseconds on this bench
    assert 0.0 < rep["selfcal"]["beta_f_sigma_arcsec"] <= 20.0 and rep["selfcal"]["predicted"]
    assert json.loads((tmp_path / "compare.json").read_text())["legacy_stand"]["draws"] == 2
    # Every σ with its 95 % interval, χ² with the dof it states: the stand's 2 draws (1 dof), the
    # method's 2 launches (1 dof); σ is the sample σ of the written draws' errors.
    draws = list(
        csv.DictReader((tmp_path / "legacy_stand_draws.csv").read_text(encoding="utf-8").splitlines())
    )
    for part, n in (("legacy_stand", 2), ("autocollimation", 2)):
        for ang, e in rep[part]["errors"].items():
            if e is None:
                continue
            assert e["sigma_dof"] == n - 1 and e["sigma_ci95_arcsec"] == list(
                sigma_ci95(e["sigma_arcsec"], n - 1)
            )
            lo, hi = e["sigma_ci95_arcsec"]
            assert lo < e["sigma_arcsec"] < hi and hi > 10 * e["sigma_arcsec"]  # 1 dof: a wide interval
            assert e["limit_arcsec"] == pytest.approx(
                abs(e["mean_arcsec"]) + 3 * e["sigma_arcsec"], rel=1e-12
            )
            if part == "legacy_stand":
                errs = [float(r[f"{ang}_error_arcsec"]) for r in draws]
                assert e["sigma_arcsec"] == pytest.approx(float(np.std(errs, ddof=1)), rel=1e-12)
    page = (tmp_path / "compare.html").read_text(encoding="utf-8")
    stand_alpha = rep["legacy_stand"]["errors"]["alpha"]
    assert "σ&#x27;s 95 % interval" in page and interval_text(stand_alpha["sigma_ci95_arcsec"]) in page
    assert "the stand&#x27;s 2 draws, 1 dof" in page
    assert "not observable" in page and page.count("data:image/png;base64,") == 1 and "<script" not in page
    assert misworded(page) == [] and "ПО" in page  # the paper, the legacy stand, ПО and КЭ (issue 22)


def test_compare_runs_behind_the_real_objective_and_its_stars_go_through_it():
    # Both methods on the real-objective bench (small): the stand's stars are imaged through the
    # double Gauss (scenes/star.py; tests/scenes/test_star_objective.py checks where), so its draws,
    # same seeds, differ from those of the thin reference of the same EFL and pupil.
    lens = load_bench("benches/star-camera-real-objective.toml", [*TINY, "campaign.frames_per_segment=2"])
    result = run_compare(lens, launches=2, draws=2)
    thin = run_compare(lens.thin_reference(), launches=2, draws=2)
    for r in (result, thin):
        assert all(np.isfinite(r.errors[a].rms_arcsec) for a in ("alpha", "gamma"))
        assert all(np.isfinite(r.stand.errors[a].rms_arcsec) for a in ("alpha", "gamma", "beta"))
    for mine, ref in zip(result.stand.rows, thin.stand.rows, strict=True):
        assert mine["draw"] == ref["draw"] and mine["alpha_error_arcsec"] != ref["alpha_error_arcsec"]
    # The stars' light moved by a fraction of a pixel at this 1° ring (53.6″ per px): the stand's
    # errors stay within a few arcseconds of the thin reference's, draw by draw.
    for mine, ref in zip(result.stand.rows, thin.stand.rows, strict=True):
        for ang in ("alpha", "gamma"):
            assert abs(mine[f"{ang}_error_arcsec"] - ref[f"{ang}_error_arcsec"]) < 10.0
