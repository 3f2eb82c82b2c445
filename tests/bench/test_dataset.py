"""``avubench dataset``: the plan, Dask runs (2 workers, a real LocalCluster), determinism,
resuming, retries, clean failures, and the reader."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import BenchError, load_bench
from avubench.bench.output.folders import MARKER
from avubench.bench.studies.dataset import DatasetError, offsets_for_spot, plan_frames, run_dataset
from avubench.bench.studies.dataset_reader import load_dataset
from avubench.optics.forward import predict_spot
from avubench.scenes.detector import photo_electrons
from tests.bench.dataset_tasks import always_fail, crash_once

TINY = ["camera.width_px=64", "camera.height_px=64", "render.spp=49"]


@pytest.fixture(scope="module")
def bench():
    return load_bench(overrides=TINY)


@pytest.mark.parametrize("sampling", ["grid", "random", "lhs"])
def test_plan_places_spots_on_their_targets(bench, sampling):
    specs = plan_frames(bench, 5, sampling, seed=3)
    assert len(specs) == 5 and len({s.seed for s in specs}) == 5
    geom, cam, ret = bench.geometry(), bench.camera_model(), bench.reticle_m()
    for s in specs:
        x, y = s.target_px
        assert 6.3 - 1e-9 <= x <= 56.7 + 1e-9 and 6.3 - 1e-9 <= y <= 56.7 + 1e-9
        d_phi, d_psi = offsets_for_spot(bench, s.target_px)  # as the frame's worker finds them
        spot = predict_spot(geom, bench.gimbal_angles().offset(d_phi, d_psi, 0.0), cam, ret).spot_px
        assert np.hypot(spot[0] - x, spot[1] - y) < 1e-6
    assert plan_frames(bench, 5, sampling, seed=3) == specs  # deterministic


def test_sweeps_multiply_the_plan_and_are_validated(bench):
    specs = plan_frames(bench, 2, "grid", 1, ["camera.defocus_um=0:30:3", "source.power_nw=0.01:0.02:2"])
    assert len(specs) == 12 and specs[-1].values == (("camera.defocus_um", 30.0), ("source.power_nw", 0.02))
    with pytest.raises(BenchError, match=r"expected section\.key=start:stop:n"):
        plan_frames(bench, 2, "grid", 1, ["camera.defocus_um=0:30"])
    with pytest.raises(BenchError, match=r"unknown key 'camera\.defocus'"):
        plan_frames(bench, 2, "grid", 1, ["camera.defocus=0:30:2"])


def _hashes(out):
    ds = load_dataset(out)
    return {
        r["stem"]: tuple(r[f"{k}_sha256"] for k in ("irradiance_exr", "dn_png", "dn_exr", "record_json"))
        for r in ds.rows
    }


def test_same_seed_same_bytes_on_one_or_two_workers_and_a_resumed_run(bench, tmp_path, dask_scheduler):
    # One local worker, and an existing scheduler (the session's cluster, two workers): the same bytes.
    specs = plan_frames(bench, 4, "lhs", seed=7)
    one, two = tmp_path / "one", tmp_path / "two"
    s1 = run_dataset(bench, one, specs, workers=1)
    s2 = run_dataset(bench, two, specs, scheduler=dask_scheduler)
    assert s1.rendered == s2.rendered == 4 and (s1.workers, s1.scheduler) == (1, None)
    assert (s2.workers, s2.scheduler) == (None, dask_scheduler)
    assert _hashes(one) == _hashes(two)
    electrons = [r["spot_mean_electrons_e"] for r in load_dataset(two).rows]
    assert electrons == [r["spot_mean_electrons_e"] for r in load_dataset(one).rows]
    assert min(electrons) > 1e3  # lit frames: the same bytes are not those of empty ones
    # Kill-like damage: two frames lose their record (written last), one its DN frame too.
    (two / "frame_000001.json").unlink()
    (two / "frame_000003.json").unlink()
    (two / "frame_000003_dn.exr").unlink()
    s3 = run_dataset(bench, two, specs, scheduler=dask_scheduler)
    assert (s3.rendered, s3.resumed, s3.frames) == (2, 2, 4)
    assert _hashes(two) == _hashes(one)
    ds = load_dataset(two)
    assert [r["index"] for r in ds.rows] == [0, 1, 2, 3] and ds.verify() == []
    assert not [p for p in two.iterdir() if p.name.startswith(".") and p.name != MARKER]  # no partial files
    # Another plan (another seed) into the same folder is refused, in one line, touching nothing ...
    other = plan_frames(bench, 4, "lhs", seed=8)
    with pytest.raises(DatasetError, match="holds another dataset") as e:
        run_dataset(bench, two, other, scheduler=dask_scheduler)
    assert "\n" not in str(e.value) and _hashes(two) == _hashes(one)
    # ... and with overwrite it is rendered anew, not resumed from the old frames.
    s4 = run_dataset(bench, two, other, scheduler=dask_scheduler, overwrite=True)
    assert s4.rendered == 4 and _hashes(two) != _hashes(one)


def test_another_bench_or_frame_count_is_refused_and_overwrite_removes_the_old_frames(
    bench, tmp_path, capsys, dask_scheduler
):
    on = {"scheduler": dask_scheduler}
    # Issue 11, item 1: --set camera.defocus_um=0 (or another --frames) printed "resumed 4".
    specs = plan_frames(bench, 4, "grid", seed=3)
    run_dataset(bench, tmp_path, specs, **on)
    changed = bench.with_values({"camera.defocus_um": 0.0})
    with pytest.raises(DatasetError, match=r"camera\.defocus_um 25\.0 → 0\.0"):
        run_dataset(changed, tmp_path, plan_frames(changed, 4, "grid", seed=3), **on)
    with pytest.raises(DatasetError, match="frames 4 → 2"):
        run_dataset(bench, tmp_path, plan_frames(bench, 2, "grid", seed=3), **on)
    s = run_dataset(bench, tmp_path, plan_frames(bench, 2, "grid", seed=3), **on, overwrite=True)
    assert (s.rendered, s.resumed) == (2, 0)
    assert sorted(p.name for p in tmp_path.glob("frame_*.json")) == ["frame_000000.json", "frame_000001.json"]
    assert len(load_dataset(tmp_path)) == 2 and load_dataset(tmp_path).verify() == []
    # The CLI says it in one line, exit 2.
    sets = [a for o in TINY for a in ("--set", o)]
    assert (
        main(["dataset", *sets, "--frames", "3", "--out", str(tmp_path), "--scheduler", dask_scheduler]) == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds another dataset (frames 2 → 3" in err and "--overwrite" in err
    assert (
        main(
            [
                "dataset",
                *sets,
                "--frames",
                "3",
                "--out",
                str(tmp_path),
                "--overwrite",
                "--json",
                "--scheduler",
                dask_scheduler,
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["rendered"] == 3 and len(load_dataset(tmp_path)) == 3


def test_a_live_run_holds_the_folder_and_a_dead_ones_lock_is_taken_over(bench, tmp_path, dask_scheduler):
    import os
    import socket
    import subprocess
    import sys

    from avubench.bench.studies.dataset_folder import LOCK_NAME, lock_record

    specs = plan_frames(bench, 2, "grid", seed=2)
    tmp_path.mkdir(exist_ok=True)
    lock = tmp_path / LOCK_NAME
    # Issue 11, item 2: two runs into one folder at once corrupted it.
    lock.write_text(json.dumps(lock_record(os.getpid())))
    with pytest.raises(DatasetError, match=f"being written by another avubench run \\(pid {os.getpid()}"):
        run_dataset(bench, tmp_path, specs, scheduler=dask_scheduler)
    assert not list(tmp_path.glob("frame_*"))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    lock.write_text(json.dumps({"host": socket.gethostname(), "pid": dead.pid, "since": "then"}))
    # Issue 11, item 9: a killed writer's temporaries are removed, and verify() names them.
    litter = tmp_path / ".frame_000001_dn.exr.avubench-lv98n7gl.exr"
    litter.write_bytes(b"half a frame")
    assert run_dataset(bench, tmp_path, specs, scheduler=dask_scheduler).rendered == 2
    assert not lock.exists() and not litter.exists()
    litter.write_bytes(b"half a frame")
    assert load_dataset(tmp_path).verify() == [str(litter)]


def test_a_crashed_worker_is_retried(bench, tmp_path):
    specs = plan_frames(bench, 3, "grid", seed=2)
    s = run_dataset(bench, tmp_path, specs, workers=2, task=crash_once)
    assert s.frames == 3 and (tmp_path / ".crashed").exists()
    assert len(load_dataset(tmp_path)) == 3


def test_a_frame_that_always_fails_is_one_line_and_keeps_the_rest(bench, tmp_path, dask_scheduler):
    specs = plan_frames(bench, 4, "grid", seed=2)
    with pytest.raises(
        DatasetError, match=r"a frame failed after 1 retries \(RuntimeError: the CCD caught fire\)"
    ):
        run_dataset(bench, tmp_path, specs, scheduler=dask_scheduler, task=always_fail, retries=1)
    assert "\n" not in str(DatasetError)
    assert 0 < len(load_dataset(tmp_path)) < 4


def test_reader_arrays_truth_and_damage(bench, tmp_path, dask_scheduler):
    run_dataset(bench, tmp_path, plan_frames(bench, 2, "grid", seed=5), scheduler=dask_scheduler)
    ds = load_dataset(tmp_path)
    assert ds.images("dn").shape == (2, 64, 64)
    # The irradiance EXR holds the light the detector turned into the manifest's photo-electrons.
    inst = ds.bench.instrument()
    for i in range(2):
        electrons = float(photo_electrons(inst, ds.image(i, "irradiance")).sum())
        assert electrons == pytest.approx(ds.truth(i)["spot_mean_electrons_e"], rel=1e-6)
        assert electrons > 1e3  # a lit spot, not an empty frame
    assert ds.truth(0)["spot_x_px"] == pytest.approx(ds.truth(0)["target_x_px"], abs=1e-6)
    assert json.loads((tmp_path / "versions.json").read_text())["mitsuba"] == "3.9.1"
    assert load_bench(tmp_path / "bench.toml").to_dict() == bench.to_dict()
    shutil.copy(tmp_path / "frame_000000.png", tmp_path / "frame_000001.png")
    assert ds.verify() == [str(tmp_path / "frame_000001.png")]


def test_cli_dataset_and_its_errors(tmp_path, capsys, dask_scheduler):
    out = tmp_path / "set"
    sets = [arg for o in TINY for arg in ("--set", o)]
    argv = ["dataset", *sets, "--frames", "2", "--out", str(out), "--json", "--scheduler", dask_scheduler]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames"] == 2 and len(load_dataset(out)) == 2 and load_dataset(out).verify() == []
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert main(["dataset", "--frames", "2", "--out", str(blocked), "--scheduler", dask_scheduler]) == 2
    assert capsys.readouterr().err.startswith("avubench: error: cannot create output folder")
    assert main(["dataset", "--frames", "0", "--out", str(out)]) == 2
    assert "--frames must be at least 1" in capsys.readouterr().err


def test_centroid_eval_runs_on_a_loaded_set(bench, tmp_path, capsys, dask_scheduler):
    run_dataset(bench, tmp_path / "set", plan_frames(bench, 2, "grid", seed=4), scheduler=dask_scheduler)
    argv = ["centroid-eval", "--out", str(tmp_path / "eval"), "--dataset", str(tmp_path / "set"),
            "--methods", "com", "mle", "--json"]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)  # the scorecard (tests/bench/test_score.py)
    assert summary["frames"] == 2 and set(summary["methods"]) == {"com", "mle"}
    lines = (tmp_path / "eval" / "score_frames.csv").read_text().splitlines()
    assert len(lines) == 1 + 2 * 2
    assert summary["methods"]["mle"]["rms_px"] < 0.2
    # A plug-in beside the built-in ones: its +0.1 px bias in x is in its mean error, by name.
    plugin = "tests.pipeline.plugin_examples:biased"
    argv = ["centroid-eval", "--out", str(tmp_path / "eval2"), "--dataset", str(tmp_path / "set"),
            "--methods", "com", plugin, "--json"]  # fmt: skip
    assert main(argv) == 0
    two = json.loads(capsys.readouterr().out)["methods"]
    rows = (tmp_path / "eval2" / "score_frames.csv").read_text()
    assert set(two) == {"com", plugin} and rows.count(plugin) == 2


def test_campaign_sampling_takes_the_launch_protocol(tmp_path, dask_scheduler):
    bench = load_bench(overrides=[*TINY, "campaign.frames_per_segment=2"])
    specs = plan_frames(bench, 8, "campaign")
    info = [dict(s.info) for s in specs]
    assert [(i["launch"], i["segment"]) for i in info] == [
        (0, 0),
        (0, 0),
        (0, 1),
        (0, 1),
        (0, 2),
        (0, 2),
        (1, 0),
        (1, 0),
    ]
    assert all(s.readings_deg is not None for s in specs)
    run_dataset(bench, tmp_path, specs[:3], scheduler=dask_scheduler)
    rows = load_dataset(tmp_path).rows
    assert {"reading_phi_deg", "launch", "segment", "t_s"} <= set(rows[0])
    # The truth is the launch's (a thermal change of the mounting), not the bench file's.
    assert rows[0]["alpha_arcsec"] != bench.mounting.alpha_arcsec
    assert rows[0]["reading_phi_deg"] != rows[0]["gimbal_phi_deg"]


def test_an_unreachable_scheduler_is_one_line_and_writes_nothing(bench, tmp_path, capsys):
    # Issue 11, item 5: it waited 30 s and printed a 55-line traceback, leaving files behind.
    out = tmp_path / "set"
    with pytest.raises(DatasetError, match=r"cannot start on the Dask scheduler at tcp://127\.0\.0\.1:1"):
        run_dataset(bench, out, plan_frames(bench, 2), scheduler="tcp://127.0.0.1:1", connect_timeout_s=1.0)
    assert not out.exists()


def _frames_done(out, store: str) -> int:
    """Frames a running set has finished: its frames' records (folder), its journal's rows (store)."""
    if store == "folder":
        return len(list(out.glob("frame_*.json")))
    journal = out / "manifest.jsonl"
    return journal.read_text(encoding="utf-8").count("\n") if journal.exists() else 0


# The store's run is the folder's with its journal in place of the records (slow: one more cluster).
@pytest.mark.parametrize("store", ["folder", pytest.param("zarr", marks=pytest.mark.slow)])
def test_ctrl_c_ends_in_one_line_with_the_manifest_of_what_was_done(tmp_path, store):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "set"
    sets = [a for o in TINY for a in ("--set", o)]
    argv = [
        sys.executable,
        "-m",
        "avubench",
        "dataset",
        *sets,
        "--frames",
        "400",
        "--out",
        str(out),
        "--workers",
        "2",
        "--store",
        store,
    ]
    # As at a terminal: the run starts with SIGINT's default action and the terminal's Ctrl-C goes
    # to its whole process group, the run and its workers. A suite started in the background of a
    # script (`pytest &`) inherits SIGINT ignored, which its child would inherit and keep (as
    # Python does): the run then never hears the signal and renders all 400 frames.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen(
            argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
    finally:
        signal.signal(signal.SIGINT, previous)
    deadline = time.monotonic() + 120
    while _frames_done(out, store) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = [s for s in err.splitlines() if not s.startswith("dataset: ")]  # the plain progress lines
    assert lines == ["avubench: interrupted"], err
    done = load_dataset(out)
    assert 1 <= len(done) < 400 and done.verify() == []  # the frames the run had heard of
    assert not (out / ".avubench.lock").exists()


def test_frame_seeds_depend_on_the_index_alone_and_differ():
    from avubench.bench.studies.dataset import frame_seeds

    big, small = frame_seeds(5, 1000), frame_seeds(5, 10)
    assert list(small) == list(big[:10]) and len(set(big.tolist())) == 1000
    assert big.min() >= 0 and big.max() < 2**31 and list(frame_seeds(6, 10)) != list(small)
    # A planned frame carries its seed; its gimbal offsets are left to its worker.
    bench = load_bench(overrides=TINY)
    specs = plan_frames(bench, 3, "grid", seed=5)
    assert [s.seed for s in specs] == list(small[:3]) and specs[0].d_phi is None


def test_spots_are_placed_where_they_are_lit_unless_dark_frames_are_asked_for():
    # Issue 11, item 4: half of a default 40-frame set had no light (the return missed the pupil
    # beyond about 300 px from the centre), its manifest saying spot_in_frame = True all the same.
    from avubench.bench.studies.dataset import LIT_MIN_FRACTION
    from avubench.bench.truth import truth_record
    from avubench.scenes.lit import returned_fraction_at

    bench = load_bench()
    inst = bench.instrument()

    def lit(target):
        d_phi, d_psi = offsets_for_spot(bench, target)
        return returned_fraction_at(inst, bench.gimbal_angles().offset(d_phi, d_psi, 0.0))

    specs = plan_frames(bench, 40, "grid", seed=1)
    assert len(specs) == 40 and len({s.target_px for s in specs}) == 40  # exactly N, all distinct
    assert min(lit(s.target_px) for s in specs) >= LIT_MIN_FRACTION - 0.02  # the mask is a 25² grid
    dark = plan_frames(bench, 40, "grid", seed=1, dark_frames=True)
    from avubench.bench.cli import _parser

    assert _parser().parse_args(["dataset", "--frames", "4", "--out", "D", "--dark-frames"]).dark_frames
    fractions = [lit(s.target_px) for s in dark]
    assert len(dark) == 40 and min(fractions) == 0.0 and max(fractions) > 0.9
    for sampling in ("random", "lhs"):
        assert (
            min(lit(s.target_px) for s in plan_frames(bench, 12, sampling, seed=2)) >= LIT_MIN_FRACTION - 0.02
        )
    # The truth record says whether its spot is lit, and how much of the beam comes back.
    s = next(s for s, f in zip(dark, fractions, strict=True) if f == 0.0)
    d_phi, d_psi = offsets_for_spot(bench, s.target_px)
    truth = truth_record(bench, bench.gimbal_angles().offset(d_phi, d_psi, 0.0))
    assert truth["spot_in_frame"] and not truth["spot_lit"] and truth["returned_fraction"] == 0.0
    here = truth_record(bench)
    assert here["spot_lit"] and here["returned_fraction"] == pytest.approx(0.9916, abs=0.005)


def test_an_outside_results_file_is_scored_against_the_truth(bench, tmp_path, capsys, dask_scheduler):
    # Issue 14: a results file with a known offset and a missing frame is scored as such.
    run_dataset(bench, tmp_path / "set", plan_frames(bench, 4, "grid", seed=6), scheduler=dask_scheduler)
    ds = load_dataset(tmp_path / "set")
    lines = ["stem,x_px,y_px,sigma_px"]
    for i in range(3):  # the fourth frame is missing; the third is not a number
        t = ds.truth(i)
        x = "nan" if i == 2 else repr(t["spot_x_px"] + 0.2)
        lines.append(f"{t['stem']},{x},{t['spot_y_px']!r},0.01")
    results = tmp_path / "my_firmware.csv"
    results.write_text("\n".join(lines) + "\n")
    out = tmp_path / "score"
    assert main(["score", str(tmp_path / "set"), str(results), "--out", str(out), "--json"]) == 0
    card = json.loads(capsys.readouterr().out)
    s = card["methods"]["my_firmware"]
    assert (s["frames"], s["failures"]) == (4, 2) and s["time_per_frame_s"] is None
    assert s["bias_x_px"] == pytest.approx(0.2, abs=1e-9) and s["bias_y_px"] == pytest.approx(0.0, abs=1e-9)
    assert s["rms_px"] == pytest.approx(0.2, abs=1e-9)
    assert s["alpha_rms_arcsec"] == pytest.approx(0.2 * 26.8, rel=0.02)  # half a pixel's angle per px
    assert json.loads((out / "score.json").read_text()) == card
    assert len((out / "score_frames.csv").read_text().splitlines()) == 1 + 4
    # The same schema from centroid-eval --dataset, with its time per frame.
    assert main(["centroid-eval", "--out", str(tmp_path / "ev"), "--dataset", str(tmp_path / "set"),
                 "--methods", "com", "--json"]) == 0  # fmt: skip
    capsys.readouterr()
    com = json.loads((tmp_path / "ev" / "score.json").read_text())["methods"]["com"]
    assert set(com) == set(s) and com["failures"] == 0 and com["time_per_frame_s"] > 0
    # Bad files: one line, exit 2.
    (tmp_path / "bad.csv").write_text("name,x,y\nframe_000000,1,2\n")
    (tmp_path / "alien.csv").write_text("stem,x_px,y_px\nframe_999999,1,2\n")
    for name, message in (("bad.csv", "needs the columns stem, x_px, y_px"), ("alien.csv", "frames not in")):
        assert main(["score", str(tmp_path / "set"), str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err
