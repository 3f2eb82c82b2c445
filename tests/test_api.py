"""The Python API (issue 22): its docstrings' Examples run, the issue's snippet runs, studies write
nothing until ``save``, and ``save(dir)`` writes what the CLI writes."""

from __future__ import annotations

import doctest
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import avubench as ab
from avubench import api
from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.limits import LIMITS, check_count
from avubench.bench.output.table import Column, Table
from avubench.bench.studies.dataset import plan_frames, run_dataset
from tests.words import misworded

#: A small bench: a 64 × 64 CCD about the spot, few samples, one frame per segment.
TINY = {"camera.width_px": 64, "camera.height_px": 64, "render.spp": 49}
CAMPAIGN = {"campaign.frames_per_segment": 1}


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.fixture(scope="module")
def tiny_set(tmp_path_factory, dask_scheduler) -> Path:
    root = tmp_path_factory.mktemp("api") / "set"
    bench = load_bench().with_values(TINY)
    run_dataset(bench, root, plan_frames(bench, 2, "random", seed=3), scheduler=dask_scheduler)
    return root


def test_the_api_s_examples_run_as_doctests(tmp_path, monkeypatch):
    """In name order, as doctest runs them: score's reads the set that dataset's made."""
    monkeypatch.chdir(tmp_path)  # the examples' folders ("set/") are made here
    res = doctest.testmod(api, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert res.attempted >= 20 and res.failed == 0


def test_every_api_function_has_numpydoc_sections_with_examples():
    for name in api.__all__:
        fn = getattr(api, name)
        if not callable(fn):
            continue
        doc = fn.__doc__ or ""
        assert "Returns\n    -------" in doc and "Examples\n    --------" in doc, name
        assert getattr(ab, name) is fn  # re-exported by the package


def test_import_avubench_stays_cheap():
    heavy = ("numpy", "mitsuba", "avubench.api")
    code = f"import sys, avubench; print(sorted(m for m in {heavy!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_issue_s_snippet_runs_and_campaign_and_score_leave_no_file(tiny_set, tmp_path, monkeypatch):
    """The snippet of issue 22, on the small bench; campaign() and score() write nothing in the
    working folder or the temporary folder (a private one here, so that other processes' files do
    not count); save() then writes the campaign's files."""
    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    tmp.mkdir()
    (work / "set").symlink_to(tiny_set, target_is_directory=True)
    monkeypatch.chdir(work)
    monkeypatch.setenv("TMPDIR", str(tmp))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    before = (_files(work), _files(tmp))
    bench = ab.load_bench(set={"render.spp": 81, **TINY})
    frame = ab.render(bench, seed=5)
    m = ab.measure(bench, ab.detect(bench, frame, seed=6).dn)
    dx, dy = m.centroid.x - frame.truth["spot_x_px"], m.centroid.y - frame.truth["spot_y_px"]
    assert abs(dx) < 0.3 and abs(dy) < 0.3
    camp = ab.campaign(bench.with_values(CAMPAIGN), launches=2)
    card = ab.score(ab.open_dataset("set/"), {"frame_000000": (32.1, 31.7)}, name="mine")
    assert (_files(work), _files(tmp)) == before  # nothing written by the studies
    assert camp.statistics.launches == 2 and camp.budget is None  # no budget unless asked
    assert card.methods["mine"].frames == 2 and card.methods["mine"].failures == 1
    camp.save("out/")
    assert sorted(os.listdir("out")) == [
        ".avubench.json",
        "campaign.json",
        "frames.csv",
        "report.html",
        "table.toml",
    ]
    data = json.loads(Path("out/campaign.json").read_text())
    assert data["paper_table_ue"] == data["seed_table_ue"] and data["launches"] == 2


def _without(obj, keys=("machine",)):
    if isinstance(obj, dict):
        return {k: _without(v, keys) for k, v in obj.items() if k not in keys}
    if isinstance(obj, list):
        return [_without(v, keys) for v in obj]
    return obj


def test_a_campaign_saved_writes_the_files_and_json_of_the_cli(tmp_path):
    sets = [f"--set={k}={v}" for k, v in {**TINY, **CAMPAIGN}.items()]
    assert main(["campaign", "--launches", "2", "--no-budget", "--out", str(tmp_path / "cli"), *sets]) == 0
    result = ab.campaign(load_bench().with_values({**TINY, **CAMPAIGN}), 2)
    result.save(tmp_path / "api")
    assert _files(tmp_path / "api") == _files(tmp_path / "cli")
    for name in ("campaign.json",):
        cli, mine = (json.loads((tmp_path / d / name).read_text()) for d in ("cli", "api"))
        assert _without(mine) == _without(cli)
    for name in ("frames.csv", "table.toml"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert result.to_json()["launches"] == 2 and "<table>" in result._repr_html_()
    # the paper, the legacy stand, ПО and КЭ (issue 22) in the tables, the notebook view and the report
    shown = [*map(str, result.tables()), result._repr_html_(), (tmp_path / "api" / "report.html").read_text()]
    assert misworded("\n".join(shown)) == [] and "paper, instrument 1: α" in shown[0]


def test_a_scorecard_saved_writes_the_files_and_json_of_the_cli(tiny_set, tmp_path):
    results = tmp_path / "mine.csv"
    results.write_text("stem,x_px,y_px\nframe_000000,32.1,31.7\nframe_000001,31.9,32.2\n")
    assert main(["score", str(tiny_set), str(results), "--out", str(tmp_path / "cli")]) == 0
    card = ab.score(str(tiny_set), results)
    card.save(tmp_path / "api")
    assert _files(tmp_path / "api") == _files(tmp_path / "cli")
    cli, mine = (json.loads((tmp_path / d / "score.json").read_text()) for d in ("cli", "api"))
    assert mine == cli and list(mine["methods"]) == ["mine"]
    frames = (tmp_path / "api" / "score_frames.csv").read_bytes()
    assert frames == (tmp_path / "cli" / "score_frames.csv").read_bytes()
    # The same centroids as a mapping score the same.
    mapped = ab.score(ab.open_dataset(tiny_set), {"frame_000000": (32.1, 31.7), "frame_000001": (31.9, 32.2)})
    assert mapped.methods["results"] == card.methods["mine"]


def test_score_runs_a_centroid_method_by_name_and_as_a_callable(tiny_set):
    by_name = ab.score(tiny_set, "com")
    assert list(by_name.methods) == ["com"] and by_name.methods["com"].failures == 0
    assert by_name.methods["com"].time_per_frame_s is not None

    def candidate(frame, hint):
        return hint[0], hint[1]  # the detected candidate's pixel

    card = ab.score(tiny_set, candidate, name="peak")
    s = card.methods["peak"]
    assert list(card.methods) == ["peak"] and s.frames == 2 and s.failures == 0 and s.rms_px < 1.0


def test_library_errors_name_the_parameter_and_the_cli_its_flag(capsys, tmp_path):
    with pytest.raises(ValueError, match=r"^launches = 0 must be at least 1$"):
        ab.campaign(load_bench(), 0)
    with pytest.raises(ValueError, match=r"^workers = 0 must be at least 1"):
        ab.budget(load_bench(), workers=0)
    top = LIMITS["launches"]
    with pytest.raises(ValueError, match=f"^launches = 10001 is more than the {top:,} allowed$"):
        check_count("launches", 10_001)
    assert check_count("frames", LIMITS["frames"]) == LIMITS["frames"]
    assert main(["compare", "--out", str(tmp_path), "--launches", "0"]) == 2
    assert "avubench: error: --launches must be at least 1; got 0" in capsys.readouterr().err


def test_a_table_prints_as_plain_text_and_as_html():
    t = Table.of("spots", ("name", Column("x", "px")), [("main", 511.25), ("ghost", None)], note="a note")
    text = str(t).splitlines()
    assert text[0] == "spots" and text[1].split() == ["name", "x,", "px"]
    assert text[3].startswith("main") and text[3].endswith("511.250000") and text[-1] == "a note"
    assert len(text[3]) == len(text[2])  # the numbers right-aligned under the rule
    html = t._repr_html_()
    assert html == t.to_html() and "<td>511.250</td>" in html and "<td>—</td>" in html


def test_every_study_returns_a_frozen_result_with_its_own_tables():
    import dataclasses

    from avubench.bench.output.result import Result
    from avubench.bench.studies.analysis import MethodErrorStudy, Prediction
    from avubench.bench.studies.budget import BudgetResult
    from avubench.bench.studies.campaign import CampaignResult
    from avubench.bench.studies.centroid_eval import SweepEvaluation
    from avubench.bench.studies.compare import CompareResult
    from avubench.bench.studies.dataset import DatasetSummary
    from avubench.bench.studies.demo import DemoResult
    from avubench.bench.studies.fit_table import FitResult
    from avubench.bench.studies.history import HistoryResult
    from avubench.bench.studies.image_jobs import ImageReport, SpotReport
    from avubench.bench.studies.render_job import RenderResult
    from avubench.bench.studies.replay import ReplayResult
    from avubench.bench.studies.score import Scorecard
    from avubench.bench.studies.selfcal import SelfcalResult

    classes = (
        CampaignResult, BudgetResult, CompareResult, SelfcalResult, FitResult, ReplayResult, HistoryResult,
        Scorecard, DatasetSummary, SweepEvaluation, DemoResult, RenderResult,
        ImageReport, SpotReport, Prediction, MethodErrorStudy,
    )  # fmt: skip
    for cls in classes:
        assert issubclass(cls, Result) and dataclasses.is_dataclass(cls), cls
        assert cls.__dataclass_params__.frozen and cls.tables is not Result.tables, cls
        assert cls.files is not Result.files, cls


def test_predict_and_solve_give_the_cli_s_json_and_tables(capsys):
    bench = load_bench()
    p = ab.predict(bench)
    assert main(["predict", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(p.to_json()))
    assert [t.title for t in p.tables()] == [
        "design autocollimation attitude", "gimbal angles used", "paper solver's method error at this state",
        "truth record",
    ]  # fmt: skip
    from avubench.bench.studies.image_jobs import solve_report

    x, y = p.truth["spot_x_px"], p.truth["spot_y_px"]
    rep = solve_report(bench, (x, y))
    assert main(["solve", "--spot", str(x), str(y), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(rep.to_json()))
    table = rep.tables()[1]
    assert table.headers == ("quantity", "paper", "exact") and "alpha_arcsec" in [r[0] for r in table.rows]


def test_a_campaign_renders_each_frame_once_and_previews_its_first(monkeypatch):
    # The report's previews come from the render the first row was measured on, not a second one.
    import avubench.scenes.render as render_module

    calls = []
    real = render_module.render_frame
    monkeypatch.setattr(render_module, "render_frame", lambda *a, **k: calls.append(1) or real(*a, **k))
    result = ab.campaign(load_bench().with_values({**TINY, **CAMPAIGN}), 2)
    assert len(calls) == len(result.rows) == result.statistics.frames
    assert [t for t, _ in result.previews] == [
        "rendered irradiance (first frame)",
        "DN frame, as the detector reads it (first frame)",
    ]
    assert all(png.startswith(b"\x89PNG") for _, png in result.previews)


def test_measure_flat_fields_the_spot_as_the_bench_says():
    # pipeline.flat_field = sensor: the API measures the frame as the pipeline does with the
    # sensor's master flat; none (the default) as it was read.
    import numpy as np

    from avubench.pipeline.measure import known_spot, measure
    from avubench.scenes.detector import master_flat

    over = {"camera.width_px": 64, "camera.height_px": 64, "render.spp": 81}
    bench = ab.load_bench(set=over)
    flat_bench = ab.load_bench(set={**over, "pipeline.flat_field": "sensor"})
    dn = ab.detect(bench, ab.render(bench, seed=5), seed=6).dn
    inst = bench.instrument()
    want = measure(dn, inst, "mle", known_spot(inst), flat=master_flat(inst.sensor, dn.shape)).centroid
    got = ab.measure(flat_bench, dn).centroid
    plain = ab.measure(bench, dn).centroid
    assert (got.x, got.y) == (want.x, want.y)
    assert plain.x != got.x and abs(plain.x - got.x) < 0.05 and np.isfinite(plain.x)
