"""The printable acceptance protocol of a replay: ``protocol.html`` (print CSS) and ``protocol.pdf``.

One A4 document: the instrument (serial number, operator, date, what the stand knows), the
inputs' SHA-256, the verdict, the stability table beside the seed's, the launch means against
the tolerances, the rows left out, and the plots. The PDF is printed from the HTML by headless
Chromium where one is installed (:func:`print_pdf`); without one, only the HTML is written.
Angles in arcsec, or у.е. where the tables say so.
"""

from __future__ import annotations

import html
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

from avubench.bench.output.files import atomic_path
from avubench.bench.output.report import html_page, html_table, img_html, verdict_html

if TYPE_CHECKING:
    from avubench.bench.studies.replay import ReplayResult

__all__ = ["chromium", "print_pdf", "write_protocol"]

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
    """Print the HTML file ``page`` to ``pdf`` with headless Chromium; whether a PDF was written."""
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
        ok = tmp.is_file() and tmp.read_bytes()[:5] == b"%PDF-"
        if not ok:
            tmp.write_bytes(b"")  # atomic_path moves what is there: an empty file, removed below
    if not ok:
        Path(pdf).unlink(missing_ok=True)
    return ok


def write_protocol(path: str | Path, result: ReplayResult, figures: Sequence[tuple[str, str]]) -> bool:
    """Write the protocol of ``result`` to ``path`` (HTML) with ``figures`` ((title, data URI)
    pairs), and beside it ``protocol.pdf`` where Chromium is present; whether the PDF was written."""
    acc = result.bench.acceptance
    date = acc.test_date or datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    serial = acc.serial_number or "(no serial number given)"
    parts = [
        f"<h1>Calibration protocol: ПО АВУ {html.escape(serial)}</h1>",
        f"<p>Autocollimation calibration of the mounting α, γ (avubench replay). Date: {html.escape(date)}. "
        f"Operator: {html.escape(acc.operator or '—')}. Machine: {html.escape(result.machine)}.</p>",
        verdict_html(result.verdict),
        html_table(result.acceptance_table(), "Acceptance criteria (exact solver)"),
        html_table(result.instrument_table(), "Instrument (what the stand knows)"),
        html_table(result.inputs_table(), "Inputs"),
        html_table(result.statistics.table(), "Stability, у.е."),
        html_table(result.means_table(), "Launch means against the tolerances"),
    ]
    if result.bad_rows:
        parts.append(html_table(result.bad_rows_table()))
    parts += [img_html(title, uri) for title, uri in figures]
    parts.append("<p>Signature: ______________________</p>")
    page = html_page(f"protocol {serial}", parts, path, _PRINT)
    if print_pdf(page, page.with_suffix(".pdf")):
        return True
    page.with_suffix(".pdf").unlink(missing_ok=True)  # an earlier replay's PDF would not match
    return False
