"""Render time and spot with the source's spectrum, against one line: the thin lens and the shipped
prescription, side by side in one run.

Run: ``.venv/bin/python benchmarks/spectrum_speed.py [--frames K]``

Each bench (the default, thin lens; ``star-camera-real-objective``, the double Gauss traced on both
passes) is rendered with ``source.spectrum = "mono"``, ``"table"`` (the shipped red LED) and a
Gaussian of 60 nm FWHM about 650 nm, over K seeds after a warm-up frame, alternating; printed: the
median seconds a frame, the centroid's mean over the seeds, its shift from the mono frames' and
the RMS radius of the light within 8 px of it (px).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.scenes.render import light_centre_px, render_frame

BENCHES = {"thin": None, "lens": "star-camera-real-objective"}
SPECTRA = {
    "mono": [],
    "red LED": ['source.spectrum="table"'],
    "gauss 60": ['source.spectrum="gaussian"', "source.fwhm_nm=60"],
}


def _radius_px(im: np.ndarray, c: tuple[float, float], within: float = 8.0) -> float:
    rows, cols = np.indices(im.shape)
    r2 = (cols - c[0]) ** 2 + (rows - c[1]) ** 2
    w = np.where(r2 <= within * within, im, 0.0)
    return float(np.sqrt(np.sum(w * r2) / w.sum()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=4, help="seeds per bench and spectrum (default 4)")
    args = ap.parse_args()
    cases = {
        (b, s): load_bench(path, over).render_inputs()
        for b, path in BENCHES.items()
        for s, over in SPECTRA.items()
    }
    for inst, settings in cases.values():
        render_frame(inst, settings)  # warm-up: the kernels compile
    times = {k: [] for k in cases}
    centres = {k: [] for k in cases}
    radii = {k: [] for k in cases}
    for seed in range(1, args.frames + 1):
        for k, (inst, settings) in cases.items():
            t0 = time.perf_counter()
            im = render_frame(inst, settings, seed=seed).irradiance.astype(np.float64)
            times[k].append(time.perf_counter() - t0)
            c = light_centre_px(im)
            centres[k].append(c)
            radii[k].append(_radius_px(im, c))
    print(f"machine: {machine_description()}")
    print(f"{'bench':5s} {'spectrum':9s} {'s/frame':>8s} {'centroid x':>11s} {'centroid y':>11s} "
          f"{'shift px':>9s} {'RMS r px':>9s}")  # fmt: skip
    for (b, s), c in centres.items():
        mean = np.mean(c, axis=0)
        shift = float(np.hypot(*(mean - np.mean(centres[(b, "mono")], axis=0))))
        print(f"{b:5s} {s:9s} {statistics.median(times[(b, s)]):8.3f} {mean[0]:11.4f} {mean[1]:11.4f} "
              f"{shift:9.4f} {np.mean(radii[(b, s)]):9.4f}")  # fmt: skip


if __name__ == "__main__":
    main()
