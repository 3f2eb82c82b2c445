"""Self-contained HTML pages: tables, and plots embedded as PNG data.

Output knows tables (:class:`~avubench.bench.output.table.Table`), figures and plain rows, not the studies'
types: each study's result builds its own page from these pieces (``CampaignResult.report_html``,
``BudgetResult.report_parts``, …) and its ``save`` writes it. Here: a table as HTML
(:func:`html_table`, the markup of :meth:`Table.to_html`), a plot (:func:`img_html`,
:func:`figure_uri`), images side by side (:func:`previews_html`) and a whole page
(:func:`page_html`, :func:`html_page`). Everything is inside the one file (no external scripts,
styles or images). Angles in arcsec, or у.е. where the tables say so.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from avubench.bench.output.files import write_text
from avubench.bench.output.table import Table
from avubench.bench.output.text import PLAIN_TEXT_RC

__all__ = [
    "data_uri",
    "figure_png",
    "figure_uri",
    "html_page",
    "html_table",
    "img_html",
    "page_html",
    "previews_html",
    "pyplot",
]

_STYLE = (
    "body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
    "td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eee}"
    "td:first-child,th:first-child,td.t{text-align:left}img{max-width:100%}"
)


def data_uri(png: bytes) -> str:
    """PNG bytes as a data URI, for an image embedded in a self-contained page."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def figure_png(fig: Any, dpi: int = 100) -> bytes:
    """A matplotlib figure as PNG bytes (laid out tight), the figure closed."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def figure_uri(fig: Any) -> str:
    """A matplotlib figure as a PNG data URI (:func:`figure_png`, :func:`data_uri`)."""
    return data_uri(figure_png(fig))


def html_table(table: Table, heading: str | None = None, intro: str = "") -> str:
    """``table`` as HTML under an ``h2`` of ``heading`` (default its title), after the HTML
    paragraph ``intro``, with its note below it (:meth:`Table.to_html`)."""
    return table.to_html(heading, intro)


def img_html(title: str, uri: str) -> str:
    """A plot (PNG data URI) under an ``h2`` of ``title``."""
    t = html.escape(title)
    return f"<h2>{t}</h2><img alt='{t}' src='{uri}'>"


def previews_html(heading: str, previews: Sequence[tuple[str, bytes]], width_px: int = 360) -> str:
    """PNG images ((caption, PNG bytes) pairs, e.g. :func:`avubench.bench.output.preview.spot_previews`)
    side by side, ``width_px`` wide each, under an ``h2`` of ``heading``; nothing without images."""
    if not previews:
        return ""
    figures = []
    for caption, png in previews:
        t = html.escape(caption)
        figures.append(
            f"<figure style='display:inline-block;margin:0 1em 0 0'><img alt='{t}' src='{data_uri(png)}' "
            f"width='{width_px}'><figcaption>{t}</figcaption></figure>"
        )
    return f"<h2>{html.escape(heading)}</h2>" + "".join(figures)


def page_html(title: str, parts: Sequence[str], style: str = "") -> str:
    """One self-contained page of ``parts`` (HTML fragments), with ``style`` (CSS) after the house style."""
    return "\n".join(
        [
            f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
            f"<style>{_STYLE}{style}</style></head><body>",
            *parts,
            "</body></html>",
        ]
    )


def html_page(title: str, parts: list[str], path: str | Path, style: str = "") -> Path:
    """Write :func:`page_html` atomically to ``path``."""
    return write_text(path, page_html(title, parts, style))


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (no display)."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update(PLAIN_TEXT_RC)  # labels from outside input: no mathtext
    import matplotlib.pyplot as plt

    return plt
