"""Tables to files: a list of flat records as CSV, written atomically."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from avubench.bench.output.files import atomic_path

__all__ = ["write_rows_csv"]


def write_rows_csv(
    rows: list[dict[str, Any]], path: str | Path, columns: tuple[str, ...] | None = None
) -> None:
    """``rows`` as CSV, in the columns of the first row unless ``columns`` are given."""
    cols = list(columns) if columns is not None else (list(rows[0]) if rows else [])
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
