"""Tables to files: a list of flat records as CSV text, or written atomically."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

from avubench.bench.output.files import write_text

__all__ = ["csv_text", "write_rows_csv"]


def csv_text(rows: list[dict[str, Any]], columns: tuple[str, ...] | None = None) -> str:
    """``rows`` as CSV text (a header line, then one line per row, ``\\r\\n`` line ends), in the
    columns of the first row unless ``columns`` are given."""
    cols = list(columns) if columns is not None else (list(rows[0]) if rows else [])
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=cols)
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write_rows_csv(
    rows: list[dict[str, Any]], path: str | Path, columns: tuple[str, ...] | None = None
) -> None:
    """:func:`csv_text` of ``rows`` written atomically to ``path``."""
    write_text(path, csv_text(rows, columns))
