"""One table model for every output: a title, columns with their units, and rows of values.

A study builds its :class:`Table` once (e.g. :meth:`BudgetResult.table`); the terminal prints
it with rich (:func:`avubench.bench.output.tables.print_table`), ``str(table)`` is the same as
plain text, and the HTML report and Jupyter render the same object (:meth:`Table.to_html`), so
they cannot drift apart. Cells are numbers, text, or ``None`` for an empty cell; NaN is printed
as a dash.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from avubench.bench.output.text import sentence

__all__ = ["Column", "Table", "fmt", "interval_text"]


def fmt(value: Any) -> str:
    """A value as table text: floats to 6 decimals (arcsec, px, deg read alike), lists joined."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "—"  # no figure, as the HTML report writes it
        if value != 0.0 and (abs(value) < 1e-3 or abs(value) >= 1e6):
            return f"{value:.3e}"
        return f"{value:.6f}"
    if isinstance(value, (list, tuple)):
        return ", ".join(fmt(v) for v in value)
    return str(value)


def interval_text(ci: Sequence[float] | None, unit: float = 1.0) -> str:
    """A 95 % interval ``[lo, hi]`` (``ci``, in a unit ``unit`` times the printed one: arcsec
    printed in у.е. with ``unit = ue_arcsec``) as a table cell, to 3 decimals; a dash for ``None``."""
    return "—" if ci is None else f"[{ci[0] / unit:.3f}, {ci[1] / unit:.3f}]"


def _html_cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "<td>—</td>"
    if isinstance(v, float):
        return f"<td>{v:.3g}</td>" if 0.0 < abs(v) < 1e-3 else f"<td>{v:.3f}</td>"
    return f"<td class='t'>{html.escape(str(v))}</td>"  # text reads from the left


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

    def numeric(self, i: int) -> bool:
        """Whether column ``i`` holds numbers only (empty cells aside): it is right-aligned."""
        cells = [r[i] for r in self.rows if r[i] is not None]
        return bool(cells) and all(isinstance(v, (int, float)) for v in cells)

    def __str__(self) -> str:
        """The table as plain text: its title, aligned columns (numbers to the right), its note."""
        cells = [list(self.headers), *([fmt(v) for v in r] for r in self.rows)]
        widths = [max(len(row[i]) for row in cells) for i in range(len(self.columns))]
        right = [self.numeric(i) for i in range(len(self.columns))]

        def line(row: list[str]) -> str:
            return "  ".join(
                c.rjust(w) if r else c.ljust(w) for c, w, r in zip(row, widths, right, strict=True)
            ).rstrip()

        rule = "  ".join("─" * w for w in widths)
        out = [self.title, line(cells[0]), rule, *(line(r) for r in cells[1:])]
        return "\n".join(out + ([self.note] if self.note else []))

    def to_html(self, heading: str | None = None, intro: str = "") -> str:
        """The table as HTML under an ``h2`` of ``heading`` (default its title), after the HTML
        paragraph ``intro``, with its note below it: the markup of every report."""
        head = "".join(f"<th>{html.escape(h)}</th>" for h in self.headers)
        body = "".join("<tr>" + "".join(_html_cell(v) for v in r) + "</tr>" for r in self.rows)
        note = f"<p>{html.escape(sentence(self.note))}</p>" if self.note else ""
        title = html.escape(self.title if heading is None else heading)
        return f"<h2>{title}</h2>{intro}<table><tr>{head}</tr>{body}</table>{note}"

    def _repr_html_(self) -> str:
        """Jupyter's view of the table (:meth:`to_html`)."""
        return self.to_html()
