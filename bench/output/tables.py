"""Readable terminal tables for the CLI (rich), with one number format for all of them.

Every text that reaches the terminal through them (titles, headers, cells, notes) passes
:func:`avubench.bench.output.text.terminal_text`: control characters escaped, no rich markup.

:func:`print_table` prints a :class:`avubench.bench.output.table.Table`, the same object the
HTML report renders; :func:`print_rows` and :func:`print_kv` are its short forms.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from rich.console import Console
from rich.table import Table as RichTable

from avubench.bench.output.table import Table
from avubench.bench.output.text import terminal_text

__all__ = ["fmt", "print_kv", "print_rows", "print_table"]

_console = Console(highlight=False, soft_wrap=False)
if not _console.is_terminal:  # pipes and files: never wrap a table at 80 columns
    _console = Console(highlight=False, soft_wrap=False, width=200)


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
    return terminal_text(str(value))


def print_table(table: Table) -> None:
    """Print a titled table; numeric columns (empty cells aside) are right-aligned."""
    _console.print(f"[bold]{terminal_text(table.title)}[/bold]")
    out = RichTable(show_edge=False, pad_edge=False)
    for i, h in enumerate(table.headers):
        cells = [r[i] for r in table.rows if r[i] is not None]
        numeric = bool(cells) and all(isinstance(v, (int, float)) for v in cells)
        out.add_column(terminal_text(h), justify="right" if numeric else "left")
    for r in table.rows:
        out.add_row(*(fmt(v) for v in r))
    _console.print(out)
    if table.note:
        _console.print(terminal_text(table.note))
    _console.print()


def print_rows(title: str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Print a titled table of ``header`` and ``rows`` (:func:`print_table`)."""
    print_table(Table.of(title, header, list(rows)))


def print_kv(title: str, values: Mapping[str, Any]) -> None:
    """Print a titled two-column table of key → value."""
    _console.print(f"[bold]{terminal_text(title)}[/bold]")
    table = RichTable(show_header=False, show_edge=False, pad_edge=False)
    table.add_column("key")
    table.add_column("value", justify="right")
    for k, v in values.items():
        table.add_row(terminal_text(k), fmt(v))
    _console.print(table)
    _console.print()
