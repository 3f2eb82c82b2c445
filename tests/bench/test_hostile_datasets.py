"""Hostile input to datasets, scores and histories (issue 23, groups 4, 9, 10, 11): seeds beyond
2⁶³ and seeds that agree in their low 32 bits, a changed frame, a stale lock, a results CSV with a
BOM, spaces and a line of only a stem, and test dates that are not ISO 8601."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies.dataset import frame_seeds, plan_frames, run_dataset
from avubench.bench.studies.dataset_folder import LOCK_NAME, lock_record
from avubench.bench.studies.dataset_reader import load_dataset
from avubench.bench.studies.history import run_history

TINY = ["camera.width_px=64", "camera.height_px=64", "render.spp=49"]
M64 = (1 << 64) - 1


def _splitmix31(seed: int, i: int) -> int:
    """SplitMix64 of ``(seed << 32) + i`` in Python integers, low 31 bits: the frame seeds of a
    seed under 2³², as every dataset made before has them."""
    z = ((seed << 32) + i + 0x9E3779B97F4A7C15) & M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return (z ^ (z >> 31)) & 0x7FFFFFFF


def test_seeds_under_2_to_the_32_keep_their_frames_and_larger_ones_differ(tmp_path, capsys):
    for seed in (0, 1, 3, 20261213, (1 << 32) - 1):
        assert frame_seeds(seed, 6).tolist() == [_splitmix31(seed, i) for i in range(6)]
    assert frame_seeds(1 << 32, 4).tolist() != frame_seeds(0, 4).tolist()
    assert frame_seeds(4294967297, 4).tolist() != frame_seeds(1, 4).tolist()
    assert frame_seeds((1 << 63) - 1, 10).min() >= 0
    bench = load_bench(overrides=TINY)
    a, b = plan_frames(bench, 3, "random", 1), plan_frames(bench, 3, "random", 4294967297)
    assert [s.seed for s in a] != [s.seed for s in b] and [s.target_px for s in a] != [s.target_px for s in b]
    capsys.readouterr()
    out = tmp_path / "set"
    assert main(["dataset", "--frames", "1", "--seed", "99999999999999999999", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "0 to 2⁶³ − 1" in err[0] and not out.exists()


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, dask_scheduler):
    root = tmp_path_factory.mktemp("hostile") / "set"
    bench = load_bench(overrides=TINY)
    run_dataset(bench, root, plan_frames(bench, 3, "random", seed=5), scheduler=dask_scheduler)
    return root


def _rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _evaluated(ds_dir, out):
    """``centroid-eval --dataset ds_dir --methods mle`` into ``out`` (exit 0): its per-frame rows."""
    argv = ["centroid-eval", "--dataset", str(ds_dir), "--out", str(out), "--json", "--methods", "mle"]
    assert main(argv) == 0
    return _rows(out / "score_frames.csv")


def test_a_changed_frame_is_a_hash_mismatch_in_centroid_eval_and_score(dataset, tmp_path, capsys):
    ds_dir = tmp_path / "set"
    shutil.copytree(dataset, ds_dir)
    ds = load_dataset(ds_dir)
    stems = [ds.truth(i)["stem"] for i in range(3)]
    # Frame 1 shifted by 3 px, as someone editing the files would.
    from avubench.bench.output.files import write_exr

    dn = np.roll(ds.image(1, "dn"), 3, axis=1).astype(np.float32)
    write_exr(ds_dir / ds.truth(1)["dn_exr_path"], dn, {"units": "DN"})
    rows = _evaluated(ds_dir, tmp_path / "ev")
    assert [r["reason"] for r in rows] == ["", "hash_mismatch", ""]
    assert json.loads((tmp_path / "ev" / "score.json").read_text())["methods"]["mle"]["failures"] == 1
    # A results CSV with a BOM, spaces after the commas and a last line holding only a stem.
    truth = [ds.truth(i) for i in range(3)]
    lines = ["stem, x_px, y_px"] + [f"{t['stem']}, {t['spot_x_px']}, {t['spot_y_px']}" for t in truth[:2]]
    lines.append(stems[2])
    results = tmp_path / "mine.csv"
    results.write_text("\ufeff" + "\n".join(lines) + "\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["score", str(ds_dir), str(results), "--out", str(tmp_path / "sc"), "--json"]) == 0
    rows = _rows(tmp_path / "sc" / "score_frames.csv")
    assert [r["reason"] for r in rows] == ["", "hash_mismatch", "not_a_number"]
    assert float(rows[0]["error_x_px"]) == 0.0


def test_a_stale_lock_of_a_live_unrelated_process_is_taken_over_with_one_warning(
    dataset, tmp_path, capsys, dask_scheduler
):
    ds_dir = tmp_path / "set"
    shutil.copytree(dataset, ds_dir)
    bench = load_bench(overrides=TINY)
    specs = plan_frames(bench, 3, "random", seed=5)
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        held = lock_record(sleeper.pid) | {"start": "another-boot:1"}  # the pid, reused
        (ds_dir / LOCK_NAME).write_text(json.dumps(held))
        capsys.readouterr()
        assert run_dataset(bench, ds_dir, specs, scheduler=dask_scheduler).resumed == 3
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "taking over a stale lock" in err[0] and str(sleeper.pid) in err[0]
        # A lock of a live process without a start time that is not avubench: stale too.
        (ds_dir / LOCK_NAME).write_text(json.dumps({k: v for k, v in held.items() if k != "start"}))
        assert run_dataset(bench, ds_dir, specs, scheduler=dask_scheduler).resumed == 3
        # ... while a live run's own lock holds.
        (ds_dir / LOCK_NAME).write_text(json.dumps(lock_record(os.getpid())))
        with pytest.raises(Exception, match="being written by another avubench run"):
            run_dataset(bench, ds_dir, specs, scheduler=dask_scheduler)
    finally:
        sleeper.kill()
        sleeper.wait()


def _replay(folder, alpha, date, **more):
    folder.mkdir()
    rep = {"launch_means": [{"launch": 0, "alpha_arcsec": alpha, "gamma_arcsec": 0.0}], "verdict": "pass",
           "instrument": {"serial_number": "SN-1", "test_date": date}, **more}  # fmt: skip
    (folder / "replay.json").write_text(json.dumps(rep))
    return str(folder)


def test_history_orders_by_parsed_dates_and_refuses_others(tmp_path):
    # Given out of order; 2025-01-15 is after 2025-01-02 though "15.01.2025"-style text would not sort so.
    dates = ["2025-02-01", "2025-01-15T12:00:00+03:00", "2025-01-02", "2025-01-15T08:00:00Z", ""]
    folders = [
        _replay(tmp_path / f"r{i}", float(i), d, replayed_at="2025-03-01T00:00:00+00:00" if not d else None)
        for i, d in enumerate(dates)
    ]
    hist = run_history(folders)
    hist.save(tmp_path / "h")
    assert [e["folder"][-2:] for e in hist.entries] == ["r2", "r3", "r1", "r0", "r4"]
    assert hist.alpha.values == (2.0, 3.0, 1.0, 0.0, 4.0)  # the moving range in date order
    assert hist.entries[-1]["date_source"] == "replayed_at"
    for bad in ("15.01.2025", "yesterday", "2024-13-45"):
        with pytest.raises(ValueError, match="not an ISO 8601 date"):
            run_history([*folders, _replay(tmp_path / f"bad{bad}", 0.0, bad)])


def test_a_seed_beside_campaign_sampling_is_refused_and_campaign_seed_counts(tmp_path, capsys):
    from avubench.bench.config import BenchError

    bench = load_bench(overrides=[*TINY, "campaign.frames_per_segment=2"])
    with pytest.raises(
        BenchError, match=r"campaign\.seed \(11\): give --set campaign\.seed=S rather than --seed"
    ):
        plan_frames(bench, 4, "campaign", seed=5)
    capsys.readouterr()
    argv = ["dataset", "--sampling", "campaign", "--frames", "4", "--out", str(tmp_path / "s")]
    assert main([*argv, "--seed", "5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--set campaign.seed=S" in err[0] and not (tmp_path / "s").exists()
    # The seed that counts for these frames is the launches': another gives other frames.
    default, other = (
        plan_frames(bench, 4, "campaign"),
        plan_frames(bench.with_values({"campaign.seed": 12}), 4, "campaign"),
    )
    assert [s.seed for s in default] != [s.seed for s in other]
    assert [s.readings_deg for s in default] != [s.readings_deg for s in other]


def test_an_avubench_process_is_told_by_its_command_not_by_a_path_that_holds_the_word():
    # In a checkout at …/avubench/.venv every Python process's interpreter path says "avubench".
    from avubench.bench.studies.dataset_folder import _is_avubench

    venv = "/ci/avubench/.venv/bin/python"
    assert not _is_avubench([venv, "-c", "import time; time.sleep(60)"])
    assert not _is_avubench([venv, "-m", "pytest", "tests/avubench_test.py"])
    assert _is_avubench(["/ci/avubench/.venv/bin/python", "/ci/avubench/.venv/bin/avubench", "dataset"])
    assert _is_avubench(["/usr/local/bin/avubench", "dataset", "--out", "x"])
    assert _is_avubench([venv, "-m", "avubench", "dataset"])
    assert _is_avubench([venv, "-m", "avubench.bench.cli"])


@pytest.fixture(scope="module")
def zarr_set(tmp_path_factory, dask_scheduler):
    root = tmp_path_factory.mktemp("hostile_zarr") / "set"
    bench = load_bench(overrides=TINY)
    run_dataset(bench, root, plan_frames(bench, 3, "random", seed=5), scheduler=dask_scheduler, store="zarr")
    return root


def _break_metadata(store):
    (store / "dn" / "zarr.json").write_text("{not json")


def _foreign(store):
    import zarr

    shutil.rmtree(store)
    group = zarr.open_group(str(store), mode="w", attributes={"title": "someone else's frames"})
    group.create_array("dn", shape=(3, 64, 64), dtype="float64")


def _too_small(store):
    from avubench.bench.output.frame_store import create_store

    shutil.rmtree(store)
    create_store(store.parent, ["dn_zarr"], 2, (64, 64), {})  # avubench's, but of two frames


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (_break_metadata, "no readable array 'dn'"),
        (_foreign, "not an avubench frame store"),
        (_too_small, "its array 'dn' is [2, 64, 64] uint16, chunks [1, 64, 64], not [≥ 3, 64, 64] uint16"),
        (shutil.rmtree, "not a readable Zarr store"),
    ],
)
def test_a_corrupted_or_foreign_zarr_store_is_one_line_in_score_and_centroid_eval(
    zarr_set, tmp_path, capsys, damage, message
):
    ds_dir = tmp_path / "set"
    shutil.copytree(zarr_set, ds_dir)
    rows = load_dataset(ds_dir).rows
    results = tmp_path / "mine.csv"
    results.write_text("stem,x_px,y_px\n" + "".join(f"{r['stem']},1,2\n" for r in rows))
    damage(ds_dir / "frames.zarr")
    capsys.readouterr()
    for argv in (
        ["score", str(ds_dir), str(results), "--out", str(tmp_path / "sc")],
        ["centroid-eval", "--dataset", str(ds_dir), "--out", str(tmp_path / "ev"), "--methods", "com"],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("avubench: error: ") and message in err, err


def test_a_changed_chunk_is_a_hash_mismatch_and_its_neighbours_are_scored(zarr_set, tmp_path, capsys):
    from avubench.bench.output.frame_store import chunk_path, write_frame

    ds_dir = tmp_path / "set"
    shutil.copytree(zarr_set, ds_dir)
    ds = load_dataset(ds_dir)
    # Frame 1 shifted by 3 px and written back as a valid chunk; frame 2's chunk garbled.
    write_frame(ds_dir, "dn_zarr", 1, np.roll(ds.image(1, "dn"), 3, axis=1).astype(np.uint16))
    chunk_path(ds_dir, "dn_zarr", 2).write_bytes(b"\x00" * 10)
    rows = _evaluated(ds_dir, tmp_path / "ev")
    assert [r["reason"] for r in rows] == ["", "hash_mismatch", "hash_mismatch"]
    assert load_dataset(ds_dir).verify() == [str(chunk_path(ds_dir, "dn_zarr", i)) for i in (1, 2)]
