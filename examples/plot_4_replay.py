"""
Replay a stand's folder
=======================

``replay`` takes a stand's launch folder (``launch.csv`` with the angle-sensor readings and a frame
or a reported spot per row, and ``bench.toml``, what the stand knows; docs/REPLAY.md) through the
campaign's pipeline: the same statistics, the rows it left out with their reason, each frame's
residual, and the ``[acceptance]`` verdict.

Here the folder comes from a simulated campaign: with ``frames_dir=`` a campaign writes its DN
frames, ``launch.csv`` and ``bench.toml`` (the actual mounting set to nominal: the stand does not
know it), which is a launch folder as a stand would write it (``avubench campaign --save-frames``).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import avubench as ab
from avubench.bench.output.machine import machine_description

print(machine_description())
bench = ab.load_bench(
    set={
        "camera.width_px": 128,
        "camera.height_px": 128,
        "render.spp": 1369,
        "campaign.segments": 2,
        "campaign.frames_per_segment": 3,
    }
)
folder = Path(tempfile.mkdtemp(prefix="avubench-example-")) / "stand"
camp = ab.campaign(bench, launches=2, frames_dir=folder)
print(sorted(p.name for p in folder.iterdir())[:6], "…")

# %%
# Replay it, accepting against the mounting the campaign simulated (α 60″, γ −40″): the stand's
# reference values and how many good frames a launch needs are the ``[acceptance]`` section's.
stand = ab.load_bench(
    folder / "bench.toml",
    set={
        "acceptance.reference_alpha_arcsec": 60.0,
        "acceptance.reference_gamma_arcsec": -40.0,
        "acceptance.min_good_frames": 3,
    },
)
rep = ab.replay(folder, stand)
for table in rep.tables():
    print(table)
    print()

# %%
# The replay finds the launches' means the campaign had: the same frames, the same pipeline.
for sim, real in zip(camp.statistics.means, rep.statistics.means, strict=True):
    print(
        f"launch {real.launch}: α {sim.alpha_arcsec:.6f}″ simulated, {real.alpha_arcsec:.6f}″ replayed; "
        f"γ {sim.gamma_arcsec:.6f}″, {real.gamma_arcsec:.6f}″"
    )

# %%
# Each frame's spot, and its residual from its launch's mean spot (magnified).
rows = rep.rows
fig, ax = plt.subplots(figsize=(5, 4.5), layout="constrained")
ax.scatter([r["x_px"] for r in rows], [r["y_px"] for r in rows], c=[r["launch"] for r in rows], cmap="tab10")
ax.set(xlabel="x_px (column)", ylabel="y_px (row)", title="spots of the replayed frames, by launch")
ax.invert_yaxis()
plt.show()
