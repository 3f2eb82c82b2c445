"""Reading frames: EXR, PNG, 16-bit TIFF, FITS, .npy or raw binary, into a float array plus metadata.

FITS (``.fits``, ``.fit``, ``.fts``, astropy): the primary HDU's image, or else the first image
extension's. Raw binary (``.raw``, ``.bin``): headerless pixels (after ``offset_bytes``) whose
shape, dtype and byte order the caller gives as a :class:`RawLayout` (the bench's ``[replay]``
section); the file's size must be exactly what the layout says.

Anything that is not a usable single-channel frame raises :class:`ImageError` with a one-line
message: a missing, empty or corrupt file, a colour image, a dtype that is not a number, an
array that is not 2-D, finite pixels beyond ±:data:`MAX_ABS_PIXEL` (whose sums and squares
would overflow). Non-finite pixels are not an error: :func:`load_image` reports how many there
are, and the pipeline masks them. Frames are ``img[row, col]`` (METHOD.md §7).

Memory is bounded before anything is decoded: each format's header (PNG's IHDR, TIFF's first
IFD, the OpenEXR header's ``dataWindow``, the FITS header's ``NAXISn``, the .npy header, a raw
frame's layout) gives the frame's size, which must stay within :data:`MAX_FRAME_PX` pixels and
:data:`MAX_DECODED_BYTES` decoded, and, where the caller knows its camera (``shape``), be the
camera's (:func:`check_frame_shape`): a decompression bomb (a 20000² PNG of under 1 MB) is
refused in one line at the cost of reading its header.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "MAX_ABS_PIXEL",
    "MAX_DECODED_BYTES",
    "MAX_FRAME_PX",
    "SUFFIXES",
    "FrameSize",
    "ImageError",
    "LoadedImage",
    "RawLayout",
    "check_frame_shape",
    "frame_size",
    "load_image",
    "native_output_captured",
    "validate_array",
]

FITS_SUFFIXES = (".fits", ".fit", ".fts")
RAW_SUFFIXES = (".raw", ".bin")
SUFFIXES = (".exr", ".png", ".tif", ".tiff", ".npy", *FITS_SUFFIXES, *RAW_SUFFIXES)

#: The most pixels a frame may have (16384²), whatever its camera.
MAX_FRAME_PX = 16384 * 16384
#: The most bytes a frame's decoded pixels may take (1 GiB), in the dtype and channels its file has.
MAX_DECODED_BYTES = 1 << 30
#: The largest finite |pixel| a frame may hold: far above any count (a 16-bit DN, 10⁶ e⁻, W m⁻²),
#: far enough below float64's 1.8e308 that a frame's sums of squares cannot overflow.
MAX_ABS_PIXEL = 1e30


@dataclass(frozen=True)
class RawLayout:
    """How a headerless raw frame lies in its file: ``height_px`` rows of ``width_px`` pixels of
    ``dtype`` (a numpy name: ``uint16``, ``float32`` …), ``byteorder`` ``"little"`` or ``"big"``,
    after ``offset_bytes`` of header, rows first (``img[row, col]``)."""

    width_px: int
    height_px: int
    dtype: str = "uint16"
    byteorder: str = "little"
    offset_bytes: int = 0

    def numpy_dtype(self) -> np.dtype[Any]:
        """The pixels' dtype with its byte order."""
        return np.dtype(self.dtype).newbyteorder("<" if self.byteorder == "little" else ">")


class ImageError(ValueError):
    """An image that cannot be used as a frame; its message is one line."""


@dataclass(frozen=True)
class LoadedImage:
    """A frame as float64 ``data[row, col]``, the dtype it came in, and its metadata.

    ``metadata`` holds the EXR header's avubench records, decoded: ``truth``, ``render``,
    ``sensor`` (dicts) and ``bench`` (TOML text), and ``units``.
    """

    data: NDArray[np.float64]
    dtype: str
    path: str
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def nonfinite(self) -> int:
        """How many pixels are NaN or infinite."""
        return int(np.count_nonzero(~np.isfinite(self.data)))


@contextlib.contextmanager
def native_output_captured() -> Iterator[list[str]]:
    """Hold what C libraries (OpenEXR, libpng) print on the process's stdout and stderr.

    Their warnings would otherwise break ``--json`` on stdout and add lines to a one-line error.
    Yields a list that, on exit, holds the captured lines (for an error message to quote).
    """
    lines: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    py_out, py_err = sys.stdout, sys.stderr
    held = io.StringIO()  # the bindings also print through Python's sys.stdout
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            sys.stdout = sys.stderr = held
            yield lines
        finally:
            sys.stdout, sys.stderr = py_out, py_err
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            text = held.getvalue() + sink.read().decode("utf-8", "replace")
            lines += [s.strip() for s in text.splitlines() if s.strip()]


def validate_array(a: Any, name: str) -> NDArray[np.float64]:
    """``a`` as a float64 2-D frame, or :class:`ImageError` naming ``name`` (module docstring)."""
    arr = np.asarray(a)
    if arr.dtype.kind not in "uif":
        raise ImageError(f"{name}: pixel type {arr.dtype} is not a number; expected integers or floats")
    if arr.ndim == 3 and arr.shape[2] in (3, 4):
        raise ImageError(f"{name}: a colour image ({arr.shape[2]} channels); expected a single-channel frame")
    if arr.ndim != 2:
        raise ImageError(f"{name}: an array of shape {arr.shape}; expected a 2-D frame")
    if arr.size == 0:
        raise ImageError(f"{name}: an empty frame")
    out = arr.astype(np.float64)
    if arr.dtype.kind == "f":
        finite = np.abs(out[np.isfinite(out)])
        top = float(finite.max()) if finite.size else 0.0
        if top > MAX_ABS_PIXEL:
            raise ImageError(
                f"{name}: pixel values up to {top:.3g}, beyond the ±{MAX_ABS_PIXEL:.0e} a frame may hold"
                " (pixel_overflow)"
            )
    return out


@dataclass(frozen=True)
class FrameSize:
    """A frame's size as its file's header says: pixels across and down, channels, and the bytes
    its pixels take once decoded."""

    width_px: int
    height_px: int
    channels: int = 1
    decoded_bytes: int = 0


def check_frame_shape(
    shape: tuple[int, ...], expected: tuple[int, int], name: str, whose: str = "the camera"
) -> None:
    """:class:`ImageError` unless a frame of ``shape`` (rows, cols) is ``expected`` (rows, cols):
    a frame of another size than its camera's would be measured in the wrong pixels (its centre,
    its field). The one check of a frame's size against a camera (``solve``, ``centroid``,
    ``replay``); ``whose`` names where ``expected`` came from."""
    if tuple(shape[:2]) != tuple(expected):
        (h, w), (eh, ew) = shape[:2], expected
        raise ImageError(f"{name}: a {w}×{h} px frame, but {whose} is {ew}×{eh} px (frame_size_mismatch)")


def _png_size(head: bytes) -> FrameSize | None:
    """PNG: IHDR, the first chunk (width, height, bit depth, colour type)."""
    if len(head) < 29 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    depth, colour = head[24], head[25]
    channels = {0: 1, 2: 3, 3: 3, 4: 2, 6: 4}.get(colour, 4)
    return FrameSize(w, h, channels, w * h * channels * max(1, depth // 8))


_TIFF_TYPES = {3: ("H", 2), 4: ("I", 4), 16: ("Q", 8)}


def _tiff_size(p: Path, head: bytes) -> FrameSize | None:
    """TIFF: the first IFD's ImageWidth (256), ImageLength (257), BitsPerSample (258) and
    SamplesPerPixel (277), read without decoding (classic TIFF; BigTIFF is refused)."""
    import struct

    order = {b"II": "<", b"MM": ">"}.get(head[:2])
    if order is None or len(head) < 8 or struct.unpack(order + "H", head[2:4])[0] != 42:
        return None
    tags: dict[int, int] = {}
    with p.open("rb") as f:
        f.seek(struct.unpack(order + "I", head[4:8])[0])
        raw = f.read(2)
        if len(raw) < 2:
            return None
        count = struct.unpack(order + "H", raw)[0]
        entries = f.read(12 * count)
        for i in range(len(entries) // 12):
            tag, typ, n = struct.unpack(order + "HHI", entries[12 * i : 12 * i + 8])
            if tag in (256, 257, 258, 277) and typ in _TIFF_TYPES:
                code, size = _TIFF_TYPES[typ]
                # The first value: in the entry itself when it fits, else at its offset.
                if n * size <= 4:
                    tags[tag] = struct.unpack(order + code, entries[12 * i + 8 : 12 * i + 8 + size])[0]
                elif tag == 258:
                    tags[tag] = 16  # several samples' depths elsewhere: taken as 16 bits each
    if 256 not in tags or 257 not in tags:
        return None
    w, h, channels = tags[256], tags[257], tags.get(277, 1)
    return FrameSize(w, h, channels, w * h * channels * max(1, tags.get(258, 8) // 8))


def _exr_size(p: Path) -> FrameSize:
    """OpenEXR: the header's ``dataWindow`` and channels (float32 each, as they are read)."""
    import OpenEXR

    with OpenEXR.File(str(p), header_only=True) as f:  # the header is read while the file is open
        header = f.header()
        (x0, y0), (x1, y1) = (np.array(c, dtype=np.int64) for c in header["dataWindow"])
        channels = max(1, len(header.get("channels", ())))
    w, h = int(x1 - x0 + 1), int(y1 - y0 + 1)
    return FrameSize(w, h, channels, max(w, 0) * max(h, 0) * channels * 4)


def _fits_size(p: Path) -> FrameSize | None:
    """FITS: the first image HDU's ``NAXISn`` and ``BITPIX`` (``ZNAXISn``, ``ZBITPIX`` for a tile-
    compressed one), each HDU's header read in turn (astropy's ``Header.fromfile``) and the data
    between them skipped unread."""
    from astropy.io import fits

    with p.open("rb") as f:
        while True:
            try:
                hd = fits.Header.fromfile(f)
            except EOFError:
                return None
            zimage = hd.get("XTENSION") == "BINTABLE" and hd.get("ZIMAGE") is True
            pre = "Z" if zimage else ""
            axes = [int(hd.get(f"{pre}NAXIS{i + 1}", 0)) for i in range(int(hd.get(f"{pre}NAXIS", 0)))]
            image = "SIMPLE" in hd or hd.get("XTENSION") == "IMAGE" or zimage
            if image and axes and 0 not in axes:
                w, h = axes[0], axes[1] if len(axes) > 1 else 1
                channels = int(np.prod(axes[2:])) if len(axes) > 2 else 1
                depth = abs(int(hd.get(f"{pre}BITPIX", 8))) // 8
                return FrameSize(w, h, channels, w * h * channels * depth)
            stored = [int(hd.get(f"NAXIS{i + 1}", 0)) for i in range(int(hd.get("NAXIS", 0)))]
            size = abs(int(hd.get("BITPIX", 8))) // 8 * int(hd.get("GCOUNT", 1))
            size *= int(hd.get("PCOUNT", 0)) + (int(np.prod(stored)) if stored else 0)
            f.seek(-(-size // 2880) * 2880, 1)


def _npy_size(p: Path) -> FrameSize | None:
    """.npy: the header's shape and dtype (numpy.lib.format), the data not read."""
    from numpy.lib import format as npy

    with p.open("rb") as f:
        version = npy.read_magic(f)
        if version not in ((1, 0), (2, 0)):
            return None  # a version-3 header: np.load reads it (its data is its file's own size)
        read = npy.read_array_header_1_0 if version == (1, 0) else npy.read_array_header_2_0
        shape, _, dtype = read(f)
    if len(shape) < 2:
        return None
    h, w = int(shape[0]), int(shape[1])
    channels = int(np.prod(shape[2:])) if len(shape) > 2 else 1
    return FrameSize(w, h, channels, int(np.prod(shape)) * dtype.itemsize)


def frame_size(path: str | Path, raw: RawLayout | None = None) -> FrameSize | None:
    """The frame's size from its file's header alone (module docstring); ``None`` where the header
    does not say (a file the decoder will then refuse as it is). :class:`ImageError` where the
    file's header is not that of its suffix's format (a PNG that is not one is not decoded as
    whatever it is)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in RAW_SUFFIXES:
        return (
            None
            if raw is None
            else FrameSize(
                raw.width_px, raw.height_px, 1, raw.width_px * raw.height_px * raw.numpy_dtype().itemsize
            )
        )
    if suffix == ".exr":
        return _exr_size(p)
    if suffix in FITS_SUFFIXES:
        return _fits_size(p)
    if suffix == ".npy":
        return _npy_size(p)
    with p.open("rb") as f:
        head = f.read(32)
    size = _png_size(head) if suffix == ".png" else _tiff_size(p, head)
    if size is None:
        raise ImageError(f"{p}: not a readable {suffix[1:].upper()} image (no {suffix[1:].upper()} header)")
    return size


def _check_size(size: FrameSize, name: str, shape: tuple[int, int] | None) -> None:
    """The caps of the module docstring, then the camera's ``shape`` (rows, cols), before decoding."""
    w, h = size.width_px, size.height_px
    if w < 0 or h < 0 or w * h > MAX_FRAME_PX or size.decoded_bytes > MAX_DECODED_BYTES:
        mib = size.decoded_bytes / 2**20
        raise ImageError(
            f"{name}: its header says {w}×{h} px ({size.channels} channel(s), {mib:.0f} MiB decoded),"
            f" more than a frame may be ({math.isqrt(MAX_FRAME_PX)}² px, {MAX_DECODED_BYTES >> 30} GiB)"
        )
    if shape is not None and size.channels == 1:
        check_frame_shape((h, w), shape, name)


def _metadata(header: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in ("truth", "render", "sensor"):
        raw = header.get(f"avubench_{key}")
        if isinstance(raw, str):
            with contextlib.suppress(json.JSONDecodeError):
                out[key] = json.loads(raw)
    if isinstance(header.get("avubench_bench"), str):
        out["bench"] = header["avubench_bench"]
    if isinstance(header.get("units"), str):
        out["units"] = header["units"]
    return out


def load_image(
    path: str | Path, raw: RawLayout | None = None, shape: tuple[int, int] | None = None
) -> LoadedImage:
    """Read a frame (see the module docstring); :class:`ImageError` if it cannot be one.

    ``raw``: the layout of a raw binary frame (``.raw``, ``.bin``), which has none of its own.
    ``shape``: the camera's ``(rows, cols)`` where it is known: a frame of another size is
    refused (:func:`check_frame_shape`), from its header where it has one."""
    p = Path(path)
    name = str(p)
    suffix = p.suffix.lower()
    if suffix not in SUFFIXES:
        raise ImageError(f"{name}: unknown image type '{p.suffix}'; expected one of {', '.join(SUFFIXES)}")
    try:
        if not p.is_file():
            raise ImageError(f"{name}: no such file")
        empty = p.stat().st_size == 0
    except OSError as e:  # a name too long, a folder that cannot be searched
        raise ImageError(
            f"{name[:120]}{'…' if len(name) > 120 else ''}: cannot open ({e.strerror or e})"
        ) from None
    if empty:
        raise ImageError(f"{name}: the file is empty")
    chatter: list[str] = []
    try:
        with native_output_captured() as chatter:
            size = frame_size(p, raw)
            if size is not None:
                _check_size(size, name, shape)
            pixels, meta = _read(p, suffix, raw)
    except ImageError:
        raise
    except Exception as e:  # the readers' own errors on a corrupt file
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        said = f"; the reader said: {chatter[-1][:200]}" if chatter else ""
        raise ImageError(f"{name}: cannot read the image, corrupt or truncated ({first}{said})") from None
    if pixels is None:
        said = f" ({chatter[0]})" if chatter else ""
        raise ImageError(f"{name}: not a readable {suffix[1:].upper()} image{said}")
    data = validate_array(pixels, name)
    if shape is not None:
        check_frame_shape(data.shape, shape, name)
    return LoadedImage(data, str(np.asarray(pixels).dtype), name, meta)


def _read_raw(p: Path, layout: RawLayout | None) -> Any:
    """A raw binary frame's pixels, laid out as ``layout`` says (module docstring)."""
    if layout is None:
        raise ImageError(f"{p}: a raw frame needs its shape, dtype and byte order (the bench's [replay])")
    dtype = layout.numpy_dtype()
    want = layout.offset_bytes + layout.width_px * layout.height_px * dtype.itemsize
    size = p.stat().st_size
    if size != want:
        raise ImageError(
            f"{p}: {size} bytes, but {layout.height_px}×{layout.width_px} {layout.dtype} pixels after"
            f" {layout.offset_bytes} header bytes take {want}"
        )
    flat = np.fromfile(p, dtype=dtype, offset=layout.offset_bytes)
    return flat.reshape(layout.height_px, layout.width_px).astype(dtype.newbyteorder("="))


def _read_fits(p: Path) -> Any:
    """The primary HDU's image, else the first image extension's (astropy)."""
    from astropy.io import fits

    with fits.open(p, memmap=False) as hdus:
        for hdu in hdus:
            if isinstance(hdu, (fits.PrimaryHDU, fits.ImageHDU, fits.CompImageHDU)) and hdu.data is not None:
                return np.array(hdu.data)
    raise ImageError(f"{p}: a FITS file with no image HDU")


def _read(p: Path, suffix: str, layout: RawLayout | None = None) -> tuple[Any, dict[str, Any]]:
    """The raw pixels (``None`` where OpenCV cannot decode the file) and the EXR header's records."""
    name = str(p)
    if suffix == ".npy":
        return np.load(p, allow_pickle=False), {}
    if suffix in RAW_SUFFIXES:
        return _read_raw(p, layout), {}
    if suffix in FITS_SUFFIXES:
        return _read_fits(p), {}
    if suffix == ".exr":
        import OpenEXR

        with OpenEXR.File(name) as f:
            header = dict(f.header())
            channels = f.channels()
            chan = channels.get("Y") or next(iter(channels.values()))
            raw = np.array(chan.pixels)
        return raw, _metadata(header)
    import cv2

    return cv2.imread(name, cv2.IMREAD_UNCHANGED), {}
