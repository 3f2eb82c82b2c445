"""Reading a dataset written by ``avubench dataset``: frames as numpy arrays, plus their truth.

>>> ds = load_dataset("DIR")            # doctest: +SKIP
>>> img = ds.image(0, "dn")             # float64, img[row, col], DN, from whichever DN file it has
>>> ds.files                            # the files each frame has: ("irradiance_exr", ...)
>>> ds.truth(0)["spot_x_px"]            # the analytic spot, METHOD.md §7
>>> ds.light_px(0)                      # the centre of the frame's noise-free light, (x, y) px
>>> stack = ds.images("irradiance")     # (N, H, W), W m⁻²

The manifest (``manifest.parquet``) holds one row per frame: file paths, their SHA-256, the
truth record's fields and the frame's seed; which files a set has (``dataset --files``,
:mod:`avubench.bench.output.frame_files`) its ``<key>_path`` columns say (:attr:`Dataset.files`).
A set written with ``dataset --store zarr`` has its frames in one Zarr store instead
(:mod:`avubench.bench.output.frame_store`: ``dn_zarr``, ``irradiance_zarr``), read the same way:
frame ``i``'s chunk is that of its row's ``index``, and its hash that of its pixels.
:meth:`Dataset.verify` checks the hashes, and :meth:`Dataset.intact` one frame's images before a
scorer uses them. Two truths
per frame: the chief ray's spot (``spot_x_px``, ``spot_y_px``: :meth:`Dataset.spot_px`) and the
centre of the frame's noise-free light (``light_x_px``, ``light_y_px``: :meth:`Dataset.light_px`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.bench.config import BenchConfig, bench_from_toml
from avubench.bench.output.files import temporaries
from avubench.bench.output.frame_files import FILE_KEYS
from avubench.bench.output.frame_store import (
    STORE_FILES,
    StoreError,
    check_store,
    chunk_path,
    frame_sha256,
    open_array,
    partials,
    read_frame,
)
from avubench.optics.instrument import Instrument
from avubench.pipeline.images import ImageError, load_image

__all__ = ["DN_FILES", "KINDS", "Dataset", "load_dataset"]

#: The files that hold a frame's DN, in the order ``image(i, "dn")`` takes the first the set has
#: (the same values in each: the EXR's float32 holds every 16-bit DN exactly; a Zarr store's
#: array, the uint16 DN themselves).
DN_FILES = ("dn_exr", "dn_png", "dn_fits", "dn_zarr")
#: Image kinds and the files that may hold them, the first the set has taken.
KINDS = {
    "dn": DN_FILES,
    "dn_exr": ("dn_exr",),
    "dn_png": ("dn_png",),
    "dn_fits": ("dn_fits",),
    "dn_zarr": ("dn_zarr",),
    "irradiance": ("irradiance_exr", "irradiance_zarr"),
}
#: Every key a set's manifest may have files of: a frame's own files, and a Zarr store's arrays.
ALL_KEYS = FILE_KEYS + tuple(STORE_FILES)
#: The files of a frame that are images (checked by :meth:`Dataset.intact`).
IMAGE_FILES = tuple(k for k in ALL_KEYS if k in {f for keys in KINDS.values() for f in keys})


@dataclass(frozen=True)
class Dataset:
    """A loaded set: its folder, its manifest rows (sorted by index) and its resolved bench."""

    root: Path
    rows: list[dict[str, Any]]
    bench: BenchConfig
    _instruments: dict[int, Instrument] = field(default_factory=dict, repr=False, compare=False)
    _intact: dict[int, bool] = field(default_factory=dict, repr=False, compare=False)
    _arrays: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def files(self) -> tuple[str, ...]:
        """The files each frame of the set has (keys of
        :data:`~avubench.bench.output.frame_files.FRAME_FILES`, or of a Zarr store's arrays,
        :data:`~avubench.bench.output.frame_store.STORE_FILES`): those with a ``<key>_path`` column."""
        columns = self.rows[0] if self.rows else {}
        return tuple(k for k in ALL_KEYS if f"{k}_path" in columns)

    def _own(self, keys: tuple[str, ...]) -> tuple[str, ...]:
        """Those of ``keys`` a set of this one's kind can have: a Zarr store's arrays, or frame files
        (what a message names as missing)."""
        zarr = any(k in STORE_FILES for k in self.files)
        return tuple(k for k in keys if (k in STORE_FILES) == zarr)

    def file_of(self, kind: str) -> str | None:
        """The file key image ``kind`` (:data:`KINDS`) is read from in this set; ``None``: it has none."""
        if kind not in KINDS:
            raise ValueError(f"image kind must be one of {', '.join(KINDS)}; got {kind!r}")
        return next((k for k in KINDS[kind] if k in self.files), None)

    def check_dn(self) -> None:
        """Refuse, with one :class:`~avubench.pipeline.images.ImageError` line, a set with none of
        the DN files (:data:`DN_FILES`): nothing in it to measure a centroid on."""
        if self.rows and self.file_of("dn") is None:
            raise ImageError(
                f"{self.root}: the set has no DN frames (its files: {', '.join(self.files)}); "
                f"render it with --files holding one of {', '.join(self._own(DN_FILES))}"
            )

    def truth(self, i: int) -> dict[str, Any]:
        """Frame ``i``'s manifest row: truth fields, seed, file paths and hashes."""
        return self.rows[i]

    def spot_px(self, i: int) -> tuple[float, float]:
        """Frame ``i``'s chief-ray spot ``(spot_x_px, spot_y_px)``: what the solver needs."""
        r = self.rows[i]
        return float(r["spot_x_px"]), float(r["spot_y_px"])

    def light_px(self, i: int) -> tuple[float, float]:
        """The centre of frame ``i``'s noise-free light ``(light_x_px, light_y_px)``: what an
        unbiased centroid finds. A set written before these columns: from its irradiance frame
        (:func:`avubench.scenes.render.light_centre_px`, the same figure)."""
        r = self.rows[i]
        if r.get("light_x_px") is not None and r.get("light_y_px") is not None:
            return float(r["light_x_px"]), float(r["light_y_px"])
        from avubench.scenes.render import light_centre_px

        return light_centre_px(self.image(i, "irradiance"))

    @property
    def suite(self) -> dict[str, Any] | None:
        """The benchmark suite the set is (``{"name", "version", "seed"}``), from its ``plan.json``;
        ``None`` for a set not made with ``--suite`` (or made before suites)."""
        try:
            return json.loads((self.root / "plan.json").read_text(encoding="utf-8")).get("suite")
        except (OSError, ValueError, AttributeError):
            return None

    def frame_bench(self, i: int) -> BenchConfig:
        """The bench frame ``i`` was rendered with: the set's, with the frame's own overrides."""
        return self.bench.with_overrides(json.loads(self.rows[i].get("overrides", "[]")))

    def frame_instrument(self, i: int) -> Instrument:
        """:meth:`frame_bench`'s instrument, built once a frame (every reader of the frame shares it)."""
        if i not in self._instruments:
            self._instruments[i] = self.frame_bench(i).instrument()
        return self._instruments[i]

    def image(self, i: int, kind: str = "dn") -> NDArray[np.float64]:
        """Frame ``i`` as float64 ``img[row, col]``: ``dn`` (DN, from the first of :data:`DN_FILES`
        the set has), ``dn_exr``, ``dn_png``, ``dn_fits`` (DN) or ``irradiance`` (W m⁻²); a kind the
        set has no file of is refused with one :class:`~avubench.pipeline.images.ImageError` line."""
        key = self.file_of(kind)
        if key is None:
            what, have = " or ".join(self._own(KINDS[kind])), ", ".join(self.files)
            raise ImageError(f"{self.root}: the set has no {what} file (its files: {have})")
        if key in STORE_FILES:
            try:
                return self._frame(i, key).astype(np.float64)
            except StoreError as e:
                raise ImageError(str(e)) from None
        return load_image(self.root / self.rows[i][f"{key}_path"]).data

    def _frame(self, i: int, key: str) -> NDArray[Any]:
        """Frame ``i`` of the store's array ``key``, its own pixel type (the array opened once)."""
        if key not in self._arrays:
            self._arrays[key] = open_array(self.root, key)
        return read_frame(self.root, key, int(self.rows[i]["index"]), self._arrays[key])

    def _digest(self, i: int, key: str) -> str | None:
        """The SHA-256 of frame ``i``'s file ``key`` (of a store's array: of its pixels); ``None``
        where it cannot be read."""
        if key in STORE_FILES:
            try:
                return frame_sha256(self._frame(i, key), key)
            except StoreError:
                return None
        return _sha256(self.root / self.rows[i][f"{key}_path"])

    def _where(self, i: int, key: str) -> Path:
        """The file that holds frame ``i``'s ``key``: its own, or its chunk of the store."""
        if key in STORE_FILES:
            return chunk_path(self.root, key, int(self.rows[i]["index"]))
        return self.root / self.rows[i][f"{key}_path"]

    def images(self, kind: str = "dn") -> NDArray[np.float64]:
        """All frames stacked, ``(N, H, W)``."""
        return np.stack([self.image(i, kind) for i in range(len(self))])

    def intact(self, i: int) -> bool:
        """Whether frame ``i``'s image files (those of the set among the DN files and the irradiance
        EXR) have the SHA-256 the manifest holds; checked once a frame, before any reader uses them.
        A changed frame is a failure of that frame (reason ``hash_mismatch``), not a measurement."""
        if i not in self._intact:
            r = self.rows[i]
            self._intact[i] = all(
                self._digest(i, k) == r.get(f"{k}_sha256") for k in IMAGE_FILES if k in self.files
            )
        return self._intact[i]

    def verify(self) -> list[str]:
        """Files whose SHA-256 differs from the manifest's (of a Zarr store: the chunks whose pixels'
        does), and unfinished temporaries a killed run left (empty when the set is intact)."""
        bad = [str(p) for p in [*temporaries(self.root), *partials(self.root)]]
        for i, r in enumerate(self.rows):
            for key in self.files:
                if self._digest(i, key) != r[f"{key}_sha256"]:
                    bad.append(str(self._where(i, key)))
        return bad


def _sha256(path: Path) -> str | None:
    """The SHA-256 of a file, hex (:func:`avubench.bench.output.files.sha256_file`); ``None`` for one
    that cannot be read."""
    from avubench.bench.output.files import sha256_file

    try:
        return sha256_file(path)
    except OSError:
        return None


def load_dataset(path: str | Path) -> Dataset:
    """The set in ``path``; :class:`pipeline.images.ImageError` (one line) if it is not one."""
    root = Path(path)
    manifest = root / "manifest.parquet"
    if not manifest.is_file():
        raise ImageError(f"{root}: not an avubench dataset (no manifest.parquet)")
    import pyarrow.parquet as pq

    try:
        rows = sorted(pq.read_table(manifest).to_pylist(), key=lambda r: r["index"])
        bench = bench_from_toml((root / "bench.toml").read_text(encoding="utf-8"), str(root / "bench.toml"))
    except (OSError, ValueError) as e:
        raise ImageError(f"{root}: cannot read the dataset ({str(e).splitlines()[0]})") from None
    ds = Dataset(root, rows, bench)
    _check_store(ds)
    return ds


def _check_store(ds: Dataset) -> None:
    """Refuse, in one :class:`~avubench.pipeline.images.ImageError` line, a set whose manifest
    names arrays of a Zarr store that is not there, not avubench's, or not of its frames: each
    row's ``index`` a frame of it, each frame of the bench's CCD."""
    keys = [k for k in ds.files if k in STORE_FILES]
    if not keys:
        return
    indices = [r.get("index") for r in ds.rows]
    if not all(isinstance(k, int) and k >= 0 for k in indices):
        raise ImageError(f"{ds.root}: its manifest's frame indices are not all whole numbers ≥ 0")
    shape = (ds.bench.camera.height_px, ds.bench.camera.width_px)
    try:
        check_store(ds.root, keys, max(indices) + 1, shape)
    except StoreError as e:  # its message names the store
        raise ImageError(str(e)) from None
