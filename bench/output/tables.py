"""Readable terminal tables for the CLI (rich), with one number format for all of them."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from rich.console import Console
from rich.table import Table

__all__ = ["fmt", "print_kv", "print_rows"]

_console = Console(highlight=False, soft_wrap=False)
if not _console.is_terminal:  # pipes and files: never wrap a table at 80 columns
    _console = Console(highlight=False, soft_wrap=False, width=200)


def fmt(value: Any) -> str:
    """A value as table text: floats to 6 decimals (arcsec, px, deg read alike), lists joined."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value != 0.0 and (abs(value) < 1e-3 or abs(value) >= 1e6):
            return f"{value:.3e}"
        return f"{value:.6f}"
    if isinstance(value, (list, tuple)):
        return ", ".join(fmt(v) for v in value)
    return str(value)


def print_rows(title: str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Print a titled table; numeric columns are right-aligned."""
    rows = [list(r) for r in rows]
    _console.print(f"[bold]{title}[/bold]")
    table = Table(show_edge=False, pad_edge=False)
    for i, h in enumerate(header):
        numeric = bool(rows) and all(isinstance(r[i], (int, float)) for r in rows)
        table.add_column(h, justify="right" if numeric else "left")
    for r in rows:
        table.add_row(*(fmt(v) for v in r))
    _console.print(table)
    _console.print()


def print_kv(title: str, values: Mapping[str, Any]) -> None:
    """Print a titled two-column table of key → value."""
    _console.print(f"[bold]{title}[/bold]")
    table = Table(show_header=False, show_edge=False, pad_edge=False)
    table.add_column("key")
    table.add_column("value", justify="right")
    for k, v in values.items():
        table.add_row(k, fmt(v))
    _console.print(table)
    _console.print()
