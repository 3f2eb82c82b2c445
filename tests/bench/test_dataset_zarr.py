"""``avubench dataset --store zarr`` (issue 27): the frames as one Zarr array, the folder's DN for the
same seeds; opened by dask and xarray; resumed after damage and after SIGKILL with the same bytes;
another store is another plan; score and centroid-eval read it; bad keys refused in one line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.output.frame_store import STORE_NAME, chunk_path, frame_sha256, partials
from avubench.bench.studies.dataset import DatasetError, plan_frames, run_dataset
from avubench.bench.studies.dataset_folder import JOURNAL_NAME
from avubench.bench.studies.dataset_reader import load_dataset
from avubench.pipeline.images import ImageError

TINY = ["camera.width_px=64", "camera.height_px=48", "render.spp=49"]
#: The fewest-work frames that are still lit frames (about 24 ms each on one core; vignetting off, so
#: that no frame needs its clipped pupil's far field or footprint, 39 ms with them): the resume tests.
SMALL = ["camera.width_px=32", "camera.height_px=32", "render.spp=4", "render.diffraction_draws=4096",
         "sensor.supersample=1", "effects.vignetting=false"]  # fmt: skip
BOTH = ("dn_zarr", "irradiance_zarr")


@pytest.fixture(scope="module")
def bench():
    return load_bench(overrides=TINY)


def _store_hashes(root):
    """Each frame's row hashes, by stem (the time columns left out)."""
    return {r["stem"]: tuple(r.get(f"{k}_sha256") for k in BOTH) for r in load_dataset(root).rows}


def _truth(root):
    """Each row without its times, paths and hashes: the plan and the truth."""
    skip = ("time_", "dn_", "irradiance_", "record_", "preview_", "render_json", "sensor_json")
    return [{k: v for k, v in r.items() if not k.startswith(skip)} for r in load_dataset(root).rows]


def test_the_store_holds_the_folders_frames_and_opens_in_dask_and_xarray(bench, tmp_path, dask_scheduler):
    specs = plan_frames(bench, 3, "lhs", seed=7)
    folder, store = tmp_path / "folder", tmp_path / "store"
    run_dataset(bench, folder, specs, scheduler=dask_scheduler, files="irradiance_exr,record_json,dn_png")
    s = run_dataset(bench, store, specs, scheduler=dask_scheduler, store="zarr", files=BOTH)
    assert (s.frames, s.rendered, s.resumed) == (3, 3, 0)
    f, z = load_dataset(folder), load_dataset(store)
    assert z.files == BOTH and z.verify() == []
    assert _truth(store) == _truth(folder)  # the same truth table, row for row
    for i in range(3):
        dn = z.image(i, "dn")
        assert np.array_equal(dn, f.image(i, "dn")) and dn.shape == (48, 64) and dn.max() > 1000
        assert np.array_equal(z.image(i, "irradiance"), f.image(i, "irradiance"))
        # The row's hash is of the pixels as the array holds them: uint16, little-endian.
        assert z.truth(i)["dn_zarr_sha256"] == frame_sha256(f.image(i, "dn").astype(np.uint16), "dn_zarr")
        assert json.loads(z.truth(i)["render_json"])["seed"] == specs[i].seed
    # One array [frame, row, col], a chunk a frame, as dask and xarray open it.
    import dask.array as da

    dn = da.from_zarr(str(store / STORE_NAME), component="dn")
    assert dn.shape == (3, 48, 64) and dn.dtype == np.uint16 and dn.chunksize == (1, 48, 64)
    assert np.array_equal(dn.compute(), z.images("dn").astype(np.uint16))
    assert sorted(p.name for p in (store / STORE_NAME / "dn").iterdir()) == [
        "c.0.0.0", "c.1.0.0", "c.2.0.0", "zarr.json"
    ]  # fmt: skip
    xr = pytest.importorskip("xarray")
    ds = xr.open_zarr(store / STORE_NAME)
    assert ds["dn"].dims == ("frame", "row", "col") and ds["irradiance"].attrs["units"] == "W m-2"
    assert np.array_equal(ds["irradiance"].values, z.images("irradiance").astype(np.float32))


def test_a_damaged_store_resumes_to_the_same_bytes(bench, tmp_path, dask_scheduler):
    specs = plan_frames(bench, 6, "random", seed=4)
    ref, out = tmp_path / "ref", tmp_path / "set"
    on = {"scheduler": dask_scheduler, "store": "zarr"}
    run_dataset(bench, ref, specs, **on)
    run_dataset(bench, out, specs, **on)
    chunks = {i: chunk_path(out, "dn_zarr", i) for i in range(6)}
    # Frame 1's chunk lost, frame 3's garbled, frame 4's row lost (its chunk kept: no row, no frame),
    # and a killed writer's half chunk.
    chunks[1].unlink()
    chunks[3].write_bytes(b"not zstd")
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = [r for r in pq.read_table(out / "manifest.parquet").to_pylist() if r["index"] != 4]
    pq.write_table(pa.Table.from_pylist(rows), out / "manifest.parquet")
    half = chunks[2].with_name("c.2.0.0f3e1.partial")
    half.write_bytes(b"half")
    assert load_dataset(out).verify() == [str(half), str(chunks[1]), str(chunks[3])]
    s = run_dataset(bench, out, specs, **on)
    assert (s.rendered, s.resumed) == (3, 3)
    assert _store_hashes(out) == _store_hashes(ref) and load_dataset(out).verify() == []
    for i in range(6):  # the chunk files themselves, byte for byte
        assert chunks[i].read_bytes() == chunk_path(ref, "dn_zarr", i).read_bytes()
    assert not partials(out) and not (out / JOURNAL_NAME).exists()


def test_another_store_is_another_plan_and_the_lock_holds(bench, tmp_path, dask_scheduler):
    from avubench.bench.studies.dataset_folder import LOCK_NAME, lock_record

    specs = plan_frames(bench, 2, "grid", seed=3)
    on = {"scheduler": dask_scheduler}
    run_dataset(bench, tmp_path, specs, **on)
    with pytest.raises(DatasetError, match="store folder → zarr"):
        run_dataset(bench, tmp_path, specs, **on, store="zarr")
    s = run_dataset(bench, tmp_path, specs, **on, store="zarr", overwrite=True)
    assert s.rendered == 2 and not list(tmp_path.glob("frame_*"))  # the files are gone
    with pytest.raises(DatasetError, match="files dn_zarr → dn_zarr,irradiance_zarr"):
        run_dataset(bench, tmp_path, specs, **on, store="zarr", files=BOTH)
    (tmp_path / LOCK_NAME).write_text(json.dumps(lock_record(os.getpid())))
    with pytest.raises(DatasetError, match="being written by another avubench run"):
        run_dataset(bench, tmp_path, specs, **on, store="zarr")
    (tmp_path / LOCK_NAME).unlink()
    assert run_dataset(bench, tmp_path, specs, **on, store="zarr").resumed == 2
    # A sweep of the CCD's size would give frames of two sizes: refused in one line.
    with pytest.raises(DatasetError, match=r"holds frames of one size, and the plan varies camera\.width_px"):
        run_dataset(bench, tmp_path / "sw", plan_frames(bench, 1, "grid", 1, ["camera.width_px=64:80:2"]),
                    **on, store="zarr")  # fmt: skip


def test_cli_dataset_then_score_and_centroid_eval(tmp_path, capsys, dask_scheduler):
    out = tmp_path / "set"
    sets = [a for o in TINY for a in ("--set", o)]
    argv = ["dataset", *sets, "--frames", "3", "--out", str(out), "--store", "zarr", "--json",
            "--scheduler", dask_scheduler]  # fmt: skip
    assert main(argv) == 0 and json.loads(capsys.readouterr().out)["rendered"] == 3
    assert main(argv) == 0 and json.loads(capsys.readouterr().out)["resumed"] == 3
    ds = load_dataset(out)
    assert ds.files == ("dn_zarr",) and ds.file_of("irradiance") is None
    with pytest.raises(ImageError, match=r"the set has no irradiance_zarr file \(its files: dn_zarr\)"):
        ds.image(0, "irradiance")
    lines = ["stem,x_px,y_px"] + [f"{r['stem']},{r['spot_x_px'] + 0.1!r},{r['spot_y_px']!r}" for r in ds.rows]
    (tmp_path / "mine.csv").write_text("\n".join(lines) + "\n")
    assert main(["score", str(out), str(tmp_path / "mine.csv"), "--out", str(tmp_path / "sc"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)["methods"]["mine"]
    assert (s["frames"], s["failures"]) == (3, 0) and s["bias_x_px"] == pytest.approx(0.1, abs=1e-9)
    ev = ["centroid-eval", "--dataset", str(out), "--out", str(tmp_path / "ev"), "--methods", "mle", "--json"]
    assert main(ev) == 0
    mle = json.loads(capsys.readouterr().out)["methods"]["mle"]
    assert mle["failures"] == 0 and mle["rms_px"] < 0.2
    # Keys of the wrong kind for the store: one line, naming the store's.
    bad = ["dataset", *sets, "--frames", "1", "--out", str(tmp_path / "b"), "--store", "zarr"]
    for files, message in (("dn_png,record_json", "'dn_png' is not an array of the Zarr store"),
                           ("irradiance_zarr", "dn_zarr cannot be left out")):  # fmt: skip
        assert main([*bad, "--files", files]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err and "dn_zarr, irradiance_zarr" in err
    assert not (tmp_path / "b").exists()


def _kill_and_resume(tmp_path, frames, kill_after, dask_scheduler, reference):
    """Start ``dataset --store zarr`` of ``frames`` SMALL frames on its own two workers, SIGKILL it
    (the run and its workers, as a lost machine) once ``kill_after`` rows are journalled, resume
    it on the session's cluster: the frames journalled before the kill are kept, each with its
    hash, and every frame is the bytes of a run that was never killed (``reference(specs, done)``:
    the indices to compare, rendered anew into another folder)."""
    out = tmp_path / "set"
    sets = [a for o in SMALL for a in ("--set", o)]
    argv = [sys.executable, "-m", "avubench", "dataset", *sets, "--frames", str(frames), "--sampling",
            "random", "--seed", "3", "--out", str(out), "--store", "zarr", "--workers", "2"]  # fmt: skip
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    journal = out / JOURNAL_NAME
    deadline = time.monotonic() + 300 + 0.5 * frames  # a loaded machine: half a second a frame
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            if journal.exists() and journal.read_bytes().count(b"\n") >= kill_after:
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read().decode()
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
    assert not (out / "manifest.parquet").exists()  # killed: only the journal says what was done
    before = {}
    for line in journal.read_text().splitlines():
        try:
            row = json.loads(line)
        except ValueError:  # a line the kill cut short
            continue
        before[row["index"]] = row["dn_zarr_sha256"]
    assert kill_after <= len(before) < frames
    bench = load_bench(overrides=SMALL)
    specs = plan_frames(bench, frames, "random", seed=3)
    s = run_dataset(bench, out, specs, scheduler=dask_scheduler, store="zarr")
    assert (s.frames, s.resumed, s.rendered) == (frames, len(before), frames - len(before))
    ds = load_dataset(out)
    assert len(ds) == frames and ds.verify() == [] and not (out / JOURNAL_NAME).exists()
    assert {r["index"]: r["dn_zarr_sha256"] for r in ds.rows if r["index"] in before} == before
    compare = sorted(reference(specs, before))
    ref = tmp_path / "ref"
    run_dataset(bench, ref, [specs[i] for i in compare], scheduler=dask_scheduler, store="zarr")
    hashes = {r["index"]: r["dn_zarr_sha256"] for r in load_dataset(ref).rows}
    assert hashes == {r["index"]: r["dn_zarr_sha256"] for r in ds.rows if r["index"] in hashes}
    for i in compare:
        assert chunk_path(out, "dn_zarr", i).read_bytes() == chunk_path(ref, "dn_zarr", i).read_bytes()
    assert min(r["spot_mean_electrons_e"] for r in ds.rows) > 100  # lit frames, not empty ones


def test_a_zarr_set_resumes_after_sigkill_with_the_same_bytes(tmp_path, dask_scheduler):
    # Every frame compared with a run that was never killed.
    _kill_and_resume(tmp_path, 32, 8, dask_scheduler, lambda specs, done: range(len(specs)))


@pytest.mark.slow
def test_a_zarr_set_of_ten_thousand_frames_resumes_after_sigkill_with_the_same_bytes(
    tmp_path, dask_scheduler
):
    # Compared with a run never killed: the frames around the kill (the last journalled, the first
    # not), every 100th, and the last.
    def near_the_kill(specs, done):
        last = max(done)
        return {
            *range(max(0, last - 20), min(len(specs), last + 40)),
            *range(0, len(specs), 100),
            len(specs) - 1,
        }

    _kill_and_resume(tmp_path, 10_000, 3_000, dask_scheduler, near_the_kill)


def test_the_journal_keeps_rendered_rows_reads_the_manifests_and_drops_a_cut_line(tmp_path):
    from avubench.bench.studies.dataset import write_manifest
    from avubench.bench.studies.dataset_store import Journal

    write_manifest([{"index": 5, "x": 0.5, "time_resumed": 0.0}], tmp_path / "manifest.parquet")
    j = Journal(tmp_path)
    j.add({"index": 0, "x": 1.0, "time_resumed": 0.0})
    j.add({"index": 5, "x": 0.5, "time_resumed": 1.0})  # resumed: its row is the manifest's already
    lines = (tmp_path / JOURNAL_NAME).read_text().splitlines()
    assert [json.loads(line)["index"] for line in lines] == [0]
    with open(tmp_path / JOURNAL_NAME, "a") as f:
        f.write('{"index": 1, "x": 2.0}\n{"index": 2, "x"')  # a kill mid-line
    again = Journal(tmp_path)  # as the next run reads it: the manifest's rows and the journal's
    assert sorted(again.rows) == [0, 1, 5] and again.known(1)["x"] == 2.0 and again.known(2) is None
    again.close(write_manifest)
    assert not (tmp_path / JOURNAL_NAME).exists()
    assert [r["index"] for r in load_dataset_rows(tmp_path)] == [0, 1, 5]


def load_dataset_rows(root):
    import pyarrow.parquet as pq

    return pq.read_table(root / "manifest.parquet").to_pylist()
