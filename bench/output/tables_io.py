"""Tables to files: a list of flat records as CSV text, or written atomically.

Text cells that a spreadsheet would run as a formula are written prefixed
(:func:`avubench.bench.output.text.spreadsheet_cell`): every CSV the program writes goes through
:func:`csv_text`, so that is the one place it is done.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

from avubench.bench.output.files import write_text
from avubench.bench.output.text import spreadsheet_cell

__all__ = ["csv_text", "write_rows_csv"]


def csv_text(rows: list[dict[str, Any]], columns: tuple[str, ...] | None = None) -> str:
    """``rows`` as CSV text (a header line, then one line per row, ``\\r\\n`` line ends), in
    ``columns`` if given, else every row's keys in the order they first appear (a row without a
    column leaves its cell empty); text cells made safe for spreadsheets."""
    cols = list(columns) if columns is not None else list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=cols, restval="")
    w.writeheader()
    w.writerows({k: spreadsheet_cell(v) for k, v in r.items()} for r in rows)
    return buf.getvalue()


def write_rows_csv(
    rows: list[dict[str, Any]], path: str | Path, columns: tuple[str, ...] | None = None
) -> None:
    """:func:`csv_text` of ``rows`` written atomically to ``path``."""
    write_text(path, csv_text(rows, columns))
