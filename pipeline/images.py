"""Reading frames: EXR, PNG, 16-bit TIFF or .npy, into a float array plus their metadata.

Anything that is not a usable single-channel frame raises :class:`ImageError` with a one-line
message: a missing, empty or corrupt file, a colour image, a dtype that is not a number, an
array that is not 2-D. Non-finite pixels are not an error: :func:`load_image` reports how many
there are, and the pipeline masks them. Frames are ``img[row, col]`` (METHOD.md §7).
"""

from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["SUFFIXES", "ImageError", "LoadedImage", "load_image", "validate_array"]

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
    meta: dict[str, Any] = {}
    try:
        if suffix == ".npy":
            raw = np.load(p, allow_pickle=False)
        elif suffix == ".exr":
            import OpenEXR

            with OpenEXR.File(name) as f:
                header = dict(f.header())
                channels = f.channels()
                chan = channels.get("Y") or next(iter(channels.values()))
                raw = np.array(chan.pixels)
            meta = _metadata(header)
        else:
            import cv2

            raw = cv2.imread(name, cv2.IMREAD_UNCHANGED)
            if raw is None:
                raise ImageError(f"{name}: not a readable {suffix[1:].upper()} image")
    except ImageError:
        raise
    except Exception as e:  # the readers' own errors on a corrupt file
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ImageError(f"{name}: cannot read the image ({first})") from None
    return LoadedImage(validate_array(raw, name), str(np.asarray(raw).dtype), name, meta)
