"""Printable pages: an A4 page of HTML fragments (print CSS) and its PDF by headless Chromium.

The replay's acceptance protocol (``protocol.html``, ``protocol.pdf``;
:meth:`avubench.bench.studies.replay.ReplayResult.protocol_html`) is one: the instrument, the
inputs' SHA-256, the verdict, the stability table beside the paper's, the launch means against
the tolerances, the rows left out, and the plots. The PDF is printed from the HTML by headless
Chromium where one is installed (:func:`print_pdf`); without one, only the HTML is written.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

from avubench.bench.output.files import atomic_path
from avubench.bench.output.report import page_html

__all__ = ["chromium", "print_pdf", "printable_html"]

_PRINT = (
    "@page{size:A4;margin:15mm}"
    "@media print{body{margin:0;max-width:none;font-size:10pt}h2{break-after:avoid}"
    "table,img,.verdict{break-inside:avoid}img{max-width:100%}}"
    "td.t{word-break:break-all}"
)


def chromium() -> str | None:
    """The path of a Chromium executable, or ``None``."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def print_pdf(page: str | Path, pdf: str | Path, timeout_s: float = 120.0) -> bool:
    """Print the HTML file ``page`` to ``pdf`` with headless Chromium; whether a whole PDF was
    written (it starts with ``%PDF-`` and ends with ``%%EOF``; else none is left)."""
    exe = chromium()
    if exe is None:
        return False
    with tempfile.TemporaryDirectory(prefix="avubench-chromium-") as profile, atomic_path(pdf) as tmp:
        cmd = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--no-pdf-header-footer",
            f"--user-data-dir={profile}",
            f"--print-to-pdf={tmp}",
            Path(page).resolve().as_uri(),
        ]
        try:
            subprocess.run(cmd, capture_output=True, timeout=timeout_s, check=False)
        except (OSError, subprocess.TimeoutExpired):
            return False
        data = tmp.read_bytes() if tmp.is_file() else b""
        ok = data[:5] == b"%PDF-" and b"%%EOF" in data[-1024:]  # whole: a full disk cuts its end off
        if not ok:
            tmp.write_bytes(b"")  # atomic_path moves what is there: an empty file, removed below
    if not ok:
        Path(pdf).unlink(missing_ok=True)
    return ok


def printable_html(title: str, parts: Sequence[str]) -> str:
    """A page of ``parts`` (HTML fragments) with the print style: A4, tables and plots unbroken."""
    return page_html(title, parts, _PRINT)
