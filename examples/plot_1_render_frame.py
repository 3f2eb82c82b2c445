"""
Render a frame and look at it
=============================

Render one autocollimation frame with Mitsuba 3, read it with the detector model, measure the
spot with the pipeline and solve α, γ from it: the four steps of every study, from Python.

The bench is the shipped default with a smaller CCD (128 × 128 pixels, the spot where the full
array would put it relative to the centre) and fewer samples per pixel, so that the example takes
seconds. Pixel coordinates follow METHOD.md §7: ``x_px`` is the column, ``y_px`` the row, integer
at pixel centres.
"""

import matplotlib.pyplot as plt
import numpy as np

import avubench as ab
from avubench.bench.output.machine import machine_description

print(machine_description())
bench = ab.load_bench(set={"camera.width_px": 128, "camera.height_px": 128, "render.spp": 1369})

# %%
# Render: the CCD's irradiance (W m⁻², ``img[row, col]``) and the frame's truth record.
frame = ab.render(bench, seed=5)
x0, y0 = frame.truth["spot_x_px"], frame.truth["spot_y_px"]
print(f"analytic spot: x = {x0:.4f} px, y = {y0:.4f} px")

# %%
# Detect: photo-electrons, noise, fixed patterns and the read-out; the frame in DN.
dn = ab.detect(bench, frame, seed=6).dn
print(f"DN frame {dn.shape}, {dn.dtype}, from {dn.min()} to {dn.max()} DN")

# %%
# Measure: background, the spot's choice, the Poisson maximum-likelihood centroid, then α, γ.
m = ab.measure(bench, dn)
print(f"centroid − analytic spot: Δx = {m.centroid.x - x0:+.4f} px, Δy = {m.centroid.y - y0:+.4f} px")
for name, s in m.solution.solutions.items():
    print(
        f"{name:5s} solver: α = {s.alpha_arcsec:.3f}″, γ = {s.gamma_arcsec:.3f}″ "
        f"(error {s.alpha_error_arcsec:+.3f}″, {s.gamma_error_arcsec:+.3f}″)"
    )

# %%
# The spot, ±5 px about the analytic position, as rendered and as the detector reads it; the
# cross is the analytic spot, the circle the measured centroid.
cx, cy, h = round(x0), round(y0), 5
window = np.s_[cy - h : cy + h + 1, cx - h : cx + h + 1]
extent = (cx - h - 0.5, cx + h + 0.5, cy + h + 0.5, cy - h - 0.5)
fig, axes = plt.subplots(1, 2, figsize=(8, 3.8), layout="constrained")
for ax, img, title, unit in (
    (axes[0], frame.irradiance[window], "rendered irradiance", "W m⁻²"),
    (axes[1], dn[window].astype(float), "detector frame", "DN"),
):
    shown = ax.imshow(img, extent=extent, cmap="magma")
    ax.plot(x0, y0, "c+", ms=12, label="analytic spot")
    ax.plot(m.centroid.x, m.centroid.y, "o", mfc="none", mec="lime", ms=10, label="centroid")
    ax.set(title=title, xlabel="x_px (column)", ylabel="y_px (row)")
    fig.colorbar(shown, ax=ax, label=unit)
axes[0].legend(loc="lower left", fontsize="small")
plt.show()
