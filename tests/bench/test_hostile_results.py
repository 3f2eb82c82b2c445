"""Results silently mixed or overwritten, and incomplete files (issue 23, groups 5 and 6): a folder
holds one kind of result, a rerun replaces it whole, an interrupted or failed run leaves the old
one, and files are checked whole before they are moved into place."""

from __future__ import annotations

import argparse
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from avubench.bench.cli import COMMANDS, main
from avubench.bench.config import load_bench
from avubench.bench.output import protocol
from avubench.bench.output.files import OutputError
from avubench.bench.output.folders import MARKER, ResultFolder, check_complete, read_marker
from avubench.bench.output.result import Result
from avubench.bench.studies import campaign as campaign_study
from avubench.bench.studies import uncertainty

TINY = ["--set", "camera.width_px=128", "--set", "camera.height_px=128", "--set", "campaign.segments=2",
        "--set", "campaign.frames_per_segment=2", "--set", "render.spp=1369"]  # fmt: skip


@dataclass(frozen=True)
class Alpha(Result):
    """A result of kind ``alpha`` whose files are ``files_`` (name → content)."""

    kind = "alpha"
    files_: dict[str, Any]

    def files(self) -> dict[str, Any]:
        return self.files_


@dataclass(frozen=True)
class Beta(Result):
    kind = "beta"

    def files(self) -> dict[str, Any]:
        return {"beta.txt": "b\n"}


def _tree(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def _siblings(folder: Path) -> list[str]:
    """Temporary siblings of ``folder`` (a stage, an old copy) left behind."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}."))


def test_a_result_kind_is_its_commands_name():
    from avubench.bench.studies import (
        budget,
        centroid_eval,
        compare,
        demo,
        field_map,
        fit_table,
        history,
        lens_show,
        render_job,
        replay,
        score,
        selfcal,
    )  # fmt: skip

    kinds = {
        budget.BudgetResult, campaign_study.CampaignResult, lens_show.LensReport,
        centroid_eval.SweepEvaluation, compare.CompareResult, demo.DemoResult, fit_table.FitResult,
        history.HistoryResult, render_job.RenderResult, replay.ReplayResult, score.Scorecard,
        selfcal.SelfcalResult, field_map.FieldMapReport,
    }  # fmt: skip
    names = {c.NAME for c in COMMANDS}
    assert {k.kind for k in kinds} <= names  # what main checks up front is what save writes
    assert render_job.RenderResult.kind == "render" and fit_table.FitResult.kind == "fit-table"
    # centroid-eval --dataset writes a scorecard, score's files: its folder holds a score.
    from avubench.bench.cli import centroid_eval as cli_eval

    assert cli_eval.out_kind(argparse.Namespace(dataset="set")) == score.Scorecard.kind == "score"
    assert cli_eval.out_kind(argparse.Namespace(dataset=None)) == centroid_eval.SweepEvaluation.kind


def test_the_marker_lists_every_file_with_its_size_and_hash(tmp_path):
    out = Alpha({"a.txt": "α\n", "sub": {"b.bin": b"\x00\x01"}}).save(tmp_path / "r")
    marker = read_marker(out)
    assert marker["kind"] == "alpha" and marker["version"] and marker["written"].endswith("+00:00")
    assert set(marker["files"]) == {"a.txt", "sub/b.bin"}
    for name, entry in marker["files"].items():
        data = (out / name).read_bytes()
        assert entry == {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    assert _siblings(out) == []  # no temporary sibling left


def test_a_rerun_replaces_the_whole_set(tmp_path):
    out = tmp_path / "r"
    Alpha({"a.txt": "1", "frames": {"f1.txt": "x", "f2.txt": "y"}, "launch.csv": "a\n"}).save(out)
    Alpha({"a.txt": "2", "frames": {"f1.txt": "z"}}).save(out)
    assert set(_tree(out)) == {MARKER, "a.txt", "frames/f1.txt"}  # stale frames and launch.csv gone
    assert (out / "a.txt").read_text() == "2" and _siblings(out) == []


def test_another_kind_is_refused_in_one_line_unless_overwrite(tmp_path):
    out = tmp_path / "r"
    Alpha({"a.txt": "1"}).save(out)
    before = _tree(out)
    with pytest.raises(OutputError, match=r"holds an alpha result, not a beta result.*--overwrite") as e:
        Beta().save(out)
    assert "\n" not in str(e.value) and _tree(out) == before
    Beta().save(out, overwrite=True)
    assert set(_tree(out)) == {MARKER, "beta.txt"} and read_marker(out)["kind"] == "beta"


def test_files_no_avubench_marked_are_refused_and_an_empty_folder_is_taken(tmp_path):
    stand = tmp_path / "stand"
    stand.mkdir()
    (stand / "launch.csv").write_text("launch,frame\n")
    (stand / "bench.toml").write_text("[camera]\n")
    with pytest.raises(OutputError, match=r"files no avubench marked \(bench.toml, launch.csv\)"):
        Alpha({"a.txt": "1"}).save(stand)
    assert (stand / "bench.toml").read_text() == "[camera]\n"
    (tmp_path / "empty").mkdir()
    Alpha({"a.txt": "1"}).save(tmp_path / "empty")
    legacy = tmp_path / "legacy"  # a dataset from before markers: its plan.json
    legacy.mkdir()
    (legacy / "plan.json").write_text("{}")
    with pytest.raises(OutputError, match="holds a dataset result"):
        Alpha({"a.txt": "1"}).save(legacy)


@pytest.mark.parametrize("error", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_a_failed_or_interrupted_save_leaves_the_old_result_and_no_mix(tmp_path, error):
    out = tmp_path / "r"
    Alpha({"a.txt": "old", "b.txt": "old"}).save(out)
    before = _tree(out)

    def fails(path: Path) -> None:
        path.write_bytes(b"part")
        raise error

    with pytest.raises((OutputError, KeyboardInterrupt)) as e:
        Alpha({"a.txt": "new", "b.txt": fails}).save(out)
    if isinstance(error, OSError):
        assert "No space left on device" in str(e.value)
    assert _tree(out) == before and _siblings(out) == []


def test_a_pdf_without_its_end_is_not_moved_into_place(tmp_path):
    out = tmp_path / "r"
    Alpha({"protocol.pdf": b"%PDF-1.4\n1 0 obj\n%%EOF\n"}).save(out)
    before = _tree(out)
    cut = b"%PDF-1.4\n" + b"0" * 8183  # 8192 bytes, as a full disk left it
    with pytest.raises(OutputError, match=r"'protocol.pdf' was not written whole \(not a whole PDF file\)"):
        Alpha({"protocol.pdf": lambda p: p.write_bytes(cut)}).save(out)
    assert _tree(out) == before and _siblings(out) == []


def test_completeness_checks(tmp_path):
    png, js, pq = tmp_path / "a.png", tmp_path / "a.json", tmp_path / "a.parquet"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00\x00\x00\x00IEND\xaeB`\x82")
    assert check_complete(png) is None and check_complete(png, 99) == f"{png.stat().st_size} bytes of 99"
    png.write_bytes(png.read_bytes()[:-3])
    assert check_complete(png) == "not a whole PNG file"
    js.write_text('{"a": [1, 2')
    assert check_complete(js) == "unreadable"
    pq.write_bytes(b"PAR1....PAR")
    assert check_complete(pq) == "not a whole PARQUET file"


def test_a_killed_runs_sibling_is_removed_and_a_live_ones_kept(tmp_path):
    out = tmp_path / "r"
    dead = tmp_path / ".r.avustage-999999999-abcd"
    live = tmp_path / f".r.avustage-{os.getpid()}-beef"
    for d in (dead, live):
        d.mkdir()
        (d / "x").write_text("x")
    Alpha({"a.txt": "1"}).save(out)
    assert not dead.exists() and live.exists()


def test_the_current_folder_is_not_replaced(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputError, match="holds the current folder"):
        Alpha({"a.txt": "1"}).save(".")
    with ResultFolder("sub", "alpha") as f:
        f.write({"a.txt": "1"})
    assert not (tmp_path / "sub").exists()  # a block left without commit leaves nothing


def test_the_cli_refuses_another_kind_before_any_work_in_one_line(tmp_path, capsys):
    stand = tmp_path / "stand"  # a stand's launch folder: launch.csv and bench.toml, no marker
    stand.mkdir()
    (stand / "launch.csv").write_text("launch,frame\n")
    (stand / "bench.toml").write_text("# the stand's\n")
    dataset = tmp_path / "dataset"
    dataset.mkdir()
    (dataset / MARKER).write_text(json.dumps({"kind": "dataset"}))
    (dataset / "bench.toml").write_text("# the dataset's\n")
    runs = [
        ["dataset", "--frames", "2", "--out", str(stand)],
        ["campaign", "--launches", "1", "--save-frames", "--out", str(dataset)],
        ["budget", "--out", str(dataset)],
        ["replay", str(stand), "--out", str(dataset)],
    ]
    for argv in runs:
        capsys.readouterr()
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--overwrite" in err[0] and "not a" in err[0], (argv, err)
    assert (stand / "bench.toml").read_text() == "# the stand's\n"
    assert (dataset / "bench.toml").read_text() == "# the dataset's\n"


def test_a_campaign_rerun_without_frames_drops_them_and_an_interrupted_one_leaves_the_old(
    tmp_path, capsys, monkeypatch
):
    out = tmp_path / "camp"
    assert (
        main(["campaign", *TINY, "--launches", "1", "--no-budget", "--save-frames", "--out", str(out)]) == 0
    )
    assert (out / "launch.csv").is_file() and len(list((out / "frames").iterdir())) == 4
    marker = read_marker(out)
    assert marker["kind"] == "campaign" and "launch.csv" in marker["files"]
    assert any(n.startswith("frames/") for n in marker["files"])
    before = _tree(out)

    def interrupted(*a: Any, **k: Any) -> None:  # after every frame was written: the end of the run
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(uncertainty, "mounting_results", interrupted)  # its last step, the frames written
        assert (
            main(["campaign", *TINY, "--launches", "1", "--no-budget", "--save-frames", "--out", str(out)])
            == 130
        )
    assert _tree(out) == before and _siblings(out) == []  # the old result, whole; no frames of the new
    assert main(["campaign", *TINY, "--launches", "1", "--no-budget", "--out", str(out)]) == 0
    assert not (out / "launch.csv").exists() and not (out / "frames").exists()
    assert "frames.csv" in _tree(out) and _siblings(out) == []


def test_a_replay_whose_pdf_is_cut_keeps_the_old_replay(tmp_path, capsys, monkeypatch):
    stand = tmp_path / "stand"
    run = campaign_study.run_campaign(load_bench(overrides=TINY[1::2]), 1, frames_dir=stand)
    run.save(stand)  # the frames written into the folder saved into are carried in
    assert read_marker(stand)["kind"] == "campaign" and (stand / "launch.csv").is_file()
    monkeypatch.setattr(protocol, "chromium", lambda: None)
    out = tmp_path / "rep"
    assert main(["replay", str(stand), "--out", str(out)]) in (0, 1)
    before = _tree(out)

    def cut_pdf(page: Path, pdf: Path) -> bool:  # the disk fills while Chromium prints
        Path(pdf).write_bytes(b"%PDF-1.4\n" + b"0" * 8183)
        return True

    monkeypatch.setattr(protocol, "print_pdf", cut_pdf)
    capsys.readouterr()
    assert main(["replay", str(stand), "--out", str(out), "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "protocol.pdf" in err[0] and "left as it was" in err[0]
    assert _tree(out) == before and _siblings(out) == []


def test_a_manifest_that_cannot_be_written_says_how_to_resume(tmp_path, monkeypatch, dask_scheduler):
    from avubench.bench.studies import dataset as ds

    bench = load_bench(overrides=["camera.width_px=64", "camera.height_px=64", "render.spp=49"])
    specs = ds.plan_frames(bench, 2, "grid", seed=3)

    def disk_full(rows: list[dict[str, Any]], path: Path) -> None:
        raise OutputError(f"cannot write '{path}': No space left on device")

    with monkeypatch.context() as m:
        m.setattr(ds, "write_manifest", disk_full)
        with pytest.raises(
            ds.DatasetError, match=r"could not write the manifest .*2 frames done are kept.*rerun"
        ):
            ds.run_dataset(bench, tmp_path / "set", specs, scheduler=dask_scheduler)
    assert not (tmp_path / "set" / "manifest.parquet").exists()
    again = ds.run_dataset(bench, tmp_path / "set", specs, scheduler=dask_scheduler)  # the rerun it names
    assert (again.rendered, again.resumed) == (0, 2) and (tmp_path / "set" / "manifest.parquet").is_file()
    assert read_marker(tmp_path / "set")["kind"] == "dataset"


def test_a_dataset_folder_is_claimed_in_place_and_another_kind_emptied_only_with_overwrite(tmp_path):
    from avubench.bench.output.folders import claim_folder

    out = tmp_path / "set"
    Alpha({"a.txt": "1", "frames": {"f.txt": b"x"}}).save(out)
    with pytest.raises(OutputError, match="holds an alpha result, not a dataset result"):
        claim_folder(out, "dataset")
    assert (out / "a.txt").is_file()
    (out / ".avubench.lock").write_text("{}")  # the run's own lock, taken before the claim
    claim_folder(out, "dataset", overwrite=True)
    assert sorted(p.name for p in out.iterdir()) == [".avubench.json", ".avubench.lock"]
    assert read_marker(out)["kind"] == "dataset"
    (out / "frame_000000.json").write_text("{}")  # built in place: a claim again keeps its frames
    claim_folder(out, "dataset")
    assert (out / "frame_000000.json").is_file() and _siblings(out) == []


def test_a_linked_folder_is_replaced_where_the_link_leads(tmp_path):
    real, link = tmp_path / "real", tmp_path / "link"
    Alpha({"a.txt": "1"}).save(real)
    link.symlink_to(real)
    Alpha({"b.txt": "2"}).save(link)
    assert link.is_symlink() and set(_tree(real)) == {MARKER, "b.txt"} and _siblings(real) == []
