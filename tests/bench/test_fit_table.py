"""fit-table: error-source magnitudes recovered from a campaign's σ table; the paper's table fitted;
the passport error, fixed per instrument, in autocollimation's accuracy, not in its σ."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies.launch import instrument_draw
from tests.bench.test_launch import QUIET, TINY

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from avubench.bench.statistics import sigma_ci95
from avubench.bench.studies.fit_table import CELLS, PAPER_TABLE_FILE

#: Magnitudes of the tests' choosing (not the defaults): 2″ of angle-sensor noise, a thermal
#: change of 3″ in α and 1.5″ in γ; everything else quiet.
CHOSEN = {
    "campaign.sensor_noise_arcsec": 2.0,
    "campaign.thermal_arcsec": 3.0,
    "campaign.thermal_gamma_arcsec": 1.5,
}
#: One segment of four frames; 361 = 19² samples per pixel (the render's own noise stays far
#: below the chosen sources').
SETS = [*TINY, *QUIET, "campaign.segments=1", "campaign.frames_per_segment=4", "render.spp=361"]
#: Where the fit starts: the chosen sources far from their truth, so a fitted bench that
#: reproduces the table does so by the fit's values.
START = [f"{k}={v}" for k, v in zip(CHOSEN, (0.3, 0.2, 8.0), strict=True)]
LAUNCHES = 16
#: The campaigns' centroid: a least-squares Gaussian, ten times faster than the MLE; the
#: statistics, not the centroid, are under test (both campaigns use it).
FAST = ["--method", "gauss"]


def _sets(values: list[str]) -> list[str]:
    return [a for s in values for a in ("--set", s)]


def _cells(table_toml: Path) -> dict[str, float]:
    data = tomllib.loads(table_toml.read_text())
    (inst,) = data["instrument"]
    return {c: inst[c] for c in CELLS}


@pytest.fixture(scope="module")
def measured(tmp_path_factory) -> Path:
    """The table.toml of a campaign of :data:`LAUNCHES` launches at the chosen magnitudes."""
    camp = tmp_path_factory.mktemp("measured")
    args = ["campaign", "--launches", str(LAUNCHES), "--no-budget", *FAST, "--out", str(camp)]
    assert main([*args, *_sets([*SETS, *(f"{k}={v}" for k, v in CHOSEN.items())])]) == 0
    return camp / "table.toml"


@pytest.fixture(scope="module")
def fitted(measured: Path, tmp_path_factory) -> tuple[Path, dict]:
    """fit-table's folder and its fit.json's one instrument, from :data:`START`."""
    fit = tmp_path_factory.mktemp("fit")
    args = ["fit-table", str(measured), "--out", str(fit), "--sources", ",".join(CHOSEN)]
    assert main([*args, *_sets([*SETS, *START])]) == 0
    (inst,) = json.loads((fit / "fit.json").read_text())["instruments"]
    return fit, inst


def test_fit_table_recovers_the_magnitudes_a_campaign_was_run_with(measured, fitted, capsys):
    text = measured.read_text()
    assert "[[instrument]]" in text and "within_segment_alpha" in text
    fit, inst = fitted
    assert (fit / f"bench_{inst['name']}.toml").is_file() and (fit / "fit.html").is_file()
    for key, truth in CHOSEN.items():
        s = inst["sources"][key]
        assert s["identifiable"], key
        # Within two of its reported σ (the campaign is one draw of 16 launches).
        assert abs(s["value"] - truth) < 2 * s["sigma"], (key, s, truth)
        assert s["sigma"] < truth  # and the table does constrain it
    assert inst["predicted"] == pytest.approx(inst["measured"], rel=0.25)
    # Three sources, four cells: one degree of freedom left, which the within cells share; each
    # between cell has a thermal change of its own, so it is reproduced whatever was measured.
    forced = {"within_alpha": False, "within_gamma": False, "between_alpha": True, "between_gamma": True}
    assert inst["fit"] | {"chi2": None} == {
        "cells": 4, "parameters": 3, "dof": 1, "exactly_determined": False, "chi2": None, "forced": forced,
    }  # fmt: skip
    _check_intervals(inst, launches=LAUNCHES, frames=4)
    capsys.readouterr()


def _check_intervals(inst: dict, launches: int, frames: int, ue: float = 1.0) -> None:
    """Each measured σ's interval: χ² with the dof the table's counts give, holding the σ; and
    whether the predicted σ lies in it, as said."""
    want = {c: launches * (frames - 1) if c.startswith("within") else launches - 1 for c in CELLS}
    assert (inst["launches"], inst["frames_per_launch"], inst["dof"]) == (launches, frames, want)
    for c in CELLS:
        ci = inst["measured_ci95_arcsec"][c]
        assert ci == list(sigma_ci95(inst["measured"][c] * ue, want[c]))
        assert ci[0] < inst["measured"][c] * ue < ci[1]
        assert inst["predicted_inside"][c] == (ci[0] <= inst["predicted"][c] * ue <= ci[1])


def test_a_campaign_with_the_fitted_bench_reproduces_the_table(measured, fitted, tmp_path, capsys):
    fit, inst = fitted
    bench = fit / f"bench_{inst['name']}.toml"
    start = load_bench(overrides=[*SETS, *START]).campaign
    got = load_bench(bench).campaign
    for key in CHOSEN:  # the fit moved every chosen source far from where it started
        name = key.split(".")[1]
        assert abs(getattr(got, name) - getattr(start, name)) > 0.5 * CHOSEN[key], key
    # Another seed: draws independent of the measured campaign's.
    out = tmp_path / "again"
    args = ["campaign", str(bench), "--launches", str(LAUNCHES), "--no-budget", *FAST, "--out", str(out)]
    assert main([*args, "--set", "campaign.seed=7919"]) == 0
    want, again = _cells(measured), _cells(out / "table.toml")
    frames = got.segments * got.frames_per_segment
    for c in CELLS:
        # Each table's σ is a sample σ with n degrees of freedom, its own Monte Carlo σ σ/√(2n);
        # the two tables are independent: within three of their difference's σ.
        n = LAUNCHES * (frames - 1) if c.startswith("within") else LAUNCHES - 1
        mc = math.sqrt(want[c] ** 2 / (2 * n) + again[c] ** 2 / (2 * n))
        assert abs(again[c] - want[c]) < 3 * mc, (c, want[c], again[c], mc)
    capsys.readouterr()


def test_mc_launches_refines_by_a_campaign_of_the_fitted_bench(
    measured, fitted, tmp_path, capsys, dask_scheduler
):
    fit, inst = fitted
    mc = 2
    out = tmp_path / "mc"
    args = ["fit-table", str(measured), "--out", str(out), "--sources", ",".join(CHOSEN)]
    assert main([*args, "--mc-launches", str(mc), *_sets([*SETS, *START])]) == 0
    (refined,) = json.loads((out / "fit.json").read_text())["instruments"]
    # Its Monte Carlo is a campaign of mc launches through the whole chain at the first fit's
    # bench: the same table, to the last digit.
    camp = tmp_path / "camp"
    bench = fit / f"bench_{inst['name']}.toml"
    assert main(["campaign", str(bench), "--launches", str(mc), "--no-budget", "--out", str(camp)]) == 0
    assert refined["simulated"] == pytest.approx(_cells(camp / "table.toml"), rel=1e-9)
    assert "simulated" not in inst and "simulated_ci95_arcsec" not in inst
    # Its σ's intervals come from its own launches: mc × (4 − 1) frames' dof within, mc − 1 between.
    for c in CELLS:
        dof = mc * 3 if c.startswith("within") else mc - 1
        assert refined["simulated_ci95_arcsec"][c] == pytest.approx(
            list(sigma_ci95(refined["simulated"][c], dof)), rel=1e-12
        )
    # Its launches as tasks on two worker processes (the session's cluster): the same fit, to the
    # last digit.
    two = tmp_path / "mc2"
    args2 = ["fit-table", str(measured), "--out", str(two), "--sources", ",".join(CHOSEN)]
    args2 += ["--scheduler", dask_scheduler]
    assert main([*args2, "--mc-launches", str(mc), *_sets([*SETS, *START])]) == 0
    (on_two,) = json.loads((two / "fit.json").read_text())["instruments"]
    assert json.dumps(on_two, sort_keys=True) == json.dumps(refined, sort_keys=True)
    # The refined fit still reproduces the table, and the chosen sources stay identified.
    assert refined["predicted"] == pytest.approx(refined["measured"], rel=0.25)
    assert all(refined["sources"][k]["identifiable"] for k in CHOSEN)
    assert main([*args, "--mc-launches", "1"]) == 2
    assert "--mc-launches must be 0" in capsys.readouterr().err
    assert main([*args, "--mc-launches", "2", "--workers", "0"]) == 2
    assert "--workers must be at least 1; got 0" in capsys.readouterr().err


def test_the_papers_table_is_fitted_and_its_unseparable_sources_are_named(tmp_path, capsys):
    assert main(["fit-table", "--paper-table", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err == ""
    out = json.loads((tmp_path / "fit.json").read_text())
    assert [i["name"] for i in out["instruments"]] == ["1", "2"]
    for inst in out["instruments"]:
        for c in CELLS:
            assert inst["predicted"][c] == pytest.approx(inst["measured"][c], rel=0.15), (inst["name"], c)
        src = inst["sources"]
        assert (
            src["campaign.thermal_arcsec"]["identifiable"]
            and src["campaign.thermal_gamma_arcsec"]["identifiable"]
        )
        # Four per-frame sources, two within cells: never silently split.
        noise = src["campaign.sensor_noise_arcsec"]
        assert not noise["identifiable"] and noise["value"] is None
        assert "campaign.wander_alpha_arcsec" in noise["combined_with"]
    # Instrument 1's γ much steadier than α within a launch: the angle sensors alone cannot do it
    # through this bench's sensitivities (their α:γ ratio is fixed), the mounting's wander can.
    one = out["instruments"][0]["sources"]
    assert one["campaign.wander_alpha_arcsec"]["bench_value"] > 0.5
    fitted = load_bench(tmp_path / "bench_1.toml")
    assert fitted.campaign.thermal_gamma_arcsec == pytest.approx(out["instruments"][0]["sources"][
        "campaign.thermal_gamma_arcsec"]["value"])  # fmt: skip
    capsys.readouterr()


def test_the_papers_fit_is_exactly_determined_and_names_the_split_its_bench_uses(tmp_path, capsys):
    # Issue 25: fit-table says what it chose.
    assert main(["fit-table", "--paper-table", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    out = json.loads((tmp_path / "fit.json").read_text())
    per_frame = ["campaign.sensor_noise_arcsec", "campaign.sensor_noise_psi_arcsec",
                 "campaign.wander_alpha_arcsec", "campaign.wander_gamma_arcsec"]  # fmt: skip
    for inst in out["instruments"]:
        # Four cells, four independent combinations: predicted = measured by construction.
        assert (
            inst["fit"]["exactly_determined"] and inst["fit"]["dof"] == 0 and inst["fit"]["parameters"] == 4
        )
        assert all(inst["fit"]["forced"].values()) and inst["fit"]["chi2"] < 1e-12
        # The σ's intervals assume the table's 10 launches of 75 frames.
        _check_intervals(inst, launches=10, frames=75)
        # One combination, the four per-frame sources; its split is the written bench's.
        (combo,) = inst["combinations"]
        assert combo["sources"] == per_frame
        bench = load_bench(tmp_path / f"bench_{inst['name']}.toml")
        for key, value in combo["bench_split_arcsec"].items():
            assert (
                bench.resolved(key) == pytest.approx(value, abs=1e-12) == inst["sources"][key]["bench_value"]
            )
        assert sum(v > 0 for v in combo["bench_split_arcsec"].values()) >= 2  # a split, not all zero
        # What it adds to a within cell is at most the cell (the rest: quantisation, …).
        for c in ("within_alpha", "within_gamma"):
            assert 0.5 * inst["measured"][c] < combo["adds_ue"][c] <= inst["measured"][c]
    assert printed.count("Exactly determined: 4 cells, 4 independent combinations") == 2
    assert printed.count("by construction") >= 8 and "assume 10 launches of 75 frames" in printed
    # The split is printed: the first instrument's wander α in the value column.
    wander = out["instruments"][0]["sources"]["campaign.wander_alpha_arcsec"]["bench_value"]
    line = next(ln for ln in printed.splitlines() if ln.startswith("campaign.wander_alpha_arcsec"))
    assert f"{wander:.6f}" in line and "split of combination 1" in line
    page = (tmp_path / "fit.html").read_text(encoding="utf-8")
    assert "Exactly determined" in page and f"{wander:.3f}" in page


def test_the_tables_launches_set_the_intervals_and_an_overdetermined_fit_says_its_dof(tmp_path, capsys):
    # The paper's first instrument, said to come from 3 launches of 5 frames; fitted without the
    # mounting's wander, angle-sensor noise alone cannot give its γ steadier than α within a launch.
    paper = tomllib.loads(PAPER_TABLE_FILE.read_text(encoding="utf-8"))["instrument"][0]
    table = tmp_path / "t.toml"
    table.write_text("ue_arcsec = 2.0\nlaunches = 3\nframes_per_launch = 5\n[[instrument]]\nname = \"a\"\n"
                     + "".join(f"{c} = {paper[c]}\n" for c in CELLS))  # fmt: skip
    keys = "campaign.sensor_noise_arcsec,campaign.thermal_arcsec,campaign.thermal_gamma_arcsec"
    assert main(["fit-table", str(table), "--out", str(tmp_path / "o"), "--sources", keys]) == 0
    printed = capsys.readouterr().out
    (inst,) = json.loads((tmp_path / "o" / "fit.json").read_text())["instruments"]
    _check_intervals(inst, launches=3, frames=5, ue=2.0)
    assert inst["dof"]["between_alpha"] == 2 and inst["combinations"] == []
    assert not inst["fit"]["exactly_determined"] and inst["fit"]["dof"] == 1
    assert not inst["predicted_inside"]["within_alpha"]  # the model misses the measured α within
    assert "1 degree of freedom tests the model" in printed and "Exactly determined" not in printed
    assert "assume 3 launches of 5 frames" in printed


def test_seed_table_is_the_old_name_of_paper_table_and_says_so_once(tmp_path, capsys):
    # Issue 22, words: the source article is "the paper"; the old flag still works, with a note.
    assert main(["fit-table", "--paper-table", "--out", str(tmp_path / "new"), "--json"]) == 0
    new = capsys.readouterr()
    assert main(["fit-table", "--seed-table", "--seed-table", "--out", str(tmp_path / "old"), "--json"]) == 0
    old = capsys.readouterr()
    assert new.err == "" and old.err == "avubench: --seed-table is now --paper-table\n"
    fits = [json.loads(out)["instruments"] for out in (new.out, old.out)]
    assert fits[0] == fits[1] and len(fits[0]) == 2
    for argv, message in (
        (["--paper-table", "a.toml", "b.toml"], "with --paper-table, give at most one BENCH"),
        ([], "give TABLE [BENCH], or --paper-table [BENCH]"),
    ):
        assert main(["fit-table", *argv, "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        ("ue_arcsec = 1\n", "no [[instrument]]"),
        ('ue_arcsec = 1\n[[instrument]]\nname = "a"\nwithin_alpha = 1\n', "within_gamma must be a positive"),
        ("ue_arcsec = [", "not TOML"),
        # Unknown keys are refused as a bench file's are, naming the key and those allowed.
        ("ue_arcsec = 1\nlaunchs = 3\n", "unknown key 'launchs'; keys allowed: ue_arcsec, launches,"),
        ('ue_arcsec = 1\n[[instrument]]\nname = "a"\nwithin_alfa = 1\n',
         "unknown key in instrument 1: 'within_alfa'; keys allowed: name, within_alpha"),
        ("ue_arcsec = 1\ninstrument = [1, 2]\n", "instrument 1 must be a table ([[instrument]]); got 1"),
    ],
)  # fmt: skip
def test_a_bad_table_is_one_line_and_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "t.toml"
    path.write_text(text)
    assert main(["fit-table", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_compare_shows_the_passport_error_in_accuracy_not_in_sigma(tmp_path, capsys):
    sets = [*TINY, *QUIET, "campaign.segments=1", "legacy.draws=1", "legacy.measurements=1",
            "legacy.ring_radius_deg=0.2"]  # fmt: skip

    # an instrument whose passport error shows (the first campaign seed whose 5″ draw is over 2″)
    def passport(k: int) -> float:
        bench = load_bench(overrides=[*sets, f"campaign.seed={k}", "campaign.passport_sigma_arcsec=5"])
        return math.hypot(*instrument_draw(bench).passport)

    seed = next(k for k in range(100) if passport(k) > 2.0)
    sets.append(f"campaign.seed={seed}")
    res = {}
    for sigma in (0.0, 5.0):
        out = tmp_path / f"p{sigma}"
        s = [*sets, f"campaign.passport_sigma_arcsec={sigma}"]
        assert (
            main(["compare", "--launches", "2", "--out", str(out), *(a for x in s for a in ("--set", x))])
            == 0
        )
        res[sigma] = json.loads((out / "compare.json").read_text())["autocollimation"]
    drawn = instrument_draw(load_bench(overrides=[*sets, "campaign.passport_sigma_arcsec=5"])).passport
    assert math.hypot(*drawn) > 2.0  # a draw that shows
    for ang, d in zip(("alpha", "gamma"), drawn, strict=True):
        shift = res[5.0]["errors"][ang]["mean_arcsec"] - res[0.0]["errors"][ang]["mean_arcsec"]
        # One to one, into every launch alike: the mirror really is at passport + d, the solver
        # believes the passport, so the estimate is off by −d (to the small CCD's pixel phase).
        assert shift == pytest.approx(-d, abs=0.1)
        assert res[5.0]["errors"][ang]["limit_arcsec"] >= abs(res[5.0]["errors"][ang]["mean_arcsec"])
        st0, st5 = res[0.0]["statistics"]["exact"][ang], res[5.0]["statistics"]["exact"][ang]
        # The spreads move by far less than the shift (only by the moved spot's pixel phase).
        for kind in ("within_arcsec", "between_arcsec"):
            assert abs(st5[kind] - st0[kind]) < 0.25 * abs(d), (ang, kind)
    capsys.readouterr()
