"""Render speed: seconds per frame, ROI against full frame, at equal centroid accuracy.

Run: ``.venv/bin/python benchmarks/render.py [--frames K] [--size N] [--skip-full]``

1. For the default bench on an N × N CCD (default 256: a full 1024² frame at the default
   sample count takes about half an hour here), ROI frames at several sample counts: the
   seconds per frame (after one warm-up frame, which compiles the kernels) and the render
   noise of the spot's centre of mass, measured as the RMS spread over K seeds.
   The sample count is per CCD pixel: with diffraction on (the default) each is split into
   4 × 4 finer pixels, each of which gets a prime square of samples.
2. One full frame at the default sample count, which traces every pixel with the same
   samples per pixel, so its centroid is as accurate as the ROI frame's: the ratio of the two
   times is the ROI's speed-up at equal accuracy.

Target (issue "Render"): an ROI frame with render noise ≤ 0.002 px in ≤ 0.2 s on 2 cores.

3. ``--compare``: the default frame on the region-of-interest path (``render.trace = "roi"``: every ROI
   pixel, 8 bounces, the fine image convolved with the truncated Airy kernel) and on the
   footprint path, alternating frame by frame in one run, and their ratio (issue 12: ≤ 0.25×).
4. ``--clipped``: the default bench with the return sheared off a part of the pupil
   (``gimbal.offset_psi_arcsec``, default 1000″: 9 % of the pupil lost), its diffraction drawn
   from the full pupil's Airy pattern and from the lit pupil's own far field
   (``render.clipped_pupil_min_px``), alternating in one run: what the lit pupil costs.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.scenes.render import render_frame


def centroid(frame) -> np.ndarray:
    img = frame.irradiance[frame.roi.slices()].astype(np.float64)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    t = img.sum()
    return np.array([(img * cols).sum() / t + frame.roi.x0, (img * rows).sum() / t + frame.roi.y0])


def roi_runs(bench, spp: int, frames: int, **changes) -> tuple[float, float]:
    """(seconds per frame, RMS centroid spread in px) over ``frames`` seeds; ``changes``: render settings."""
    inst, settings = bench.render_inputs()
    settings = dataclasses.replace(settings, **changes)
    render_frame(inst, settings, spp=spp, seed=10_000)  # warm-up: compiles this sample count's kernels
    c, t = [], []
    for seed in range(frames):
        t0 = time.perf_counter()
        f = render_frame(inst, settings, spp=spp, seed=seed + 1)
        t.append(time.perf_counter() - t0)
        c.append(centroid(f))
    c = np.array(c)
    spread = float(np.sqrt(((c - c.mean(axis=0)) ** 2).sum(axis=1).mean()))
    return float(np.median(t)), spread


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=20, help="seeds per sample count (default 20)")
    ap.add_argument("--size", type=int, default=256, help="CCD of N × N pixels (default 256)")
    ap.add_argument("--skip-full", action="store_true", help="skip the (slow) full frame")
    ap.add_argument(
        "--compare", action="store_true", help="only the region-of-interest against the footprint path"
    )
    ap.add_argument(
        "--clipped", type=float, nargs="?", const=1000.0, metavar="ARCSEC",
        help="only the Airy against the lit pupil's draws, return sheared by ψ offset ARCSEC (default 1000)",
    )  # fmt: skip
    args = ap.parse_args()
    sizes = [f"camera.width_px={args.size}", f"camera.height_px={args.size}"]
    bench = load_bench(overrides=sizes)
    c, r = bench.camera, bench.render
    print(f"machine: {machine_description()}")
    print(f"bench: default, {c.width_px}×{c.height_px} CCD, sampler {r.sampler}, default spp {r.spp}")
    print()
    if args.compare:
        return compare(bench, r.spp, args.frames)
    if args.clipped is not None:
        return clipped(
            load_bench(overrides=[*sizes, f"gimbal.offset_psi_arcsec={args.clipped}"]), r.spp, args.frames
        )
    print(f"{'spp':>7} {'s/frame':>9} {'centroid noise px':>18} {'ROI px':>8}")
    results = {}
    for spp in (1369, 4489, 8464, 16129):
        s, noise = roi_runs(bench, spp, args.frames)
        f = render_frame(*bench.render_inputs(), spp=spp)
        results[spp] = (s, noise)
        print(f"{f.spp:>7} {s:>9.4f} {noise:>18.5f} {f.roi.width}×{f.roi.height:<5}")
    spp = r.spp
    s_roi, noise = results[spp]
    verdict = "met" if noise <= 0.002 and s_roi <= 0.2 else "NOT met"
    print()
    print(
        f"target at the default spp {spp}: noise {noise:.5f} px (≤ 0.002), {s_roi:.3f} s (≤ 0.2): {verdict}"
    )
    if not args.skip_full:
        t0 = time.perf_counter()
        full = render_frame(*bench.render_inputs(), spp=spp, full=True, seed=1)
        s_full = time.perf_counter() - t0
        d = np.hypot(*(centroid(full) - centroid(render_frame(*bench.render_inputs(), spp=spp, seed=1))))
        print(f"full frame at spp {spp}: {s_full:.2f} s, {full.roi.width}×{full.roi.height} px")
        print(f"ROI speed-up at equal accuracy: {s_full / s_roi:.0f}×")
        print(f"(same seed, full minus ROI centroid: {d:.2e} px)")
    return 0


def side_by_side(bench, spp: int, frames: int, column: str, variants: dict[str, dict]) -> dict[str, float]:
    """Each variant (render settings ``changes``) in rounds alternating (a shared machine): prints
    its median seconds per frame and render noise over 3 rounds, returns the seconds by name."""
    rows = {name: [] for name in variants}
    for _ in range(3):
        for name, changes in variants.items():
            rows[name].append(roi_runs(bench, spp, frames, **changes))
    width = max(10, *map(len, variants))
    print(
        f"{column:>{width}} {'s/frame':>9} {'centroid noise px':>18}  (median of 3 rounds of {frames} seeds)"
    )
    med = {}
    for name, runs in rows.items():
        s, noise = (float(np.median([r[i] for r in runs])) for i in (0, 1))
        med[name] = s
        print(f"{name:>{width}} {s:>9.4f} {noise:>18.5f}")
    return med


def compare(bench, spp: int, frames: int) -> int:
    """The region-of-interest and the footprint path, side by side."""
    med = side_by_side(
        bench, spp, frames, "path", {"roi": {"trace": "roi"}, "footprint": {"trace": "footprint"}}
    )
    print(f"footprint / roi time: {med['footprint'] / med['roi']:.3f}× (target ≤ 0.25×)")
    return 0


def clipped(bench, spp: int, frames: int) -> int:
    """The sheared return's frame, diffraction from the full pupil's and from the lit pupil's far
    field, side by side."""
    f = render_frame(*bench.render_inputs())
    print(
        f"return sheared: {f.lit_pupil_lost_share:.1%} of the pupil lost;"
        f" default draws: {f.diffraction_pupil!r}"
    )
    variants = {"full (Airy)": {"clipped_pupil_min_px": 1e6}, "lit pupil": {"clipped_pupil_min_px": 0.0}}
    med = side_by_side(bench, spp, frames, "draws", variants)
    print(f"lit pupil − Airy: {1e3 * (med['lit pupil'] - med['full (Airy)']):+.1f} ms a frame")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
