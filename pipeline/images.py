"""Reading frames: EXR, PNG, 16-bit TIFF or .npy, into a float array plus their metadata.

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

__all__ = ["SUFFIXES", "ImageError", "LoadedImage", "load_image", "native_output_captured", "validate_array"]

SUFFIXES = (".exr", ".png", ".tif", ".tiff", ".npy")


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


def load_image(path: str | Path) -> LoadedImage:
    """Read a frame (see the module docstring); :class:`ImageError` if it cannot be one."""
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
            raw, meta = _read(p, suffix)
    except ImageError:
        raise
    except Exception as e:  # the readers' own errors on a corrupt file
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        said = f"; the reader said: {chatter[-1][:200]}" if chatter else ""
        raise ImageError(f"{name}: cannot read the image, corrupt or truncated ({first}{said})") from None
    if raw is None:
        said = f" ({chatter[0]})" if chatter else ""
        raise ImageError(f"{name}: not a readable {suffix[1:].upper()} image{said}")
    return LoadedImage(validate_array(raw, name), str(np.asarray(raw).dtype), name, meta)


def _read(p: Path, suffix: str) -> tuple[Any, dict[str, Any]]:
    """The raw pixels (``None`` where OpenCV cannot decode the file) and the EXR header's records."""
    name = str(p)
    if suffix == ".npy":
        return np.load(p, allow_pickle=False), {}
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
