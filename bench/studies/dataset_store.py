"""A dataset run whose frames go into one Zarr store (``dataset --store zarr``): the store made
ready for the plan, and the journal of finished frames by which a killed run resumes.

The frames are the chunks of :mod:`avubench.bench.output.frame_store`'s arrays, written by the
workers at once; the truth of each is its manifest row, as for a set of files. What marks a frame
complete is its row, with the hash of each of its chunks
(:func:`~avubench.bench.output.frame_store.frame_sha256`): a worker returns the row once its
chunks' writes have returned, and the run appends it to the journal ``manifest.jsonl`` (one JSON
line a row, closed after each) the moment it hears of it. A run that
ends (done, failed or interrupted) writes ``manifest.parquet`` with every row it knows, those of
earlier runs included, and removes the journal; a run killed outright (SIGKILL, a lost machine)
leaves the journal, whose rows the next run takes with the manifest's (a last line cut short by
the kill is left out). A resumed frame's chunks are hashed again by its worker and, where one
differs from its row (a chunk lost, damaged, or half-written by a killed writer), the frame is
rendered again; a chunk without a row is rendered again whatever it holds.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from avubench import __version__
from avubench.bench.config import BenchConfig
from avubench.bench.output.frame_store import (
    STORE_NAME,
    StoreError,
    check_store,
    create_store,
    remove_partials,
)
from avubench.bench.studies.dataset_folder import JOURNAL_NAME, DatasetError

__all__ = ["FRAME_SIZE_KEYS", "Journal", "prepare_store", "store_shape"]

#: The bench keys that set a frame's size: a store's frames all have one, so a plan may not vary them.
FRAME_SIZE_KEYS = ("camera.width_px", "camera.height_px")


def store_shape(bench: BenchConfig, specs: Sequence[Any]) -> tuple[int, int]:
    """The frames' ``(rows, columns)`` px: the bench's CCD; a plan whose frames change it (a sweep
    of :data:`FRAME_SIZE_KEYS`) is refused with one line, since a store's frames share one size."""
    for s in specs:
        varied = sorted({k for k, _ in s.values if k in FRAME_SIZE_KEYS})
        if varied:
            raise DatasetError(
                f"--store zarr holds frames of one size, and the plan varies {', '.join(varied)};"
                " sweep it into one set each, or write files"
            )
    return bench.camera.height_px, bench.camera.width_px


def prepare_store(out: Path, bench: BenchConfig, specs: Sequence[Any], keys: Iterable[str]) -> None:
    """Make ``out``'s store ready for the plan ``specs``: created empty where there is none, else
    checked to be avubench's, with arrays of the plan's frames and size (one line and
    ``--overwrite`` where not), a killed writer's partial chunks removed. The arrays have a frame
    for each index up to the plan's last, whether or not the plan renders each."""
    keys = tuple(keys)
    frames = max((s.index for s in specs), default=-1) + 1
    shape = store_shape(bench, specs)
    if not (out / STORE_NAME).exists():
        create_store(out, keys, frames, shape, {"avubench": __version__})
        return
    try:
        check_store(out, keys, frames, shape)
    except StoreError as e:
        raise DatasetError(f"{e}; use --overwrite to write the store anew") from None
    remove_partials(out)


class Journal:
    """The rows of a set's finished frames (module docstring): those of the manifest and of the
    journal left by a killed run (:meth:`known`), each new one appended as it comes (:meth:`add`),
    and at the end the manifest of them all (:meth:`close`)."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.path = out / JOURNAL_NAME
        self.rows: dict[int, dict[str, Any]] = self._read()

    def _read(self) -> dict[int, dict[str, Any]]:
        rows: dict[int, dict[str, Any]] = {}
        manifest = self.out / "manifest.parquet"
        if manifest.is_file():
            import pyarrow.parquet as pq

            with contextlib.suppress(OSError, ValueError):  # unreadable: its frames are rendered again
                rows |= {r["index"]: r for r in pq.read_table(manifest).to_pylist()}
        if self.path.is_file():
            for line in self.path.read_text(encoding="utf-8").splitlines():
                try:
                    row = json.loads(line)
                except ValueError:  # the line a kill cut short
                    continue
                if isinstance(row, dict) and isinstance(row.get("index"), int):
                    rows[row["index"]] = row
        return rows

    def known(self, index: int) -> dict[str, Any] | None:
        """Frame ``index``'s row from an earlier run; ``None``: it has none (it is rendered)."""
        return self.rows.get(index)

    def add(self, row: dict[str, Any]) -> None:
        """Append ``row`` to the journal, flushed: once this returns, a kill of the run keeps it (a
        resumed frame's row is not appended: its earlier one is on disk). A journal that cannot be
        written (a full disk) ends the run in one line."""
        self.rows[row["index"]] = row  # the manifest at the end has it, whatever the journal does
        if row.get("time_resumed"):  # a resumed frame: its row of before is on disk already
            return
        try:
            with open(self.path, "a", encoding="utf-8") as f:  # closed a line: a kill loses no row
                f.write(json.dumps(row) + "\n")
        except OSError as e:
            raise DatasetError(
                f"could not write {self.path} ({e.strerror or e}); make room and rerun the same command,"
                " which resumes the frames done"
            ) from None

    def close(self, write_manifest: Any) -> None:
        """Write the manifest of every known row (``write_manifest(rows, path)``, atomic), then
        remove the journal, whose rows it now holds."""
        write_manifest(list(self.rows.values()), self.out / "manifest.parquet")
        self.path.unlink(missing_ok=True)
