"""Simulated launches: the plan's draws, the statistics, and the paper solver's method error."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.statistics import sigma_ci95
from avubench.bench.studies.launch import PAPER_TABLE, launch_statistics, plan_launch, run_frame
from avubench.optics.forward import predict_spot
from avubench.optics.solvers import method_error
from avubench.optics.units import to_arcsec
from tests.words import misworded

TINY = ["camera.width_px=128", "camera.height_px=128", "campaign.frames_per_segment=3", "render.spp=1369"]
_NOISE = ("jitter_arcsec", "drift_arcsec_per_s", "sensor_noise_arcsec", "sensor_quantum_arcsec",
          "sensor_zero_arcsec", "bore_knowledge_arcsec", "passport_sigma_arcsec",
          "flicker_percent", "restab_arcsec", "thermal_arcsec")  # fmt: skip
QUIET = [f"campaign.{k}=0" for k in _NOISE]


def test_plan_follows_the_protocol():
    bench = load_bench(overrides=TINY)
    plan = plan_launch(bench, 0)
    assert len(plan) == 3 * 3 and [d.segment for d in plan] == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert [d.t_s for d in plan[:3]] == [0.0, 1.0, 2.0]
    assert plan_launch(bench, 0) == plan and plan_launch(bench, 1) != plan
    q = bench.campaign.sensor_quantum_arcsec
    for d in plan:
        for v in (d.readings.phi, d.readings.psi, d.readings.theta):
            assert to_arcsec(v) / q == pytest.approx(round(to_arcsec(v) / q), abs=1e-6)
    assert len({d.seed for d in plan}) == len(plan)


def test_a_quiet_plan_sits_on_its_segment_attitudes():
    bench = load_bench(overrides=[*TINY, *QUIET, "campaign.segment_offset_arcsec=300"])
    design = bench.design_gimbal()
    for d in plan_launch(bench, 3):
        assert d.readings == d.true_gimbal and d.flicker == 1.0 and d.alpha_arcsec == 60.0
        a = 2 * math.pi * d.segment / 3
        assert to_arcsec(d.true_gimbal.phi - design.phi) == pytest.approx(300 * math.cos(a), abs=1e-9)
        assert to_arcsec(d.true_gimbal.psi - design.psi) == pytest.approx(300 * math.sin(a), abs=1e-9)


def test_statistics_of_known_rows():
    rows = []
    for launch, (mean, spread) in enumerate([(10.0, 1.0), (12.0, 1.0), (14.0, 1.0)]):
        for seg, v in enumerate((mean - spread, mean + spread)):
            r = {"launch": launch, "segment": seg}
            for s in ("paper", "exact"):
                r |= {f"{s}_alpha_arcsec": v, f"{s}_gamma_arcsec": 0.0}
                r |= {f"{s}_alpha_error_arcsec": v - 11.0, f"{s}_gamma_error_arcsec": 0.0}
            rows.append(r)
    st = launch_statistics(rows, ue_arcsec=2.0)
    a = st["exact"]["alpha"]
    assert a.within_arcsec == pytest.approx(math.sqrt(2.0))  # each launch: ±1 → sample σ √2
    assert a.between_arcsec == pytest.approx(2.0) and a.bias_arcsec == pytest.approx(1.0)
    assert a.between_ue == pytest.approx(1.0) and st.to_json()["seed_table_ue"] == PAPER_TABLE
    # the paper's names of the keys beside their older ones (issue 22)
    assert st.to_json()["paper_table_ue"] == PAPER_TABLE and st.to_json()["paper_like_within"] == "within"
    assert st.to_json()["seed_like_within"] == "within"
    ci = {k: sigma_ci95(v, dof) for k, v, dof in (("within", a.within_arcsec, 3), ("between", 2.0, 2))}
    assert st.to_json()["exact"]["alpha"] == {
        "within_arcsec": a.within_arcsec, "between_arcsec": 2.0, "bias_arcsec": 1.0,
        "within_ue": a.within_arcsec / 2.0, "between_ue": 1.0, "bias_ue": 0.5,
        "within_segment_arcsec": a.within_arcsec, "within_segment_ue": a.within_arcsec / 2.0,
        # issue 25: each σ's 95 % interval by χ² with its dof (3 launches of 2 frames, 2 segments)
        "within_ci95_arcsec": [ci["within"].lo, ci["within"].hi],
        "between_ci95_arcsec": [ci["between"].lo, ci["between"].hi],
        "within_segment_ci95_arcsec": [ci["within"].lo, ci["within"].hi],
        "within_dof": 3, "between_dof": 2, "within_segment_dof": 3,
    }  # fmt: skip
    assert a.within_segment_arcsec == pytest.approx(math.sqrt(2.0))  # one frame a segment: the same
    # One table for the terminal and the report: the four solver rows, then the paper's, each σ
    # with its interval; the paper's cells say whether they lie inside the exact solver's interval.
    table = st.table()
    lo, hi = ci["within"].lo / 2.0, ci["within"].hi / 2.0
    assert table.rows[2][:3] == ("exact alpha", a.within_ue, f"[{lo:.3f}, {hi:.3f}]")
    # the segment-level σ's interval beside it (its own dof, 3 here: the same σ and dof as above)
    assert table.rows[2][3:5] == (a.within_segment_ue, f"[{lo:.3f}, {hi:.3f}]")
    assert table.rows[4][0] == "paper, instrument 1: α" and table.rows[4][1] == 0.82
    assert table.rows[4][2] == ("inside exact's" if lo <= 0.82 <= hi else "outside exact's")
    assert table.rows[4][4] == "—"  # the paper gives no segment-level σ
    assert table.rows[4][5] == 1.59 and "weakly determined" in table.note  # 3 launches
    inside = st.paper_table_inside()
    assert inside["1"]["alpha"] == {"within": lo <= 0.82 <= hi, "between": True}  # 1.59 in [0.52, 6.28]
    assert inside["2"]["gamma"]["within"] is False  # γ's σ is 0 here: its interval is [0, 0]
    assert st.to_json()["paper_table_inside"] == inside


def test_off_design_the_paper_solver_shows_its_method_error_and_the_exact_one_removes_it():
    # Noise-free frames 1000″ off the design attitude: what the exact solver leaves is the
    # rendered spot's own error; the paper solver adds its method error on top. The return's shift
    # is taken off first: unclipped, the sheared beam still carries its cos⁴ profile off the
    # pupil's centre (optics.thinlens.beam_radiance), up to 0.15″ here as measured (0.05″ left).
    off = [*TINY, *QUIET, "campaign.segment_offset_arcsec=1000", "campaign.frames_per_segment=1",
           "effects.vignetting=false", 'source.reticle_shape="gaussian"',
           "pipeline.correct_return_shift=true",
           *(f"sensor_models.{m}=false" for m in ("shot_noise", "dark_current", "prnu", "read_noise", "adc",
                                                  "hot_pixels", "smear", "full_well"))]  # fmt: skip
    bench = load_bench(overrides=off)
    for d in plan_launch(bench, 0):
        row = run_frame(bench, d)
        assert abs(row["exact_alpha_error_arcsec"]) < 0.1 and abs(row["exact_gamma_error_arcsec"]) < 0.1
        want = [to_arcsec(e) for e in method_error(bench.geometry(), d.true_gimbal)]
        got = (
            row["paper_alpha_arcsec"] - row["exact_alpha_arcsec"],
            row["paper_gamma_arcsec"] - row["exact_gamma_arcsec"],
        )
        assert max(abs(w) for w in want) > 1.0  # the method error is there ...
        assert np.allclose(got, want, atol=0.01)  # ... and it is what separates the two solvers


@pytest.mark.slow  # an end-to-end job of 15–25 s on 2 cores: run by .ci/run's slow stage
def test_campaign_cli_writes_its_tables(tmp_path, capsys):
    small_budget = ["budget.launches=2", "budget.frames_per_segment=2", "campaign.segments=1"]
    sets = [a for o in [*TINY, *small_budget] for a in ("--set", o)]
    assert main(["campaign", *sets, "--launches", "2", "--out", str(tmp_path), "--json"]) == 0
    st = json.loads(capsys.readouterr().out)
    assert st["launches"] == 2 and st["frames"] == 6
    assert st["budget"]["sources"][-1]["source"] == "all" and "frames" not in st["budget"]
    assert len((tmp_path / "budget.csv").read_text().splitlines()) == 1 + 4 * len(st["budget"]["sources"])
    runs, per_run = st["budget"]["protocol"]["runs"], st["budget"]["protocol"]["frames_per_run"]
    assert len((tmp_path / "budget_frames.csv").read_text().splitlines()) == 1 + runs * per_run
    assert "roll_beta_f" in (tmp_path / "sensitivities.csv").read_text()
    assert (tmp_path / "frames.csv").read_text().count("\n") == 7
    assert json.loads((tmp_path / "campaign.json").read_text()) == st
    # Within a launch: the 1″ angle-sensor noise on three frames of one segment, about an arcsecond.
    assert 0.1 < st["exact"]["alpha"]["within_arcsec"] < 5.0
    # The HTML report is one self-contained file: tables, and its plots embedded as PNG data.
    from html.parser import HTMLParser

    class Images(HTMLParser):
        def __init__(self):
            super().__init__()
            self.srcs = []

        def handle_starttag(self, tag, attrs):
            if tag == "img":
                self.srcs.append(dict(attrs)["src"])

    text = (tmp_path / "report.html").read_text(encoding="utf-8")
    parser = Images()
    parser.feed(text)
    # spot (irradiance, DN), α and γ over time, histograms, the budget's bars
    assert len(parser.srcs) == 6 and all(s.startswith("data:image/png;base64,") for s in parser.srcs)
    assert "paper, instrument 1: α" in text and "0.820" in text and "<script" not in text
    assert misworded(text) == []  # the paper, the legacy stand, ПО and КЭ (issue 22)
    assert "Error budget" in text and "reading_phi" in text and "autodiff" in text
    assert main(["campaign", "--launches", "0", "--out", str(tmp_path)]) == 2
    # Issue 11, item 9: a campaign without its budget leaves no earlier budget beside its report.
    assert main(["campaign", *sets, "--launches", "2", "--out", str(tmp_path), "--no-budget", "--json"]) == 0
    assert "budget" not in json.loads(capsys.readouterr().out)
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(("budget", "sensitivities"))]


def test_the_spot_is_looked_for_where_the_instrument_expects_it_not_at_the_truth(monkeypatch):
    # Issue 14: detection in a launch was handed the true spot. With a mounting 600″ off nominal,
    # what the instrument knows (nominal mounting, passport, readings) puts the spot pixels away.
    from avubench.bench.studies import launch
    from avubench.pipeline import measure as measure_mod

    bench = load_bench(
        overrides=[*TINY, *QUIET, "mounting.alpha_arcsec=600", "campaign.frames_per_segment=1"]
    )
    d = plan_launch(bench, 0)[0]
    seen, real = [], measure_mod.measure

    def spy(dn, inst, method, expected, *a, **k):
        seen.append(expected)
        return real(dn, inst, method, expected, *a, **k)

    monkeypatch.setattr(measure_mod, "measure", spy)
    row = launch.run_frame(bench, d)
    truth_spot = predict_spot(
        bench.geometry(), d.true_gimbal, bench.camera_model(), bench.reticle_m()
    ).spot_px
    assert np.hypot(seen[0][0] - truth_spot[0], seen[0][1] - truth_spot[1]) > 5.0  # not the truth ...
    assert np.hypot(row["x_px"] - truth_spot[0], row["y_px"] - truth_spot[1]) < 0.1  # ... yet found


def test_a_brighter_ghost_where_the_instrument_expects_its_spot_is_taken_the_truth_is_not_used():
    # Issue 14: a launch's frame is searched for where the instrument expects its spot (nominal
    # mounting, passport, readings), not at the truth. With the head mounted 600″ off nominal,
    # the real spot lies some 20 px from that expectation; a brighter copy of it (a ghost) put
    # 2 px from the expectation is chosen, as a real instrument would choose it. A pipeline that
    # looked at the truth would take the real spot, sitting exactly there.
    from avubench.pipeline.measure import known_spot

    bench = load_bench(overrides=[*TINY, *QUIET, "mounting.alpha_arcsec=600", "mounting.gamma_arcsec=-300"])
    d = plan_launch(bench, 0)[0]
    truth = predict_spot(bench.geometry(), d.true_gimbal, bench.camera_model(), bench.reticle_m()).spot_px
    kx, ky = known_spot(bench.instrument(d.readings))
    assert math.hypot(truth[0] - kx, truth[1] - ky) > 15
    gx, gy = round(kx) + 2, round(ky)

    def ghost(_, dn):
        tx, ty = round(truth[0]), round(truth[1])
        spot = dn[ty - 4 : ty + 5, tx - 4 : tx + 5].astype(float) - 500.0  # less the ADC's offset
        dn[gy - 4 : gy + 5, gx - 4 : gx + 5] = np.clip(500.0 + 1.5 * spot, 0, 65535).astype(np.uint16)

    row = run_frame(bench, d, "com", on_frame=ghost)
    assert math.hypot(row["x_px"] - gx, row["y_px"] - gy) < 0.6  # the ghost, near the expectation
    plain = run_frame(bench, d, "com")
    assert math.hypot(plain["x_px"] - truth[0], plain["y_px"] - truth[1]) < 0.3  # no ghost: the spot


def test_two_solvers_histograms_stand_side_by_side_not_on_top_of_each_other():
    # Issue 25: the paper's and the exact solver's errors nearly agree; drawn over each other, one
    # hid the other. On common bins each bin's bars stand side by side, each the series' own count.
    from avubench.bench.output.report import pyplot
    from avubench.bench.studies.launch_plots import side_by_side_hist

    rng = np.random.default_rng(3)
    exact = rng.normal(0.0, 1.0, 200)
    series = {"paper": exact + 1e-3, "exact": np.append(exact, np.nan)}  # NaN left out
    fig, ax = pyplot().subplots()
    paper_bars, exact_bars = side_by_side_hist(ax, series, bins=12)
    edges = np.histogram_bin_edges(np.concatenate([exact + 1e-3, exact]), bins=12)
    for bars, values in ((paper_bars, exact + 1e-3), (exact_bars, exact)):
        assert [b.get_height() for b in bars] == np.histogram(values, edges)[0].tolist()
    for p, e, lo, hi in zip(paper_bars, exact_bars, edges[:-1], edges[1:], strict=True):
        assert lo <= p.get_x() < p.get_x() + p.get_width() <= e.get_x() < e.get_x() + e.get_width() <= hi
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["paper (200)", "exact (200)"]
    pyplot().close(fig)
