"""Printable pages: an A4 page of HTML fragments (print CSS) and its PDF by headless Chromium.

The replay's calibration protocol (``protocol.html``, ``protocol.pdf``;
:meth:`avubench.bench.studies.replay.ReplayResult.protocol_html`) is one. The print style
(:func:`printable_html`) sets A4 pages with a running header and footer on every page (CSS
``@page`` margin boxes, which Chromium prints from version 131: the page's ``running_head``, e.g.
the instrument's serial number, at the top, "page N of M" at the bottom), keeps tables, plots and
the signature block unbroken across pages, and breaks a table cell's text between words (only
a word wider than the page alone breaks inside; a SHA-256, in a ``hashes`` block, is set small
enough to fit). The PDF is printed from the HTML by headless Chromium where one is installed
(:func:`print_pdf`); without one, only the HTML is written.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

from avubench.bench.output.files import atomic_path
from avubench.bench.output.report import page_html
from avubench.bench.output.text import css_string

__all__ = ["chromium", "print_pdf", "printable_html"]

_PRINT = (
    "@media print{body{margin:0;max-width:none;font-size:10pt}h2{break-after:avoid}"
    "table,img,figure,.verdict,.signatures{break-inside:avoid}img{max-width:100%}table{font-size:8.5pt}}"
    "td,th{word-break:normal;overflow-wrap:break-word;hyphens:manual}td:not(.t){white-space:nowrap}"
    ".hashes td:last-child{font-family:monospace;font-size:7.5pt}"
    ".signatures td{height:2.2em;width:20%;vertical-align:bottom}.signatures th{text-align:left}"
)
#: The page box: A4, its margins holding the running header (top) and the page numbers (bottom).
_PAGE = (
    "@page{{size:A4;margin:18mm 15mm 16mm 15mm;"
    "@top-left{{content:{head};font-size:8pt;color:#444}}"
    "@bottom-left{{content:{foot};font-size:8pt;color:#444}}"
    '@bottom-right{{content:"page " counter(page) " of " counter(pages);font-size:8pt;color:#444}}}}'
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


def printable_html(title: str, parts: Sequence[str], running_head: str = "", running_foot: str = "") -> str:
    """A page of ``parts`` (HTML fragments) with the print style (module docstring): A4, tables and
    plots unbroken, ``running_head`` at the top of every printed page and ``running_foot`` beside
    its "page N of M" at the bottom (plain text, quoted for CSS here)."""
    page = _PAGE.format(head=css_string(running_head), foot=css_string(running_foot))
    return page_html(title, parts, page + _PRINT)
