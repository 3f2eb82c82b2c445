"""Issue 23, groups 3, 4 and 9: frames that are bombs, hold huge or non-finite pixels, have long
names, or another size than their bench's camera. Every hostile file is made here, small."""

from __future__ import annotations

import json
import struct
import time
import zlib
from pathlib import Path

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.pipeline.centroids import METHODS
from avubench.pipeline.images import (
    MAX_ABS_PIXEL,
    ImageError,
    RawLayout,
    check_frame_shape,
    frame_size,
    load_image,
)
from avubench.pipeline.measure import measure

BOMB_PX = 20000


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_bomb(path: Path, w: int = BOMB_PX, h: int = BOMB_PX) -> Path:
    """A valid 16-bit greyscale PNG of ``w × h`` zeros, its IDAT a zlib stream of repeated
    full-flushed deflate blocks (each block 100 rows): under 1 MB on disk, 800 MB decoded."""
    row = 1 + 2 * w  # the filter byte, then 16-bit pixels
    rows_per_block = 100
    assert h % rows_per_block == 0
    co = zlib.compressobj(9)
    head_and_block = co.compress(bytes(row * rows_per_block)) + co.flush(zlib.Z_FULL_FLUSH)
    block = co.compress(bytes(row * rows_per_block)) + co.flush(zlib.Z_FULL_FLUSH)
    assert head_and_block.endswith(block)  # after a full flush each block stands alone
    total = row * h
    adler = ((total % 65521) << 16) | 1  # Adler-32 of zeros: a = 1, b = n mod 65521
    stream = head_and_block + block * (h // rows_per_block - 1) + b"\x03\x00" + struct.pack(">I", adler)
    ihdr = struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + _png_chunk(b"IHDR", ihdr)
        + _png_chunk(b"IDAT", stream)
        + _png_chunk(b"IEND", b"")
    )
    return path


def tiff_bomb(path: Path, w: int = BOMB_PX, h: int = BOMB_PX) -> Path:
    """A classic little-endian TIFF whose first IFD says ``w × h`` 16-bit pixels (one tiny strip)."""
    entries = [(256, 4, 1, w), (257, 4, 1, h), (258, 3, 1, 16), (259, 3, 1, 8), (262, 3, 1, 1)]
    entries += [(273, 4, 1, 8 + 2 + 12 * 8 + 4), (277, 3, 1, 1), (279, 4, 1, 16)]
    ifd = struct.pack("<H", len(entries))
    for tag, typ, n, value in entries:
        ifd += struct.pack("<HHI", tag, typ, n) + (
            struct.pack("<HH", value, 0) if typ == 3 else struct.pack("<I", value)
        )
    path.write_bytes(
        b"II*\x00" + struct.pack("<I", 8) + ifd + struct.pack("<I", 0) + zlib.compress(b"\0" * 64)
    )
    return path


def exr_bomb(path: Path) -> Path:
    """A small EXR whose header's dataWindow is patched to say 20000²."""
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"Y": np.zeros((8, 8), np.float32)}) as f:
        f.write(str(path))
    data = bytearray(path.read_bytes())
    at = data.index(b"dataWindow\x00box2i\x00") + len(b"dataWindow\x00box2i\x00") + 4
    data[at : at + 16] = struct.pack("<iiii", 0, 0, BOMB_PX - 1, BOMB_PX - 1)
    path.write_bytes(bytes(data))
    return path


def fits_bomb(path: Path) -> Path:
    """A FITS primary header of 20000² 16-bit pixels, and none of its data."""
    from astropy.io import fits

    hdr = fits.Header(
        [("SIMPLE", True), ("BITPIX", 16), ("NAXIS", 2), ("NAXIS1", BOMB_PX), ("NAXIS2", BOMB_PX)]
    )
    path.write_bytes(hdr.tostring().encode("ascii"))
    return path


def npy_bomb(path: Path) -> Path:
    """A .npy header of a 20000² uint16 array, and none of its data."""
    from numpy.lib import format as npy

    with path.open("wb") as f:
        npy.write_array_header_1_0(f, {"descr": "<u2", "fortran_order": False, "shape": (BOMB_PX, BOMB_PX)})
    return path


def test_the_png_bomb_is_a_real_one(tmp_path):
    import cv2

    small = png_bomb(tmp_path / "small.png", w=300, h=200)
    decoded = cv2.imread(str(small), cv2.IMREAD_UNCHANGED)  # the generator makes valid PNGs
    assert decoded.shape == (200, 300) and decoded.dtype == np.uint16 and not decoded.any()
    big = png_bomb(tmp_path / "bomb.png")
    assert big.stat().st_size < 1_000_000


@pytest.mark.parametrize(
    "make", [png_bomb, tiff_bomb, exr_bomb, fits_bomb, npy_bomb], ids=lambda f: f.__name__
)
def test_a_decompression_bomb_is_refused_from_its_header(tmp_path, make, capsys):
    suffix = {"png_bomb": ".png", "tiff_bomb": ".tif", "exr_bomb": ".exr", "fits_bomb": ".fits"}
    path = make(tmp_path / f"bomb{suffix.get(make.__name__, '.npy')}")
    assert (frame_size(path).width_px, frame_size(path).height_px) == (BOMB_PX, BOMB_PX)
    t0 = time.monotonic()
    with pytest.raises(ImageError, match=rf"{BOMB_PX}×{BOMB_PX} px .* more than a frame may be"):
        load_image(path)
    assert time.monotonic() - t0 < 1.0  # decoding 20000² took 39 s and 10 GB
    assert main(["centroid", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err


def test_a_raw_layout_beyond_the_cap_is_refused_before_its_size_is_checked(tmp_path):
    (tmp_path / "f.raw").write_bytes(b"\0" * 64)
    with pytest.raises(ImageError, match="more than a frame may be"):
        load_image(tmp_path / "f.raw", RawLayout(BOMB_PX, BOMB_PX))


def test_a_frame_of_another_size_than_the_camera_is_refused_from_its_header(tmp_path):
    import cv2

    cv2.imwrite(str(tmp_path / "f.png"), np.zeros((128, 96), np.uint16))
    np.save(tmp_path / "f.npy", np.zeros((128, 96)))
    for name in ("f.png", "f.npy"):
        with pytest.raises(ImageError, match=r"a 96×128 px frame, but the camera is 1024×1024 px"):
            load_image(tmp_path / name, shape=(1024, 1024))
        assert load_image(tmp_path / name, shape=(128, 96)).data.shape == (128, 96)
    with pytest.raises(ImageError, match="frame_size_mismatch"):
        check_frame_shape((128, 96), (96, 128), "f.npy")


def _spot(n: int = 128) -> np.ndarray:
    y, x = np.mgrid[0:n, 0:n]
    img = 500.0 + 20000.0 * np.exp(-((x - 60.3) ** 2 + (y - 66.6) ** 2) / 8.0)
    return img + np.random.default_rng(3).normal(0.0, 5.0, img.shape)


def test_solve_refuses_a_frame_of_another_size_than_its_bench(tmp_path, capsys):
    # A 128² frame on the default 1024² bench was solved with an α error of −11944″, rc 0.
    np.save(tmp_path / "small.npy", _spot())
    assert main(["solve", str(tmp_path / "small.npy")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "a 128×128 px frame, but the camera of bench default is 1024×1024" in err
    sets = ["--set", "camera.width_px=128", "--set", "camera.height_px=128"]
    assert main(["solve", str(tmp_path / "small.npy"), *sets, "--json"]) == 0
    capsys.readouterr()


def test_a_header_bench_that_disagrees_with_its_frame_is_refused(tmp_path, capsys):
    from avubench.bench.config import load_bench
    from avubench.bench.output.files import write_exr

    bench = load_bench(overrides=["camera.width_px=2048"])  # the header says 2048 wide
    write_exr(tmp_path / "f.exr", _spot(), {"avubench_bench": bench.to_toml(), "units": "DN"})
    for argv in (["centroid", str(tmp_path / "f.exr")], ["solve", str(tmp_path / "f.exr")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "the camera of the bench in its header is 2048×1024 px" in err


HOSTILE_PIXELS = {
    "times_1e300": lambda a: a * 1e300,
    "one_1e300": lambda a: np.where(a == a.max(), 1e300, a),
    "one_minus_1e300": lambda a: np.where(a == a.min(), -1e300, a),
}


@pytest.mark.parametrize("name", list(HOSTILE_PIXELS))
def test_huge_pixels_are_a_bad_frame_not_a_traceback(tmp_path, name, capsys):
    frame = HOSTILE_PIXELS[name](_spot())
    for method in METHODS:  # the library: one flag, no centroid, no warning raised
        with np.errstate(all="raise"):
            m = measure(frame, None, method)
        assert m.flags == ("pixel_overflow",) and m.centroid is None, method
    np.save(tmp_path / "f.npy", frame)
    for method in ("mle", "gauss"):  # the command line: one line naming the file
        assert main(["centroid", str(tmp_path / "f.npy"), "--method", method]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(tmp_path / "f.npy") in err and "pixel_overflow" in err


def test_the_largest_allowed_pixels_are_measured(tmp_path):
    frame = _spot() / 20500.0 * MAX_ABS_PIXEL * 0.9
    for method in METHODS:
        m = measure(frame, None, method)
        assert m.centroid is not None and np.hypot(m.centroid.x - 60.3, m.centroid.y - 66.6) < 0.3, method


def test_non_finite_pixels_are_masked_and_flagged_in_every_method(tmp_path, capsys):
    frame = _spot()
    frame[66, 61], frame[10, 10], frame[100, 3] = np.nan, np.inf, -np.inf
    for method in METHODS:
        m = measure(frame, None, method)
        assert "nonfinite_masked" in m.flags and np.hypot(m.centroid.x - 60.3, m.centroid.y - 66.6) < 0.3
    np.save(tmp_path / "f.npy", frame)
    assert main(["centroid", str(tmp_path / "f.npy"), "--method", "gauss", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["nonfinite_px"] == 3 and "nonfinite_masked" in rep["flags"]


def test_a_frame_name_too_long_is_one_line(tmp_path, capsys):
    path = tmp_path / ("f" * 300 + ".png")
    with pytest.raises(ImageError, match="cannot open"):
        load_image(path)
    assert main(["centroid", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and len(err) < 400
