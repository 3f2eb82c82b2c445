"""What every study's result shares: JSON, tables, a folder of files, and a view in Jupyter.

A study computes and returns a frozen dataclass that mixes in :class:`Result`; nothing is written
until its :meth:`Result.save` is called. A result says what it is made of in three methods:

- ``to_json()``: its JSON (:class:`~avubench.bench.output.records.Record` gives the fields in order;
  most results keep the keys of their JSON file);
- ``tables()``: its :class:`~avubench.bench.output.table.Table` list, what the CLI prints, the
  report renders and Jupyter shows (``_repr_html_``);
- ``files()``: file name → content (:data:`avubench.bench.output.files.FileContent`), exactly the
  files the CLI writes; ``stale_files()`` names those an earlier result of the same kind may have
  left in the folder that this one does not write.

:meth:`Result.save` hands them to :func:`avubench.bench.output.files.write_result_set`, the one
place where a result set reaches the disk.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from avubench.bench.output.records import Record
from avubench.bench.output.table import Table

__all__ = ["Result"]


class Result(Record):
    """A mixin for a study's frozen dataclass: ``tables()``, ``files()``, ``save(dir)``, ``_repr_html_``."""

    def tables(self) -> list[Table]:
        """The result's tables, in the order the CLI prints them."""
        return []

    def files(self) -> dict[str, Any]:
        """File name → content of what :meth:`save` writes (module docstring)."""
        raise NotImplementedError(f"{type(self).__name__} writes no files")

    def stale_files(self) -> tuple[str, ...]:
        """Files or folders of an earlier result of this kind that :meth:`save` removes first."""
        return ()

    def save(self, folder: str | Path) -> Path:
        """Write :meth:`files` into ``folder`` (created if needed; each file atomically); the folder.

        Raises :class:`~avubench.bench.output.files.OutputError` (one line) where the folder
        cannot be written."""
        from avubench.bench.output.files import write_result_set

        return write_result_set(folder, self.files(), self.stale_files())

    def _repr_html_(self) -> str:
        """Jupyter's view: the tables as HTML."""
        return "".join(t.to_html() for t in self.tables())
