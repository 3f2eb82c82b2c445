"""A frame's files (issue 27): the FITS frame as astropy reads it, the default set unchanged, and bad
``--files`` values refused in one line."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from astropy.io import fits

from avubench.bench.cli import main
from avubench.bench.config import BenchError, load_bench
from avubench.bench.output.files import write_files
from avubench.bench.output.frame_files import DEFAULT_FILES, FILE_KEYS, check_files
from avubench.bench.studies.render_job import run_render
from avubench.pipeline.images import load_image

TINY = ["camera.width_px=64", "camera.height_px=64", "render.spp=49"]


@pytest.fixture(scope="module")
def rendered():
    return run_render(load_bench(overrides=TINY), "f", files="dn_png,dn_fits,record_json", seed=5)


def test_the_fits_frame_reads_back_in_astropy_as_the_png_and_the_truth(rendered, tmp_path):
    write_files(tmp_path, rendered.files())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.json", "f_dn.fits", "f_dn.png"]
    png = cv2.imread(str(tmp_path / "f_dn.png"), cv2.IMREAD_UNCHANGED)
    with fits.open(tmp_path / "f_dn.fits") as hdus:
        assert len(hdus) == 1
        data, header = hdus[0].data, hdus[0].header
        assert data.dtype == np.uint16 and np.array_equal(data, png) and data.max() > 1000
        assert (header["BITPIX"], header["BZERO"], header["BSCALE"], header["BUNIT"]) == (16, 32768, 1, "adu")
        assert (header["NAXIS1"], header["NAXIS2"]) == (64, 64)  # columns first
        truth = rendered.truth
        # Every scalar of the truth record is a card of its own key; a float to FITS's 20 characters;
        # a list, or a null (a table the frame was not made with), only in AVUTRUTH.
        for key, value in truth.items():
            if isinstance(value, list) or value is None:
                assert key not in header
            elif isinstance(value, float):
                assert header[key] == pytest.approx(value, rel=1e-14, abs=0), key
            else:
                assert header[key] == value and type(header[key]) is type(value), key
        assert header["spot_x_px"] == pytest.approx(truth["spot_x_px"], rel=1e-14)
        assert (header["seed"], header["sensor_seed"]) == (5, rendered.sensor["sensor_seed"])
        # The whole records, exact, in the long-string cards.
        assert json.loads(header["AVUTRUTH"]) == json.loads(json.dumps(truth))
        assert json.loads(header["AVURENDR"]) == json.loads(json.dumps(rendered.render))
        assert json.loads(header["AVUSENSR"])["sensor_seed"] == rendered.sensor["sensor_seed"]
    record = json.loads((tmp_path / "f.json").read_text())
    assert record["files"] == {"record_json": "f.json", "dn_png": "f_dn.png", "dn_fits": "f_dn.fits"}
    assert np.array_equal(load_image(tmp_path / "f_dn.fits").data, png.astype(np.float64))
    # The same frame written again: the same bytes (no date, no checksum in the header).
    again = tmp_path / "again"
    write_files(again, rendered.files())
    assert (again / "f_dn.fits").read_bytes() == (tmp_path / "f_dn.fits").read_bytes()


def test_the_default_files_are_the_five_of_before():
    assert DEFAULT_FILES == ("irradiance_exr", "record_json", "preview_png", "dn_png", "dn_exr")
    assert FILE_KEYS == ("irradiance_exr", "record_json", "preview_png", "dn_png", "dn_exr", "dn_fits")
    # Given in any order, kept in the record's: the record JSON's bytes do not depend on it.
    assert check_files("dn_exr,record_json,irradiance_exr") == ("irradiance_exr", "record_json", "dn_exr")
    assert check_files(["dn_fits", "record_json"]) == ("record_json", "dn_fits")


@pytest.mark.parametrize(
    ("files", "message"),
    [
        ("", "none given"),
        ("dn_fitz,record_json", "unknown file key 'dn_fitz'"),
        ("dn_png,record_json,dn_png", "dn_png given twice"),
        ("dn_png,,record_json", "an empty key"),
        ("dn_png,dn_fits", "record_json cannot be left out"),
    ],
)
def test_bad_files_are_one_line_naming_the_keys(files, message, tmp_path, capsys):
    with pytest.raises(BenchError, match=message):
        check_files(files)
    out = tmp_path / "set"
    args = [
        "dataset",
        "--frames",
        "1",
        "--out",
        str(out),
        "--files",
        files,
        *(a for s in TINY for a in ("--set", s)),
    ]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and ", ".join(FILE_KEYS) in err
    assert not (out / "plan.json").exists()  # refused before any work
