"""
Self-calibration: β_f from a designed set of attitudes
======================================================

At one attitude the spot gives two numbers, and the mounting's roll β_f about the line of sight is
not seen. ``selfcal`` points the platform at a raster of attitudes about the design one, so that
the spot lands off the centre of the field, renders and measures every frame, and fits α, γ, β_f
to all the spots at once (docs/SELFCAL.md). The plan alone, the Fisher information at the nominal
values, says beforehand what σ to expect.

The default raster is 3 × 3 attitudes ±3000″ on φ and ψ, 25 frames each, on the full CCD; this one
is ±2400″ on a 512 × 512 CCD, 3 frames each, so σ(β_f) is larger than the default's 3.9″.
The mounting's true β_f is set to 40″.
"""

import matplotlib.pyplot as plt

import avubench as ab
from avubench.bench.output.machine import machine_description

print(machine_description())
bench = ab.load_bench(
    set={
        "camera.width_px": 512,
        "camera.height_px": 512,
        "render.spp": 1369,
        "selfcal.raster_step_arcsec": 2400.0,
        "selfcal.frames_per_attitude": 3,
        "mounting.beta_f_arcsec": 40.0,
    }
)
sc = ab.selfcal(bench)
for table in sc.tables():
    print(table)
    print()

# %%
# The spots of every attitude on the CCD, and each frame's residual from the fitted model
# (magnified 200×).
rows = sc.rows
fig, ax = plt.subplots(figsize=(5, 5), layout="constrained")
ax.plot([r["x_px"] for r in rows], [r["y_px"] for r in rows], "o", ms=4)
ax.quiver(
    [r["x_px"] for r in rows],
    [r["y_px"] for r in rows],
    [200 * r["residual_x_px"] for r in rows],
    [-200 * r["residual_y_px"] for r in rows],
    angles="xy",
    scale_units="xy",
    scale=1,
    width=0.004,
)
ax.set(
    xlim=(0, 512),
    ylim=(512, 0),
    xlabel="x_px (column)",
    ylabel="y_px (row)",
    title="spots at the raster's attitudes; residuals × 200",
)
ax.set_aspect("equal")
plt.show()
