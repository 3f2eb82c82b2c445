"""Plots as PNG bytes, by the file name a result saves them under: the centroid evaluation's
S-curve and RMS over the Cramér–Rao bound, and a scorecard's S-curve and error against signal."""

from __future__ import annotations

from typing import Any

import numpy as np

from avubench.bench.output.text import PLAIN_TEXT_RC

__all__ = ["plot_evaluation", "plot_score", "png"]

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


def plot_score(rows: list[dict[str, Any]], bins: int = 10) -> list[Plot]:
    """A scorecard's two PNG plots from its per-frame rows (``score_frames.csv``'s columns): each
    method's mean error in x and in y against the spot's sub-pixel phase in that axis (the S-curve,
    ``bins`` bins over −½ … ½ px), and its radial error per frame against the spot's signal, with
    the Cramér–Rao bound of those frames."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update(PLAIN_TEXT_RC)  # labels from outside input: no mathtext
    import matplotlib.pyplot as plt

    ok = [r for r in rows if not r["failed"]]
    methods = list(dict.fromkeys(r["method"] for r in rows))
    edges = np.linspace(-0.5, 0.5, bins + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.6), sharey=True)
    for ax, axis in zip(axes, "xy", strict=True):
        for m in methods:
            ph = np.array([r[f"phase_{axis}_px"] for r in ok if r["method"] == m])
            err = np.array([r[f"error_{axis}_px"] for r in ok if r["method"] == m])
            k = np.clip(np.digitize(ph, edges) - 1, 0, bins - 1)
            mean = [err[k == b].mean() if np.any(k == b) else np.nan for b in range(bins)]
            ax.plot(mid, mean, marker="o", ms=3, label=m)
        ax.axhline(0.0, color="grey", lw=0.5)
        ax.set_xlabel(f"sub-pixel phase in {axis}, px")
        ax.set_title(f"bias in {axis} against phase")
    axes[0].set_ylabel("mean error, px")
    axes[0].legend(fontsize=8)
    paths = [png(fig, "score_s_curve.png")]
    fig, ax = plt.subplots(figsize=(9.6, 3.6))
    for m in methods:
        mine = [r for r in ok if r["method"] == m]
        ax.plot([r["signal_e"] for r in mine], [np.hypot(r["error_x_px"], r["error_y_px"]) for r in mine],
                ".", ms=4, alpha=0.7, label=m)  # fmt: skip
    frames = list({r["stem"]: r for r in rows}.values())
    pts = sorted((r["signal_e"], np.hypot(r["crb_x_px"], r["crb_y_px"])) for r in frames)
    if pts:
        ax.plot(*zip(*pts, strict=True), "k--", lw=0.9, label="Cramér–Rao bound")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("signal of the spot, e⁻")
    ax.set_ylabel("radial error, px")
    ax.set_title("error against signal, per frame")
    ax.legend(fontsize=8)
    paths.append(png(fig, "score_error_vs_signal.png"))
    return paths


def png(fig: Any, name: str) -> Plot:
    """A matplotlib figure as ``(name, PNG bytes)`` at 110 dpi, the figure closed."""
    from avubench.bench.output.report import figure_png

    return name, figure_png(fig, dpi=110)
