"""Pipeline speed: ``measure()`` on 1024² 16-bit frames beside a bare OpenCV floor and SEP + photutils.

Run: ``.venv/bin/python -m pip install sep photutils`` (for this benchmark only; without them
its line is skipped with a message), then
``.venv/bin/python benchmarks/pipeline.py [--frames K] [--repeats R]``.

The default bench's spot is rendered once and turned into K DN frames by the detector (every
model on, each frame its own seed). Each line is timed per frame (the median over
``--repeats`` passes, after one warm-up), the lines interleaved frame by frame in one run, BLAS
and OpenMP pinned to one thread as the CLI does:

- the floor: what any pipeline must do, in bare NumPy/OpenCV on the uint16 frame: median
  and MAD (whole DN, no clipping) from histograms of a regular 2¹⁸-pixel subsample,
  ``cv2.compare`` at 5σ, 16-bit-label connected components, the largest component's 17 × 17
  cutout less its columns' medians (over 256 rows, the cutout's columns only), ``cv2.moments``;
- ``measure(dn, inst, "com")`` and ``measure(dn, inst, "mle")``: background and smear,
  detection, the spot's choice and flags, the centroid, the normal and α, γ by both solvers;
- SEP + photutils: SEP's background and ``extract`` on the whole frame, photutils'
  ``centroid_com`` on the brightest object's 17 × 17 cutout.

It prints the ratios the issue set: ``com / floor`` (target ≤ 2), ``(SEP + photutils) / com``
(target ≥ 3), ``mle / floor`` (target ≤ 3), and each line's RMS distance from the analytic
spot (the pinhole's S-curve and the detector's noise included).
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
from avubench.bench.threads import pin_threads
from avubench.pipeline.measure import measure
from avubench.scenes.detector import detect_frame
from avubench.scenes.render import render_frame

HALF = 8  # the 17 × 17 cutout of the floor and of photutils


def side_by_side(fns, frames, repeats):
    """``{name: (median seconds per call, results on frames)}``, the lines interleaved frame by frame
    (after one warm-up each), so that a shared machine's load falls on all of them alike."""
    for fn in fns.values():
        fn(frames[0])
    times = {name: [] for name in fns}
    results = {name: [] for name in fns}
    for r in range(repeats):
        for f in frames:
            for name, fn in fns.items():
                t0 = time.perf_counter()
                out = fn(f)
                times[name].append(time.perf_counter() - t0)
                if r == 0:
                    results[name].append(out)
    return {name: (float(np.median(times[name])), np.array(results[name], dtype=float)) for name in fns}


def floor(dn: np.ndarray) -> tuple[float, float]:
    """The bare OpenCV floor (module docstring): the spot's centre of mass, px."""
    import cv2

    sub = dn.ravel()[:: dn.size // (1 << 18) + 1]
    hist = np.bincount(sub)
    level = int(np.searchsorted(np.cumsum(hist), sub.size // 2, side="right"))
    dev = np.bincount(np.abs(np.arange(hist.size) - level), weights=hist)
    sigma = 1.4826 * float(np.searchsorted(np.cumsum(dev), sub.size // 2, side="right"))
    mask = cv2.compare(dn, level + 5.0 * sigma, cv2.CMP_GT)
    _, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8, ltype=cv2.CV_16U)
    i = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y = round(cents[i][0]), round(cents[i][1])
    x0, y0 = max(0, x - HALF), max(0, y - HALF)
    cols = dn[:: max(1, dn.shape[0] // 256), x0 : x + HALF + 1]
    cut = dn[y0 : y + HALF + 1, x0 : x + HALF + 1].astype(np.float64) - np.median(cols, axis=0)[None, :]
    m = cv2.moments(np.maximum(cut, 0.0))
    return x0 + m["m10"] / m["m00"], y0 + m["m01"] / m["m00"]


def sep_photutils(dn: np.ndarray) -> tuple[float, float]:
    """SEP background + extract, photutils' centre of mass on the brightest object's cutout, px."""
    import sep
    from photutils.centroids import centroid_com

    data = dn.astype(np.float64)
    bkg = sep.Background(data)
    sub = data - bkg
    objs = sep.extract(sub, 5.0, err=bkg.globalrms)
    i = int(np.argmax(objs["flux"]))
    x, y = round(float(objs["x"][i])), round(float(objs["y"][i]))
    cx, cy = centroid_com(sub[y - HALF : y + HALF + 1, x - HALF : x + HALF + 1])
    return x - HALF + float(cx), y - HALF + float(cy)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3, help="passes over the frames")
    args = ap.parse_args()
    pin_threads()
    bench = load_bench()
    inst = bench.instrument()
    r = render_frame(*bench.render_inputs(), seed=1)
    frames = [detect_frame(inst, r.irradiance, k + 1).dn for k in range(args.frames)]
    truth = np.array(r.spots["main"])
    print(f"machine: {machine_description()}")
    h, w = frames[0].shape
    print(f"frames: {len(frames)} × {w}×{h} {frames[0].dtype}, default bench")
    print()
    fns = {"floor (bare OpenCV)": floor}
    for method in ("com", "mle"):
        fns[f"measure {method}"] = lambda f, m=method: (lambda c: (c.x, c.y))(measure(f, inst, m).centroid)
    try:
        import photutils  # noqa: F401
        import sep  # noqa: F401
    except ImportError:
        print("SEP + photutils skipped: not installed (.venv/bin/python -m pip install sep photutils)")
    else:
        fns["SEP extract + photutils centroid_com"] = sep_photutils
    results = side_by_side(fns, frames, args.repeats)

    print(f"{'':38} {'ms/frame':>9} {'frames/s':>9} {'RMS vs spot px':>15}")
    for name, (s, xy) in results.items():
        rms = float(np.sqrt(np.mean(np.sum((xy - truth) ** 2, axis=1))))
        print(f"{name:38} {s * 1e3:9.2f} {1 / s:9.1f} {rms:15.4f}")
    t = {k: v[0] for k, v in results.items()}
    print()
    print(f"com / floor:              {t['measure com'] / t['floor (bare OpenCV)']:5.2f}  (target ≤ 2)")
    if "SEP extract + photutils centroid_com" in t:
        ratio = t["SEP extract + photutils centroid_com"] / t["measure com"]
        print(f"(SEP + photutils) / com:  {ratio:5.2f}  (target ≥ 3)")
    print(f"mle / floor:              {t['measure mle'] / t['floor (bare OpenCV)']:5.2f}  (target ≤ 3)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
