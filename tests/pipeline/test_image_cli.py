"""``avubench centroid`` and ``avubench solve IMAGE``: every image format, and bad images."""

from __future__ import annotations

import json

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.pipeline.images import ImageError, load_image

SMALL = ["--set", "camera.width_px=96", "--set", "camera.height_px=96", "--set", "render.spp=529"]


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    out = tmp_path_factory.mktemp("frames")
    assert main(["render", *SMALL, "--out", str(out), "--json"]) == 0
    return out


def _json(capsys, argv, code=0):
    assert main(argv) == code, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def test_centroid_of_an_avubench_exr_uses_its_header(frames, capsys):
    rep = _json(capsys, ["centroid", str(frames / "frame_0000_dn.exr"), "--json"])
    assert rep["bench"].endswith("(header)") and not rep["flags"]
    assert np.hypot(*rep["centroid_minus_truth_px"]) < 0.05


def test_solve_an_avubench_exr_at_its_truth(frames, capsys):
    rep = _json(capsys, ["solve", str(frames / "frame_0000_dn.exr"), "--json"])
    sol = rep["solution"]["solutions"]
    assert abs(sol["exact"]["alpha_error_arcsec"]) < 2.0 and abs(sol["paper"]["gamma_error_arcsec"]) < 2.0
    assert main(["solve", str(frames / "frame_0000_dn.exr")]) == 0
    assert "alpha_error_arcsec" in capsys.readouterr().out


@pytest.mark.parametrize("fmt", ["png", "tiff", "npy"])
def test_other_formats_are_read_as_they_are(frames, tmp_path, capsys, fmt):
    import cv2

    dn = cv2.imread(str(frames / "frame_0000_dn.png"), cv2.IMREAD_UNCHANGED)
    assert dn.dtype == np.uint16
    path = tmp_path / f"frame.{fmt}"
    if fmt == "npy":
        np.save(path, dn)
    else:
        cv2.imwrite(str(path), dn)
    img = load_image(path)
    assert np.array_equal(img.data, dn) and img.dtype == "uint16"
    rep = _json(capsys, ["centroid", str(path), "--json", "--method", "tcom"])
    truth = json.loads((frames / "frame_0000.json").read_text())["truth"]
    assert abs(rep["centroid"]["x"] - truth["spot_x_px"]) < 0.1
    # Issue 11, item 10: the same frame as an EXR (with its bench) is read in e⁻, as a bare file in DN.
    assert rep["counts_unit"] == "DN"
    # Without a header, solve uses the bench given (here the one the frame was made with).
    rep = _json(capsys, ["solve", str(path), "--json", *SMALL])
    assert abs(rep["solution"]["solutions"]["exact"]["alpha_error_arcsec"]) < 5.0


def _bad_files(tmp_path):
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    (tmp_path / "corrupt.exr").write_bytes(b"v/1\x01 not an exr at all")
    (tmp_path / "corrupt.npy").write_bytes(b"\x93NUMPY nonsense")
    np.save(tmp_path / "bool.npy", np.ones((8, 8), dtype=bool))
    np.save(tmp_path / "complex.npy", np.ones((8, 8), dtype=complex))
    np.save(tmp_path / "cube.npy", np.ones((2, 8, 8)))
    np.save(tmp_path / "objects.npy", np.array([[1, 2]], dtype=np.int64).astype(np.float16))
    import cv2

    cv2.imwrite(str(tmp_path / "colour.png"), np.zeros((8, 8, 3), dtype=np.uint8))
    return {
        "empty.png": "the file is empty",
        "corrupt.png": "not a readable PNG image",
        "corrupt.exr": "cannot read the image",
        "corrupt.npy": "cannot read the image",
        "bool.npy": "pixel type bool is not a number",
        "complex.npy": "pixel type complex128 is not a number",
        "cube.npy": "an array of shape (2, 8, 8); expected a 2-D frame",
        "colour.png": "a colour image (3 channels)",
        "missing.png": "no such file",
        "notes.txt": "unknown image type '.txt'",
    }


def test_bad_images_are_one_line_errors(tmp_path, capsys):
    for name, message in _bad_files(tmp_path).items():
        with pytest.raises(ImageError, match=message.replace("(", r"\(").replace(")", r"\)")):
            load_image(tmp_path / name)
        assert main(["centroid", str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err and "Traceback" not in err, name


def test_all_zeros_and_nan_frames_give_a_clear_result(tmp_path, capsys):
    # A frame with no spot is a failed measurement: its report, one line on stderr, exit 1.
    np.save(tmp_path / "zeros.npy", np.zeros((32, 32)))
    rep = _json(capsys, ["centroid", str(tmp_path / "zeros.npy"), "--json"], code=1)
    assert rep["flags"] == ["no_spot"] and rep["centroid"] is None
    np.save(tmp_path / "nan.npy", np.full((32, 32), np.nan))
    rep = _json(capsys, ["centroid", str(tmp_path / "nan.npy"), "--json"], code=1)
    assert "no_spot" in rep["flags"] and rep["nonfinite_px"] == 32 * 32
    small = ["--set", "camera.width_px=32", "--set", "camera.height_px=32"]  # the frames' camera
    for name in ("zeros.npy", "nan.npy"):
        assert main(["solve", str(tmp_path / name), *small]) == 1
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("avubench: error: ") and "no spot was measured" in err


def test_the_irradiance_exr_is_measured_in_its_own_units(frames, capsys):
    # The render's irradiance EXR (W/m²) is not a DN frame: no gain or offset is applied to it,
    # and its spot is the render's.
    rep = _json(capsys, ["centroid", str(frames / "frame_0000.exr"), "--json"])
    assert rep["counts_unit"] == "W/m^2" and "no_spot" not in rep["flags"]
    assert np.hypot(*rep["centroid_minus_truth_px"]) < 0.05
    dn = _json(capsys, ["centroid", str(frames / "frame_0000_dn.exr"), "--json"])
    assert dn["counts_unit"] == "e-"
    sol = _json(capsys, ["solve", str(frames / "frame_0000.exr"), "--json"])["solution"]["solutions"]
    assert abs(sol["exact"]["alpha_error_arcsec"]) < 3.0 and abs(sol["exact"]["gamma_error_arcsec"]) < 3.0


def test_solve_argument_forms_are_checked(capsys):
    for argv, message in (
        (["solve"], "give IMAGE [BENCH]"),
        (["solve", "a", "b", "--spot", "1", "2"], "at most one"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err


def test_corrupt_files_give_one_line_and_the_libraries_say_nothing(frames, tmp_path, capfd):
    # OpenEXR printed a warning on stdout (breaking --json) and libpng one on stderr; capfd
    # sees what C libraries write to the process's file descriptors.
    for name in ("frame_0000_dn.exr", "frame_0000_dn.png"):
        data = (frames / name).read_bytes()
        bad = tmp_path / name
        bad.write_bytes(data[: len(data) // 2])
        assert main(["centroid", str(bad), "--json"]) == 2
        out, err = capfd.readouterr()
        assert out == "", name
        assert err.count("\n") == 1 and err.startswith(f"avubench: error: {bad}: "), err
