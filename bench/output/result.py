"""What every study's result shares: JSON, tables, a folder of files, and a view in Jupyter.

A study computes and returns a frozen dataclass that mixes in :class:`Result`; nothing is written
until its :meth:`Result.save` is called. A result says what it is made of in three methods:

- ``to_json()``: its JSON (:class:`~avubench.bench.output.records.Record` gives the fields in order;
  most results keep the keys of their JSON file);
- ``tables()``: its :class:`~avubench.bench.output.table.Table` list, what the CLI prints, the
  report renders and Jupyter shows (``_repr_html_``);
- ``files()``: file name → content (:data:`avubench.bench.output.files.FileContent`), exactly the
  files the CLI writes; ``finish(stage)`` makes those made from them (a replay's PDF).

:meth:`Result.save` hands them to :func:`avubench.bench.output.folders.write_result_set`, the one
place where a result set reaches the disk: the folder holds one kind of result (:attr:`Result.kind`),
written whole into a temporary sibling and swapped in once complete
(:mod:`avubench.bench.output.folders`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

from avubench.bench.output.records import Record
from avubench.bench.output.table import Table

__all__ = ["Result"]


class Result(Record):
    """A mixin for a study's frozen dataclass: ``tables()``, ``files()``, ``save(dir)``, ``_repr_html_``.

    :attr:`kind` names the result in its folder's marker: by default the study's module
    (``fit_table`` → ``"fit-table"``), which is the command's name."""

    kind: ClassVar[str] = ""

    def __init_subclass__(cls, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        if not cls.__dict__.get("kind"):
            cls.kind = cls.__module__.rsplit(".", 1)[-1].replace("_", "-")

    def tables(self) -> list[Table]:
        """The result's tables, in the order the CLI prints them."""
        return []

    def files(self) -> dict[str, Any]:
        """File name → content of what :meth:`save` writes (module docstring)."""
        raise NotImplementedError(f"{type(self).__name__} writes no files")

    def finish(self, stage: Path) -> dict[str, Any]:
        """Files made from those of :meth:`files` once they are in ``stage`` (a PDF printed from a
        page); file name → content of those to write after them (none by default)."""
        return {}

    def save(self, folder: str | Path | Any, overwrite: bool = False) -> Path:
        """Write :meth:`files` (then :meth:`finish`) into ``folder``, replacing what it held; the folder.

        ``folder``: a path or an open :class:`~avubench.bench.output.folders.ResultFolder`.
        Raises :class:`~avubench.bench.output.files.OutputError` (one line) where the folder
        cannot be written, or holds another kind of result and ``overwrite`` is not asked for;
        the folder is then left as it was."""
        from avubench.bench.output.folders import write_result_set

        return write_result_set(folder, self.files(), self.kind, overwrite, self.finish)

    def _repr_html_(self) -> str:
        """Jupyter's view: the tables as HTML."""
        return "".join(t.to_html() for t in self.tables())
