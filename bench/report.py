"""A self-contained HTML report of a campaign: tables, and plots embedded as PNG data.

Written with the campaign's CSV and JSON (``avubench campaign``): the statistics beside the
seed's table, α and γ over the frames of each launch, the distributions of their errors, and a
rendered spot. Everything is inside the one file (no external scripts, styles or images).
"""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path
from typing import Any

import numpy as np

from bench.files import atomic_path

__all__ = ["campaign_report"]

_STYLE = (
    "body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
    "td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eee}"
    "td:first-child,th:first-child{text-align:left}img{max-width:100%}"
)


def _png(fig: Any) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _table(header: list[str], rows: list[list[Any]]) -> str:
    def cell(v: Any) -> str:
        return f"{v:.3f}" if isinstance(v, float) else html.escape(str(v))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def campaign_report(
    path: str | Path, stats: dict[str, Any], rows: list[dict[str, Any]], spot_png: bytes | None = None
) -> Path:
    """Write the report to ``path``: ``stats`` from :func:`bench.launch.launch_statistics`, and its rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ue = stats["ue_arcsec"]
    table = []
    for name in ("paper", "exact"):
        for ang in ("alpha", "gamma"):
            st = stats[name][ang]
            table.append(
                [f"avubench, {name} solver: {ang}", st["within_ue"], st["between_ue"], st["bias_ue"]]
            )
    for inst, v in stats["seed_table_ue"].items():
        for ang in ("alpha", "gamma"):
            table.append([f"seed, instrument {inst}: {ang}", v[f"within_{ang}"], v[f"between_{ang}"], "—"])
    launches = sorted({r["launch"] for r in rows})
    figs = []
    for ang, sym in (("alpha", "α"), ("gamma", "γ")):
        fig, ax = plt.subplots(figsize=(9, 3.2))
        for k in launches:
            mine = [r for r in rows if r["launch"] == k]
            t = np.arange(len(mine))
            ax.plot(
                t, [r[f"exact_{ang}_arcsec"] for r in mine], ".-", ms=3, lw=0.7, label=f"launch {k}, exact"
            )
            ax.plot(t, [r[f"true_{ang}_arcsec"] for r in mine], "k--", lw=0.7)
        ax.set_xlabel("frame of the launch (segments in order)")
        ax.set_ylabel(f"{sym}, arcsec")
        ax.set_title(f"{sym} solved frame by frame (dashed: truth)")
        ax.legend(fontsize=7, ncol=4)
        figs.append((f"{sym} over the launches", _png(fig)))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    for ax, (ang, sym) in zip(axes, (("alpha", "α"), ("gamma", "γ")), strict=True):
        for name in ("paper", "exact"):
            e = np.array([r[f"{name}_{ang}_error_arcsec"] for r in rows], dtype=float)
            ax.hist(e[np.isfinite(e)], bins=30, alpha=0.6, label=name)
        ax.set_xlabel(f"{sym} error, arcsec")
        ax.legend(fontsize=8)
    figs.append(("error distributions, per frame", _png(fig)))
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>avubench campaign</title>",
        f"<style>{_STYLE}</style></head><body>",
        f"<h1>avubench campaign</h1><p>{stats['launches']} launches, {stats['frames']} frames; "
        f"1 у.е. = {ue:g}″; machine: {html.escape(str(stats.get('machine', '')))}</p>",
        "<h2>Stability, у.е.</h2>",
        _table(["", "σ within a launch", "σ launch to launch", "bias"], table),
    ]
    if spot_png is not None:
        uri = "data:image/png;base64," + base64.b64encode(spot_png).decode("ascii")
        parts.append(f"<h2>A rendered spot</h2><img alt='rendered spot' src='{uri}' width='256'>")
    for title, uri in figs:
        parts.append(f"<h2>{html.escape(title)}</h2><img alt='{html.escape(title)}' src='{uri}'>")
    parts.append("</body></html>")
    text = "\n".join(parts)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)
