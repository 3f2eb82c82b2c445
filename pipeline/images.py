"""Reading frames: EXR, PNG, 16-bit TIFF, FITS, .npy or raw binary, into a float array plus metadata.

FITS (``.fits``, ``.fit``, ``.fts``, astropy): the primary HDU's image, or else the first image
extension's. Raw binary (``.raw``, ``.bin``): headerless pixels (after ``offset_bytes``) whose
shape, dtype and byte order the caller gives as a :class:`RawLayout` (the bench's ``[replay]``
section); the file's size must be exactly what the layout says.

Anything that is not a usable single-channel frame raises :class:`ImageError` with a one-line
message: a missing, empty or corrupt file, a colour image, a dtype that is not a number, an
array that is not 2-D. Non-finite pixels are not an error: :func:`load_image` reports how many
there are, and the pipeline masks them. Frames are ``img[row, col]`` (METHOD.md §7).
"""

from __future__ import annotations

import contextlib
import io
import json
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
    "SUFFIXES",
    "ImageError",
    "LoadedImage",
    "RawLayout",
    "load_image",
    "native_output_captured",
    "validate_array",
]

FITS_SUFFIXES = (".fits", ".fit", ".fts")
RAW_SUFFIXES = (".raw", ".bin")
SUFFIXES = (".exr", ".png", ".tif", ".tiff", ".npy", *FITS_SUFFIXES, *RAW_SUFFIXES)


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
    """``a`` as a float64 2-D frame, or :class:`ImageError` naming ``name``."""
    arr = np.asarray(a)
    if arr.dtype.kind not in "uif":
        raise ImageError(f"{name}: pixel type {arr.dtype} is not a number; expected integers or floats")
    if arr.ndim == 3 and arr.shape[2] in (3, 4):
        raise ImageError(f"{name}: a colour image ({arr.shape[2]} channels); expected a single-channel frame")
    if arr.ndim != 2:
        raise ImageError(f"{name}: an array of shape {arr.shape}; expected a 2-D frame")
    if arr.size == 0:
        raise ImageError(f"{name}: an empty frame")
    return arr.astype(np.float64)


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


def load_image(path: str | Path, raw: RawLayout | None = None) -> LoadedImage:
    """Read a frame (see the module docstring); :class:`ImageError` if it cannot be one.

    ``raw``: the layout of a raw binary frame (``.raw``, ``.bin``), which has none of its own."""
    p = Path(path)
    name = str(p)
    suffix = p.suffix.lower()
    if suffix not in SUFFIXES:
        raise ImageError(f"{name}: unknown image type '{p.suffix}'; expected one of {', '.join(SUFFIXES)}")
    if not p.is_file():
        raise ImageError(f"{name}: no such file")
    if p.stat().st_size == 0:
        raise ImageError(f"{name}: the file is empty")
    chatter: list[str] = []
    try:
        with native_output_captured() as chatter:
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
    return LoadedImage(validate_array(pixels, name), str(np.asarray(pixels).dtype), name, meta)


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
