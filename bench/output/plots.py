"""Plots as PNG bytes, by the file name a result saves them under: the centroid evaluation's
S-curve and RMS over the Cramér–Rao bound, and a scorecard's S-curve and error against signal."""

from __future__ import annotations

from typing import Any

import numpy as np

from avubench.bench.output.text import PLAIN_TEXT_RC

__all__ = ["VIEWS", "binned", "plot_evaluation", "plot_score", "png", "score_bins"]

#: (file name, PNG bytes) of a plot.
Plot = tuple[str, bytes]


def plot_evaluation(rows: list[dict[str, Any]]) -> list[Plot]:
    """Two PNG plots: the noise-free S-curve per method and σ, and RMS/CRB against signal."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update(PLAIN_TEXT_RC)  # labels from outside input: no mathtext
    import matplotlib.pyplot as plt

    methods = list(dict.fromkeys(r["method"] for r in rows))
    sigmas = sorted({r["sigma_px"] for r in rows})
    signals = sorted({r["signal_e"] for r in rows})
    paths = []
    fig, axes = plt.subplots(1, len(sigmas), figsize=(4.2 * len(sigmas), 3.6), squeeze=False)
    for ax, s in zip(axes[0], sigmas, strict=True):
        for m in methods:
            mine = [
                r for r in rows if r["method"] == m and r["sigma_px"] == s and r["signal_e"] == signals[-1]
            ]
            pts = sorted((r["phase_px"], r["noise_free_bias_px"]) for r in mine)
            ax.plot(*zip(*pts, strict=True), marker="o", ms=3, label=m)
        ax.set_title(f"noise-free bias, σ = {s:g} px")
        ax.set_xlabel("sub-pixel phase, px")
        ax.set_ylabel("bias, px")
        ax.axhline(0.0, color="grey", lw=0.5)
    axes[0][0].legend(fontsize=8)
    paths.append(png(fig, "centroid_s_curve.png"))
    fig, axes = plt.subplots(1, len(sigmas), figsize=(4.2 * len(sigmas), 3.6), squeeze=False)
    for ax, s in zip(axes[0], sigmas, strict=True):
        for m in methods:
            pts = [(N, np.mean([r["rms_over_crb"] for r in rows if r["method"] == m and r["sigma_px"] == s
                                and r["signal_e"] == N])) for N in signals]  # fmt: skip
            ax.plot(*zip(*pts, strict=True), marker="o", ms=3, label=m)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set_title(f"RMS / Cramér–Rao bound, σ = {s:g} px")
        ax.set_xlabel("signal, e⁻")
    axes[0][0].legend(fontsize=8)
    paths.append(png(fig, "centroid_rms_over_crb.png"))
    return paths


def score_bins(frames: int, most: int = 10) -> int:
    """How many bins a scorecard's plots take for ``frames`` frames: about five frames a bin,
    between 1 and ``most``."""
    return max(1, min(most, frames // 5))


def binned(x: np.ndarray, y: np.ndarray, edges: np.ndarray) -> list[tuple[float, float, float, int]]:
    """Per bin of ``x`` between ``edges`` that holds values: its centre, the mean of ``y`` there, the
    mean's standard error (``s/√n``; NaN for one value) and the count. ``y``'s unit."""
    k = np.clip(np.digitize(x, edges) - 1, 0, len(edges) - 2)
    out = []
    for b in range(len(edges) - 1):
        v = y[k == b]
        if v.size:
            sem = float(np.std(v, ddof=1) / np.sqrt(v.size)) if v.size > 1 else float("nan")
            out.append((0.5 * float(edges[b] + edges[b + 1]), float(v.mean()), sem, int(v.size)))
    return out


def _counted(ax: Any, pts: list[tuple[float, float, float, int]], label: str, **style: Any) -> None:
    """Binned points with their error bars, each bin's count written above it."""
    if not pts:
        return
    c, m, e, n = (np.array(v) for v in zip(*pts, strict=True))
    ax.errorbar(c, m, yerr=np.nan_to_num(e), marker="o", ms=3, capsize=2, label=label, **style)
    for ci, mi, ni in zip(c, m, n, strict=True):
        ax.annotate(str(ni), (ci, mi), textcoords="offset points", xytext=(0, 5), fontsize=6, ha="center")


def _plain_log(ax: Any) -> None:
    """Log axes whose tick labels are plain numbers (mathtext is off: :data:`PLAIN_TEXT_RC`)."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())


#: The two truths a scorecard's plots show, by their columns' prefix.
VIEWS = (("light_", "against the light's centre"), ("", "against the chief ray"))


def plot_score(rows: list[dict[str, Any]]) -> list[Plot]:
    """A scorecard's two PNG plots from its per-frame rows (``score_frames.csv``'s columns), each
    against the light's centre (the algorithm's own error) and, beside it, against the chief ray
    (with the optics' shift): the S-curve, each method's mean error in x and in y in bins of the
    truth's sub-pixel phase in that axis, with its standard error and each bin's count; and the RMS
    radial error in bins of the spot's signal (e⁻, log bins), with the RMS's sampling error
    (``rms/√(4n)``: 2n degrees of freedom), the counts, and the Cramér–Rao bound of the frames'
    light over the same bins. The bins adapt to the frames (:func:`score_bins`). px."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update(PLAIN_TEXT_RC)  # labels from outside input: no mathtext
    import matplotlib.pyplot as plt

    ok = [r for r in rows if not r["failed"]]
    methods = list(dict.fromkeys(r["method"] for r in rows))

    def col(mine: list[dict[str, Any]], key: str) -> np.ndarray:
        return np.array([r[key] for r in mine], dtype=np.float64)

    fig, axes = plt.subplots(2, 2, figsize=(9.6, 6.6), sharey="row")
    for row, (prefix, what) in zip(axes, VIEWS, strict=True):
        for ax, axis in zip(row, "xy", strict=True):
            for m in methods:
                mine = [r for r in ok if r["method"] == m]
                edges = np.linspace(-0.5, 0.5, score_bins(len(mine)) + 1)
                pts = binned(
                    col(mine, f"{prefix}phase_{axis}_px"), col(mine, f"{prefix}error_{axis}_px"), edges
                )
                _counted(ax, pts, m)
            ax.axhline(0.0, color="grey", lw=0.5)
            ax.set_xlim(-0.5, 0.5)
            ax.set_xlabel(f"sub-pixel phase in {axis}, px")
            ax.set_title(f"error in {axis} {what}", fontsize=9)
        row[0].set_ylabel("mean error, px")
    axes[0][0].legend(fontsize=7)
    paths = [png(fig, "score_s_curve.png")]

    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.8), sharey=True)
    for ax, (prefix, what) in zip(axes, VIEWS, strict=True):
        for m in methods:
            mine = [r for r in ok if r["method"] == m and r["signal_e"] > 0]
            if not mine:
                continue
            sig = np.log10(col(mine, "signal_e"))
            edges = np.linspace(sig.min(), sig.max() + 1e-9, score_bins(len(mine)) + 1)
            se = col(mine, f"{prefix}error_x_px") ** 2 + col(mine, f"{prefix}error_y_px") ** 2
            pts = [
                (10**c, np.sqrt(ms), np.sqrt(ms) / np.sqrt(4 * n), n)
                for c, ms, _, n in binned(sig, se, edges)
            ]
            _counted(ax, pts, m)
        frames = list({r["stem"]: r for r in ok if r["signal_e"] > 0}.values())
        if frames:
            sig = np.log10(col(frames, "signal_e"))
            edges = np.linspace(sig.min(), sig.max() + 1e-9, score_bins(len(frames)) + 1)
            bound = col(frames, "crb_x_px") ** 2 + col(frames, "crb_y_px") ** 2
            pts = [(10**c, np.sqrt(ms)) for c, ms, _, _ in binned(sig, bound, edges)]
            ax.plot(*zip(*pts, strict=True), "k--", marker="_", lw=0.9, label="Cramér–Rao bound")
        _plain_log(ax)
        ax.set_xlabel("signal of the spot, e⁻")
        ax.set_title(f"RMS radial error {what}", fontsize=9)
    axes[0].set_ylabel("RMS radial error, px")
    axes[0].legend(fontsize=7)
    paths.append(png(fig, "score_error_vs_signal.png"))
    return paths


def png(fig: Any, name: str) -> Plot:
    """A matplotlib figure as ``(name, PNG bytes)`` at 110 dpi, the figure closed."""
    from avubench.bench.output.report import figure_png

    return name, figure_png(fig, dpi=110)
