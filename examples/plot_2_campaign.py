"""
A campaign beside the paper's table
===================================

Simulate launches of the paper's protocol (METHOD.md §8): every frame rendered at the platform's
true angles, read by the detector and measured, α, γ solved from the angle-sensor readings and the
mirror's passport by both solvers. The result gives σ within a launch, σ from launch to launch and
the bias, beside the paper's figures for its two instruments (in у.е.; here 1 у.е. = 1″).

A real campaign is 10 launches of 3 × 25 frames; this one is 3 launches of 2 × 4 frames on a
small CCD, so its σ are rough: the point is the calls and what they return.
"""

import matplotlib.pyplot as plt
import numpy as np

import avubench as ab
from avubench.bench.output.machine import machine_description

print(machine_description())
bench = ab.load_bench(
    set={
        "camera.width_px": 128,
        "camera.height_px": 128,
        "render.spp": 1369,
        "campaign.segments": 2,
        "campaign.frames_per_segment": 4,
    }
)
camp = ab.campaign(bench, launches=3)

# %%
# The tables: the campaign's statistics per solver and angle, the paper's rows below them.
for table in camp.tables():
    print(table)
    print()

# %%
# Every frame's α, γ by the exact solver against the launch's truth; a launch's frames share its
# re-stabilisation and thermal change, so they scatter about their own mean.
rows = camp.rows
fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="constrained")
for ax, angle in zip(axes, ("alpha", "gamma"), strict=True):
    for launch in sorted({r["launch"] for r in rows}):
        mine = [r for r in rows if r["launch"] == launch]
        t = [i for i, r in enumerate(rows) if r["launch"] == launch]
        ax.plot(t, [r[f"exact_{angle}_arcsec"] for r in mine], "o", label=f"launch {launch}")
        ax.plot(t, [r[f"true_{angle}_arcsec"] for r in mine], "k-", lw=1)
    ax.set_ylabel(f"{'α' if angle == 'alpha' else 'γ'}, arcsec")
axes[0].legend(fontsize="small", ncol=3)
axes[1].set_xlabel("frame (launch after launch); black: the truth")
plt.show()

# %%
# The statistics are also plain numbers, e.g. the exact solver's α:
s = camp.statistics["exact"]["alpha"]
spread = np.std([r["exact_alpha_error_arcsec"] for r in rows])
print(f"exact α: σ within {s.within_arcsec:.3f}″, launch to launch {s.between_arcsec:.3f}″,")
print(f"bias {s.bias_arcsec:+.3f}″; all frames' spread about the truth {spread:.3f}″")
