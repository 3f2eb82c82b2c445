"""Readable terminal tables for the CLI (rich), with one number format for all of them.

:func:`print_table` prints a :class:`avubench.bench.output.table.Table`, the same object the
HTML report renders; :func:`print_rows` and :func:`print_kv` are its short forms.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from rich.console import Console
from rich.table import Table as RichTable

from avubench.bench.output.table import Table, fmt

__all__ = ["fmt", "print_kv", "print_rows", "print_table"]

_console = Console(highlight=False, soft_wrap=False)
if not _console.is_terminal:  # pipes and files: never wrap a table at 80 columns
    _console = Console(highlight=False, soft_wrap=False, width=200)


def print_table(table: Table) -> None:
    """Print a titled table; numeric columns (empty cells aside) are right-aligned."""
    _console.print(f"[bold]{table.title}[/bold]")
    out = RichTable(show_edge=False, pad_edge=False)
    for i, h in enumerate(table.headers):
        out.add_column(h, justify="right" if table.numeric(i) else "left")
    for r in table.rows:
        out.add_row(*(fmt(v) for v in r))
    _console.print(out)
    if table.note:
        _console.print(table.note)
    _console.print()


def print_rows(title: str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Print a titled table of ``header`` and ``rows`` (:func:`print_table`)."""
    print_table(Table.of(title, header, list(rows)))


def print_kv(title: str, values: Mapping[str, Any]) -> None:
    """Print a titled two-column table of key → value."""
    _console.print(f"[bold]{title}[/bold]")
    table = RichTable(show_header=False, show_edge=False, pad_edge=False)
    table.add_column("key")
    table.add_column("value", justify="right")
    for k, v in values.items():
        table.add_row(k, fmt(v))
    _console.print(table)
    _console.print()
