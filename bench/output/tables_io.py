"""Tables to files: a list of flat records as CSV, written atomically.

Text cells that a spreadsheet would run as a formula are written prefixed
(:func:`avubench.bench.output.text.spreadsheet_cell`): every CSV the program writes goes through
:func:`write_rows_csv`, so that is the one place it is done.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from avubench.bench.output.files import atomic_path
from avubench.bench.output.text import spreadsheet_cell

__all__ = ["write_rows_csv"]


def write_rows_csv(
    rows: list[dict[str, Any]], path: str | Path, columns: tuple[str, ...] | None = None
) -> None:
    """``rows`` as CSV, in ``columns`` if given, else every row's keys in the order they first appear
    (a row without a column leaves its cell empty)."""
    cols = list(columns) if columns is not None else list(dict.fromkeys(k for r in rows for k in r))
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=cols, restval="")
        w.writeheader()
        w.writerows({k: spreadsheet_cell(v) for k, v in r.items()} for r in rows)
