"""The plots of a launch's frame rows, shared by the campaign and the replay reports.

:func:`launch_figures` draws α and γ frame by frame in each launch beside a reference column,
and the distributions of each solver's error per frame; :func:`side_by_side_hist` draws such
distributions on common bins with each series' bar beside the other's in every bin, so two that
nearly agree (the paper's and the exact solver) stay apart rather than one hiding the other.
Angles in arcsec; rows as :func:`avubench.bench.studies.launch.run_frame` makes them (or a
replayed folder's rows).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from avubench.bench.output.report import figure_uri, pyplot

__all__ = ["launch_figures", "side_by_side_hist"]


def launch_figures(
    rows: Sequence[dict[str, Any]], reference: str = "true", label: str = "truth"
) -> list[tuple[str, str]]:
    """The campaign's plots of ``rows`` as (title, PNG data URI) pairs: α and γ frame by frame in
    each launch beside the ``{reference}_{angle}_arcsec`` column (dashed, ``label``), and the
    distributions of ``{solver}_{angle}_error_arcsec`` (the estimate minus it). Arcsec."""
    plt = pyplot()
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
            ax.plot(t, [r[f"{reference}_{ang}_arcsec"] for r in mine], "k--", lw=0.7)
        ax.set_xlabel("frame of the launch (segments in order)")
        ax.set_ylabel(f"{sym}, arcsec")
        ax.set_title(f"{sym} solved frame by frame (dashed: {label})")
        ax.legend(fontsize=7, ncol=4)
        figs.append((f"{sym} over the launches", figure_uri(fig)))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    for ax, (ang, sym) in zip(axes, (("alpha", "α"), ("gamma", "γ")), strict=True):
        series = {name: [r[f"{name}_{ang}_error_arcsec"] for r in rows] for name in ("paper", "exact")}
        side_by_side_hist(ax, series)
        ax.set_xlabel(f"{sym} − {label}, arcsec")
        ax.set_ylabel("frames")
    figs.append((f"distributions of the estimate minus the {label}, per frame", figure_uri(fig)))
    return figs


def side_by_side_hist(
    ax: Any, series: Mapping[str, Sequence[float]], bins: int = 30, density: bool = False
) -> list[Any]:
    """Histograms of ``series`` (label → values, NaN left out) on ``ax`` on ``bins`` common bins,
    each bin's bars side by side in the series' order (matplotlib's grouped bars), with a legend
    naming each series and its count; ``density``: each normalised to unit area. Returns the bar
    containers, one per series."""
    data = [np.asarray(v, dtype=float) for v in series.values()]
    data = [v[np.isfinite(v)] for v in data]
    everything = np.concatenate(data) if data else np.array([])
    if not everything.size:
        return []
    edges = np.histogram_bin_edges(everything, bins=bins)
    labels = [f"{name} ({len(v)})" for name, v in zip(series, data, strict=True)]
    _, _, bars = ax.hist(data, bins=edges, density=density, label=labels, histtype="bar", rwidth=0.9)
    if not density:
        from matplotlib.ticker import MaxNLocator

        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # counts
    ax.legend(fontsize=8)
    return list(bars)
