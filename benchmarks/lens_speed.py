"""Render speed behind a real objective: an ROI frame with the shipped prescription against the thin
lens, at the same render noise, side by side in one run.

Run: ``.venv/bin/python benchmarks/lens_speed.py [--frames K] [--size N]``

The thin lens is the default bench (f = 50 mm, D = 25 mm) at its default sample count; the lens is
``star-camera-real-objective`` (the double Gauss; diffraction on, so its render draws the double
pass's far field, :mod:`avubench.scenes.double_pass`, about a thin lens's trace of the scene). Each is
rendered over K seeds (after a warm-up frame that compiles the kernels), alternating, on an N × N
CCD (the ROI is what is traced: N changes only the frame's arrays). The render noise is the RMS
spread of the spot's centroid over the seeds; the lens is then rendered at the sample count that
the 1/√spp law says brings its noise to the thin lens's; its noise is measured there (stratified
sampling converges faster, so it comes out lower), and the ratio of the two times is printed as
measured and scaled to equal noise by (σ/σ_thin)². The double pass's table is kept per bench
state: a last row renders the lens with it rebuilt before every frame (a new attitude each frame).

Target (issue 26): an ROI frame with the shipped prescription in at most 2 × the thin lens's time
at the same render noise.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.scenes.double_pass import double_pass_draws
from avubench.scenes.render import light_centre_px, render_frame, sampler_spp


def runs(bench, spp: int, seeds: range) -> tuple[list[float], np.ndarray, tuple[int, int]]:
    """Seconds per frame and centroids (px) of ``bench`` at ``spp`` over ``seeds``; the ROI's size."""
    inst, settings = bench.render_inputs()
    t, c = [], []
    for seed in seeds:
        t0 = time.perf_counter()
        f = render_frame(inst, settings, spp=spp, seed=seed)
        t.append(time.perf_counter() - t0)
        c.append(light_centre_px(f.irradiance))
    return t, np.asarray(c), (f.roi.width, f.roi.height)


def noise(c: np.ndarray) -> float:
    """RMS distance of the centroids from their mean, px."""
    return float(np.sqrt(((c - c.mean(axis=0)) ** 2).sum(axis=1).mean()))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=8, help="seeds per bench and sample count (default 8)")
    ap.add_argument("--size", type=int, default=1024, help="CCD of N × N pixels (default 1024)")
    args = ap.parse_args()
    sizes = [f"camera.width_px={args.size}", f"camera.height_px={args.size}"]
    thin, lens = load_bench(None, sizes), load_bench("star-camera-real-objective", sizes)
    spp = thin.render.spp
    print(f"machine: {machine_description()}")
    print(f"benches: default (thin lens) and star-camera-real-objective, {args.size}² CCD, ROI, spp {spp}")
    for b in (thin, lens):  # warm-up: compile the kernels of each
        render_frame(*b.render_inputs(), spp=spp, seed=10_000)
    seeds = range(1, args.frames + 1)

    def alternate(counts: dict[str, int]) -> dict[str, tuple[float, float, tuple[int, int]]]:
        """Each bench at its sample count, frame by frame in turn (a shared machine): median
        seconds, noise, ROI."""
        got: dict[str, tuple[list[float], list]] = {name: ([], []) for name in counts}
        roi = {}
        for seed in seeds:
            for name, n in counts.items():
                t, c, roi[name] = runs({"thin": thin, "lens": lens}[name], n, range(seed, seed + 1))
                got[name][0].extend(t)
                got[name][1].append(c[0])
        return {k: (float(np.median(t)), noise(np.asarray(c)), roi[k]) for k, (t, c) in got.items()}

    first = alternate({"thin": spp, "lens": spp})
    (s_thin, n_thin, _), (_, n_lens, _) = first["thin"], first["lens"]
    print(f"{'bench':>6} {'spp':>7} {'s/frame':>9} {'centroid noise px':>18} {'ROI px':>8}")
    for name, (s, n, roi) in first.items():
        print(f"{name:>6} {spp:>7} {s:>9.3f} {n:>18.5f} {f'{roi[0]}×{roi[1]}':>8}")
    # The lens at the sample count of the thin lens's noise (noise ∝ 1/√spp), measured there.
    k = lens.instrument().sensor.supersample ** 2
    target = sampler_spp(lens.render.sampler, int(spp * (n_lens / n_thin) ** 2) // k) * k
    s_eq, n_eq, roi = alternate({"thin": spp, "lens": target})["lens"]
    print(f"{'lens':>6} {target:>7} {s_eq:>9.3f} {n_eq:>18.5f} {f'{roi[0]}×{roi[1]}':>8}")
    ratio = s_eq / s_thin
    # Stratified samples converge faster than 1/√spp: the noise measured there is below the thin
    # lens's. Scaled back to the thin lens's noise by (σ/σ_thin)² (the 1/√spp law: an upper
    # estimate of the samples it needs, a lower one of the time where it converges faster).
    scaled = ratio * (n_eq / n_thin) ** 2
    print(f"lens / thin time: {ratio:.2f}× at {target} samples (noise {n_eq:.5f} against {n_thin:.5f} px); "
          f"scaled to equal noise by (σ/σ_thin)²: {scaled:.2f}× (target ≤ 2×: "
          f"{'met' if max(ratio, scaled) <= 2.0 else 'NOT met'})")  # fmt: skip
    cold = []
    for seed in seeds:  # the table rebuilt, as at a new attitude
        double_pass_draws.cache_clear()
        cold.extend(runs(lens, target, range(seed, seed + 1))[0])
    s_cold = float(np.median(cold))
    print(
        f"lens at {target} samples, its double pass's table rebuilt every frame: {s_cold:.3f} s/frame, "
        f"{s_cold / s_thin:.2f}× the thin lens's"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
