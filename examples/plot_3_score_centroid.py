"""
Score your own centroid algorithm
=================================

Render a small synthetic dataset (every frame's files, a manifest with its truth), then score a
centroid algorithm of your own on it beside the pipeline's maximum-likelihood centroid: bias (with
its interval) and RMS against the centre of each frame's light, the Cramér–Rao bound of each
frame's light, what the error costs in α, γ against the chief ray, and the two compared frame by
frame.

An algorithm is any callable ``fn(frame, hint) -> (x_px, y_px)``: ``frame`` is the whole frame in
DN (``img[row, col]``, float64), ``hint`` the candidate the pipeline detected, in METHOD.md §7's
pixel convention (integer at pixel centres). Results computed elsewhere score the same way, as a
mapping ``stem → (x_px, y_px)`` or a CSV file.

The dataset renders its frames in Dask worker processes, which import the running script again:
run as a script rather than in a notebook, keep such a call under ``if __name__ == "__main__":``.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import avubench as ab
from avubench.bench.output.machine import machine_description

print(machine_description())
# Vignetting off here, so that the two truths (the light's centre, the chief ray) agree: the clipped
# beam's centroid would leave the chief ray by up to 0.07 px across the field (docs/RENDER.md), the
# same for every algorithm; the scorecard keeps the two apart anyway (docs/PIPELINE.md).
bench = ab.load_bench(
    set={"camera.width_px": 128, "camera.height_px": 128, "render.spp": 1369, "effects.vignetting": False}
)
folder = Path(tempfile.mkdtemp(prefix="avubench-example-")) / "set"
summary = ab.dataset(bench, folder, frames=12, workers=1)
print(f"{summary.frames} frames in {Path(summary.out_dir).name}/")


# %%
# The algorithm: a centre of mass in a 13 × 13 window about the hint, over the frame's median.
def windowed_com(frame: np.ndarray, hint: tuple[float, float], half: int = 6) -> tuple[float, float]:
    x0, y0 = round(hint[0]) - half, round(hint[1]) - half
    w = np.clip(frame[y0 : y0 + 2 * half + 1, x0 : x0 + 2 * half + 1] - np.median(frame), 0.0, None)
    rows, cols = np.mgrid[0 : w.shape[0], 0 : w.shape[1]]
    return x0 + (w * cols).sum() / w.sum(), y0 + (w * rows).sum() / w.sum()


# %%
# Score it and the pipeline's own ``mle`` side by side: the tables, and their paired comparison.
ds = ab.open_dataset(folder)
card = ab.score(ds, [windowed_com, "mle"])
for table in card.tables():
    print(table)
    print()

# %%
# The error of each frame against its light's centre, x and y, for both.
fig, ax = plt.subplots(figsize=(5, 4.5), layout="constrained")
for name, marker in (("windowed_com", "o"), ("mle", "s")):
    rows = [r for r in card.rows if not r["failed"] and r["method"] == name]
    ax.plot([r["light_error_x_px"] for r in rows], [r["light_error_y_px"] for r in rows], marker, label=name)
ax.axhline(0, color="k", lw=0.5)
ax.axvline(0, color="k", lw=0.5)
ax.set(xlabel="error in x_px, px", ylabel="error in y_px, px", title="centroid minus the light's centre")
ax.set_aspect("equal", "datalim")
ax.legend()
plt.show()
