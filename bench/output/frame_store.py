"""A dataset's frames as one Zarr store (``dataset --store zarr``): the one place that knows it.

``<set>/frames.zarr`` is a Zarr (format 3) group that holds, for each key of :data:`STORE_FILES`
a set has, one array ``[frame, row, col]`` (``img[row, col]`` per frame, as every frame file):

- ``dn_zarr``, array ``dn``: the DN frame, uint16 (the DN PNG's pixels);
- ``irradiance_zarr``, array ``irradiance``: float32 CCD irradiance, W m⁻² (the irradiance EXR's).

Each chunk is one whole frame, ``(1, H, W)``, zstd-compressed, stored as the file
``c.<frame>.0.0`` in the array's folder (one folder of one file a frame: no tree of folders a
frame), so that workers write their frames at once, each its own chunk, and no write touches the
metadata. Frame ``k`` of an array is the plan's frame of index ``k`` (the manifest's ``index``); a
frame not written (yet) reads as zeros. The arrays' dimensions are named ``frame``, ``row``,
``col``, their ``units`` attribute says their unit, and the group's metadata is consolidated, so
that ``xarray.open_zarr(path)`` and ``dask.array.from_zarr(path, component="dn")`` open it as it is.
The group's ``avubench_store`` attribute (:data:`SCHEMA`) marks a store avubench wrote.

A frame's hash (:func:`frame_sha256`, the manifest's ``<key>_sha256``) is the SHA-256 of its
pixels as the array holds them (C order, little-endian), not of the chunk file's compressed bytes:
it is what a reader of the array gets back, whatever the codec. Zarr's local store writes a chunk
to ``<chunk>.<uuid>.partial`` and renames it into place; a killed writer's partial files are
:func:`partials` (removed when a run starts). A store that cannot be read as one of these is a
:class:`StoreError`, one line.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from avubench.bench.output.frame_files import FrameSource, choose_keys

if TYPE_CHECKING:  # numpy and zarr are imported where used: the command line reads the keys alone
    from numpy.typing import NDArray

__all__ = [
    "DEFAULT_STORE_FILES",
    "SCHEMA",
    "STORE_FILES",
    "STORE_KEYS",
    "STORE_NAME",
    "StoreArray",
    "StoreError",
    "check_store",
    "check_store_files",
    "chunk_path",
    "create_store",
    "frame_sha256",
    "open_array",
    "partials",
    "read_frame",
    "remove_partials",
    "write_frame",
]

#: The store's folder inside a set's.
STORE_NAME = "frames.zarr"
#: The group attribute ``avubench_store`` of a store avubench wrote.
SCHEMA = "avubench.frames/1"
#: What a killed writer's unfinished chunk is called: ``<chunk>.<uuid>.partial`` (zarr's LocalStore).
_PARTIAL = "*.partial"
#: The chunks' compression: zstd at its usual level (lossless; the hash is of the pixels).
_ZSTD_LEVEL = 3


class StoreError(ValueError):
    """A frame store that is not one avubench wrote for this set, or cannot be read; one line."""


@dataclass(frozen=True)
class StoreArray:
    """One array of the store: its name in the group, its pixel type, its ``units`` attribute, the
    bytes a pixel takes uncompressed (a disk bound), and what it holds of a rendered frame
    (``content(result)``: an ``img[row, col]`` array)."""

    name: str
    dtype: str
    units: str
    bytes_per_px: int
    content: Callable[[FrameSource], NDArray[Any]]


def _dn(r: FrameSource) -> NDArray[Any]:
    return r.dn


def _irradiance(r: FrameSource) -> NDArray[Any]:
    return r.frame.irradiance


#: The store's arrays, by the key a set's ``--files`` and manifest columns name them with.
STORE_FILES: dict[str, StoreArray] = {
    "dn_zarr": StoreArray("dn", "uint16", "DN", 2, _dn),
    "irradiance_zarr": StoreArray("irradiance", "float32", "W m-2", 4, _irradiance),
}
#: The keys of :data:`STORE_FILES`.
STORE_KEYS = tuple(STORE_FILES)
#: What ``--store zarr`` writes unless told otherwise: the DN frames alone.
DEFAULT_STORE_FILES = ("dn_zarr",)


def check_store_files(keys: str | Iterable[str]) -> tuple[str, ...]:
    """``keys`` (comma-separated text, or the keys) as a tuple in :data:`STORE_FILES`' order; an
    unknown key (a frame file's among them), one given twice, none, or a set without ``dn_zarr`` is
    refused with a :class:`~avubench.bench.config.BenchError` (one line) naming the allowed keys
    (:func:`~avubench.bench.output.frame_files.choose_keys`)."""
    return choose_keys(
        keys, STORE_KEYS, "dn_zarr", "the DN frames", "{key} is not an array of the Zarr store",
        f"with --store zarr the keys are {', '.join(STORE_KEYS)}",
    )  # fmt: skip


def _zarr() -> Any:
    import zarr

    return zarr


def create_store(
    root: str | Path, keys: Iterable[str], frames: int, shape: tuple[int, int], attributes: dict[str, Any]
) -> None:
    """Write the empty store of ``frames`` frames of ``shape`` = (rows, columns) px into ``root``
    (a set's folder), an array for each of ``keys``, the group's ``attributes`` beside
    :data:`SCHEMA`; its metadata consolidated. No frame is written."""
    zarr = _zarr()
    from zarr.codecs import ZstdCodec

    path = Path(root) / STORE_NAME
    group = zarr.open_group(str(path), mode="w", attributes={"avubench_store": SCHEMA, **attributes})
    for key in keys:
        a = STORE_FILES[key]
        group.create_array(
            a.name,
            shape=(frames, *shape),
            chunks=(1, *shape),
            dtype=a.dtype,
            fill_value=0,
            dimension_names=("frame", "row", "col"),
            chunk_key_encoding={"name": "default", "separator": "."},
            compressors=ZstdCodec(level=_ZSTD_LEVEL),
            attributes={"units": a.units},
        )
    with warnings.catch_warnings():  # consolidated metadata is zarr-python's, not yet format 3's
        warnings.simplefilter("ignore", zarr.errors.ZarrUserWarning)
        zarr.consolidate_metadata(str(path))


def open_array(root: str | Path, key: str, mode: str = "r") -> Any:
    """The store's array of ``key``; :class:`StoreError` where it cannot be opened as one."""
    zarr = _zarr()
    path = Path(root) / STORE_NAME
    try:
        return zarr.open_array(str(path), path=STORE_FILES[key].name, mode=mode)
    except Exception as e:  # a missing, foreign or damaged store: zarr's errors are of many kinds
        raise StoreError(f"{path}: no readable array {STORE_FILES[key].name!r} ({_first_line(e)})") from None


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0]}" if text else type(e).__name__


def check_store(root: str | Path, keys: Iterable[str], frames: int, shape: tuple[int, int]) -> None:
    """Refuse, with one :class:`StoreError` line, a store in ``root`` that is not avubench's (no
    :data:`SCHEMA`) or whose array of one of ``keys`` is not at least ``frames`` frames of
    ``shape`` = (rows, columns) px, one a chunk, of its pixel type."""
    import numpy as np

    zarr = _zarr()
    path = Path(root) / STORE_NAME
    try:
        schema = zarr.open_group(str(path), mode="r").attrs.get("avubench_store")
    except Exception as e:
        raise StoreError(f"{path}: not a readable Zarr store ({_first_line(e)})") from None
    if schema != SCHEMA:
        raise StoreError(f"{path}: not an avubench frame store (its avubench_store is {schema!r})")
    for key in keys:
        arr, a = open_array(root, key), STORE_FILES[key]
        want = f"[≥ {frames}, {shape[0]}, {shape[1]}] {a.dtype}, one frame a chunk"
        if (
            arr.ndim != 3
            or arr.shape[0] < frames
            or tuple(arr.shape[1:]) != tuple(shape)
            or tuple(arr.chunks) != (1, *shape)
            or np.dtype(arr.dtype) != np.dtype(a.dtype)
        ):
            got = f"{list(arr.shape)} {arr.dtype}, chunks {list(arr.chunks)}"
            raise StoreError(f"{path}: its array {a.name!r} is {got}, not {want}")


def frame_sha256(image: NDArray[Any], key: str) -> str:
    """The SHA-256 (hex) of a frame's pixels as array ``key`` holds them: its pixel type,
    little-endian, C order (module docstring)."""
    import numpy as np

    a = np.ascontiguousarray(image, dtype=np.dtype(STORE_FILES[key].dtype).newbyteorder("<"))
    return hashlib.sha256(memoryview(a).cast("B")).hexdigest()


def write_frame(root: str | Path, key: str, index: int, image: NDArray[Any]) -> str:
    """Write frame ``index`` (``img[row, col]``) as its chunk of array ``key``; its
    :func:`frame_sha256`, of the pixels written, once the chunk's write has returned."""
    import numpy as np

    a = STORE_FILES[key]
    pixels = np.asarray(image)
    if a.dtype == "uint16" and pixels.dtype != np.uint16:
        raise StoreError(f"{key}: frame {index} is {pixels.dtype}, not uint16 DN")
    pixels = pixels.astype(a.dtype, copy=False)
    open_array(root, key, "r+")[index] = pixels
    return frame_sha256(pixels, key)


def read_frame(root: str | Path, key: str, index: int, array: Any = None) -> NDArray[Any]:
    """Frame ``index`` of array ``key`` (``img[row, col]``, its pixel type); ``array``: the array,
    already open. A chunk that cannot be decoded is a :class:`StoreError`."""
    import numpy as np

    arr = open_array(root, key) if array is None else array
    try:
        return np.asarray(arr[index])
    except Exception as e:
        where = chunk_path(root, key, index)
        raise StoreError(f"{where}: cannot read frame {index} ({_first_line(e)})") from None


def chunk_path(root: str | Path, key: str, index: int) -> Path:
    """The file that holds frame ``index`` of array ``key`` (module docstring)."""
    return Path(root) / STORE_NAME / STORE_FILES[key].name / f"c.{index}.0.0"


def partials(root: str | Path) -> list[Path]:
    """Unfinished chunks a killed writer left in ``root``'s store (``<chunk>.<uuid>.partial``)."""
    store = Path(root) / STORE_NAME
    return sorted(p for a in STORE_FILES.values() for p in (store / a.name).glob(_PARTIAL))


def remove_partials(root: str | Path) -> int:
    """Remove :func:`partials`; how many there were."""
    from avubench.bench.output.files import remove_files

    return remove_files(partials(root))
