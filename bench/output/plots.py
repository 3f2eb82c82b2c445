"""Plots as PNG files: the centroid evaluation's S-curve and RMS over the Cramér–Rao bound."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.output.files import atomic_path

__all__ = ["plot_evaluation", "save_png"]


def plot_evaluation(rows: list[dict[str, Any]], out_dir: str | Path) -> list[Path]:
    """Two PNG plots: the noise-free S-curve per method and σ, and RMS/CRB against signal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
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
    paths.append(save_png(fig, out / "centroid_s_curve.png"))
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
    paths.append(save_png(fig, out / "centroid_rms_over_crb.png"))
    return paths


def save_png(fig: Any, path: Path) -> Path:
    """Write a matplotlib figure as PNG, atomically, and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
