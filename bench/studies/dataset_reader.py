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
:meth:`Dataset.verify` checks the hashes, and :meth:`Dataset.intact` one frame's images before a
scorer uses them. Two truths
per frame: the chief ray's spot (``spot_x_px``, ``spot_y_px``: :meth:`Dataset.spot_px`) and the
centre of the frame's noise-free light (``light_x_px``, ``light_y_px``: :meth:`Dataset.light_px`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.bench.config import BenchConfig, bench_from_toml
from avubench.bench.output.files import temporaries
from avubench.bench.output.frame_files import FILE_KEYS
from avubench.optics.instrument import Instrument
from avubench.pipeline.images import ImageError, load_image

__all__ = ["DN_FILES", "KINDS", "Dataset", "load_dataset"]

#: The files that hold a frame's DN, in the order ``image(i, "dn")`` takes the first the set has
#: (the same values in each: the EXR's float32 holds every 16-bit DN exactly).
DN_FILES = ("dn_exr", "dn_png", "dn_fits")
#: Image kinds and the files that may hold them, the first the set has taken.
KINDS = {
    "dn": DN_FILES,
    "dn_exr": ("dn_exr",),
    "dn_png": ("dn_png",),
    "dn_fits": ("dn_fits",),
    "irradiance": ("irradiance_exr",),
}
#: The files of a frame that are images (checked by :meth:`Dataset.intact`).
IMAGE_FILES = tuple(k for k in FILE_KEYS if k in {f for keys in KINDS.values() for f in keys})


@dataclass(frozen=True)
class Dataset:
    """A loaded set: its folder, its manifest rows (sorted by index) and its resolved bench."""

    root: Path
    rows: list[dict[str, Any]]
    bench: BenchConfig
    _instruments: dict[int, Instrument] = field(default_factory=dict, repr=False, compare=False)
    _intact: dict[int, bool] = field(default_factory=dict, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def files(self) -> tuple[str, ...]:
        """The files each frame of the set has (keys of
        :data:`~avubench.bench.output.frame_files.FRAME_FILES`): those with a ``<key>_path`` column."""
        columns = self.rows[0] if self.rows else {}
        return tuple(k for k in FILE_KEYS if f"{k}_path" in columns)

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
                f"render it with --files holding one of {', '.join(DN_FILES)}"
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
            what, have = " or ".join(KINDS[kind]), ", ".join(self.files)
            raise ImageError(f"{self.root}: the set has no {what} file (its files: {have})")
        return load_image(self.root / self.rows[i][f"{key}_path"]).data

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
                _sha256(self.root / r[f"{k}_path"]) == r.get(f"{k}_sha256")
                for k in IMAGE_FILES
                if k in self.files
            )
        return self._intact[i]

    def verify(self) -> list[str]:
        """Files whose SHA-256 differs from the manifest's, and unfinished temporaries a killed run
        left (empty when the set is intact)."""
        bad = [str(p) for p in temporaries(self.root)]
        for r in self.rows:
            for key in self.files:
                path = self.root / r[f"{key}_path"]
                digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None
                if digest != r[f"{key}_sha256"]:
                    bad.append(str(path))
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
    return Dataset(root, rows, bench)
