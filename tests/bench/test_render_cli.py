"""``avubench render``: the frame's files, their metadata, and clean failures."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.output.files import read_exr
from avubench.bench.output.folders import MARKER

SMALL = ["--set", "camera.width_px=96", "--set", "camera.height_px=96"]


def test_render_writes_exr_json_png_with_the_truth(tmp_path, capsys):
    out = tmp_path / "frames"
    assert main(["render", *SMALL, "--out", str(out), "--spp", "400", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == [
        ".avubench.json",  # what wrote the folder (bench/output/folders.py)
        "frame_0000.exr",
        "frame_0000.json",
        "frame_0000.png",
        "frame_0000_dn.exr",
        "frame_0000_dn.png",
    ]
    img, header = read_exr(out / "frame_0000.exr")
    assert img.shape == (96, 96) and img.dtype == np.float32
    assert header["units"] == "W/m^2"
    truth = json.loads(header["avubench_truth"])
    assert truth == rec["truth"] == json.loads((out / "frame_0000.json").read_text())["truth"]
    render = json.loads(header["avubench_render"])
    # Diffraction renders 4 × 4 finer pixels: 400 / 16 = 25 = 5² samples each, 400 per CCD pixel.
    assert render["spp"] == 400
    assert render["mitsuba_variant"] == rec["render"]["mitsuba_variant"]
    sensor = json.loads(header["avubench_sensor"])
    assert sensor == rec["sensor"] and sensor["spot_mean_electrons_e"] > 1e5
    dn, dn_header = read_exr(out / "frame_0000_dn.exr")
    assert dn_header["units"] == "DN" and dn.max() > 1000 and np.all(dn == np.rint(dn))
    assert "[camera]" in header["avubench_bench"] and "width_px = 96" in header["avubench_bench"]
    # The rendered spot is where the truth says, to the pinhole's S-curve (< 0.02 px here).
    assert abs(render["centroid_x_px"] - truth["spot_x_px"]) < 0.02
    assert abs(render["centroid_y_px"] - truth["spot_y_px"]) < 0.02
    assert not [p for p in out.iterdir() if p.name.startswith(".") and p.name != MARKER]  # no temporaries


def test_render_table_output(tmp_path, capsys):
    assert main(["render", *SMALL, "--out", str(tmp_path), "--spp", "100"]) == 0
    out = capsys.readouterr().out
    assert "analytic spot" in out and "rendered centroid" in out and "flux, W" in out


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_unwritable_folder_is_one_line(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    assert main(["render", *SMALL, "--out", str(locked / "x"), "--spp", "100"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_output_path_that_is_a_file_is_one_line(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("")
    assert main(["render", *SMALL, "--out", str(target), "--spp", "100"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("avubench: error: cannot create output folder") and err.count("\n") == 1


def test_bad_spp_is_one_line(tmp_path, capsys):
    assert main(["render", "--out", str(tmp_path), "--spp", "0"]) == 2
    assert "--spp must be at least 1" in capsys.readouterr().err


def test_a_dark_frames_record_is_strict_json(tmp_path):
    # Issue 11, item 7: a frame whose return misses the pupil had a bare NaN centre of mass.
    from avubench.bench.config import load_bench
    from avubench.bench.studies.dataset import offsets_for_spot
    from avubench.bench.studies.render_job import run_render

    bench = load_bench(overrides=["render.spp=49", "sensor_models.diffraction=false"])
    d_phi, d_psi = offsets_for_spot(bench, (900.0, 512.0))  # on the CCD, outside the lit field
    rec = run_render(bench, gimbal=bench.gimbal_angles().offset(d_phi, d_psi, 0.0))
    rec.save(tmp_path)
    text = (tmp_path / rec.file_names["record_json"]).read_text()
    record = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert record["render"]["flux_W"] == 0.0 and record["render"]["centroid_x_px"] is None
    assert record["truth"]["spot_in_frame"] and not record["truth"]["spot_lit"]
