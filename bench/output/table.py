"""One table model for every output: a title, columns with their units, and rows of values.

A study builds its :class:`Table` once (e.g. :meth:`BudgetResult.table`); the terminal prints
it with rich (:func:`avubench.bench.output.tables.print_table`) and the HTML report renders the
same object (:func:`avubench.bench.output.report.html_table`), so the two cannot drift apart.
Cells are numbers, text, or ``None`` for an empty cell; NaN is printed as ``nan`` in the
terminal and as a dash in HTML.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Column", "Table"]


@dataclass(frozen=True)
class Column:
    """A column: its name and the unit of its values (empty: none, or text)."""

    name: str
    unit: str = ""

    @property
    def header(self) -> str:
        """``name, unit``, or the name alone."""
        return f"{self.name}, {self.unit}" if self.unit else self.name


@dataclass(frozen=True)
class Table:
    """A titled table: ``columns`` and ``rows`` of cells (one per column), and an optional note."""

    title: str
    columns: tuple[Column, ...]
    rows: tuple[tuple[Any, ...], ...]
    note: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for r in self.rows:
            if len(r) != len(self.columns):
                raise ValueError(f"table {self.title!r}: {len(r)} cells for {len(self.columns)} columns")

    @classmethod
    def of(
        cls, title: str, columns: Sequence[str | Column], rows: Sequence[Sequence[Any]], note: str = ""
    ) -> Table:
        """A table from column names (or :class:`Column`) and rows of any sequence type."""
        cols = tuple(c if isinstance(c, Column) else Column(c) for c in columns)
        return cls(title, cols, tuple(tuple(r) for r in rows), note)

    @property
    def headers(self) -> tuple[str, ...]:
        """The column headers, units included."""
        return tuple(c.header for c in self.columns)

    def with_title(self, title: str) -> Table:
        """The same table under another title."""
        return Table(title, self.columns, self.rows, self.note, self.meta)
