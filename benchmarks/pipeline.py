"""Pipeline speed: frames per second for detection + centroid + solve on 1024² 16-bit frames.

Run: ``.venv/bin/pip install photutils sep`` (for this benchmark only), then
``.venv/bin/python benchmarks/pipeline.py [--frames K]``.

K DN frames of the default bench (rendered, then the detector models, each its own seed)
are measured, and timed per frame after one warm-up, side by side:

- avubench: background and smear, detection (OpenCV), the spot's choice, the centroid
  (``com`` and ``mle``), the normal and α, γ by both solvers;
- photutils ``centroid_com`` and ``centroid_2dg`` on a 21 × 21 cutout at avubench's detected
  spot (the centroid alone: photutils has no detection of its own here);
- SEP: background, ``extract`` and ``winpos`` on the whole frame (detection and centroid).

Each line also gives the RMS distance of the centroid from the analytic spot (the pinhole's
S-curve and the detector's noise included).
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
from avubench.pipeline.measure import measure
from avubench.scenes.detector import detect_frame
from avubench.scenes.render import render_frame


def timed(fn, frames):
    fn(frames[0])  # warm-up
    out, t = [], []
    for f in frames:
        t0 = time.perf_counter()
        out.append(fn(f))
        t.append(time.perf_counter() - t0)
    return out, float(np.median(t))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=20)
    args = ap.parse_args()
    bench = load_bench()
    frames, truths = [], []
    for k in range(args.frames):
        r = render_frame(*bench.render_inputs(), seed=k + 1)
        frames.append(detect_frame(bench.instrument(), r.irradiance, k + 1).dn)
        truths.append(np.array(r.spots["main"]))
    print(f"machine: {machine_description()}")
    print(f"frames: {len(frames)} × {frames[0].shape[1]}×{frames[0].shape[0]} uint16, default bench")
    print()
    results = {}

    for method in ("com", "mle"):
        res, s = timed(lambda f, m=method: measure(f, bench.instrument(), m), frames)
        xy = np.array([[r.centroid.x, r.centroid.y] for r in res])
        results[f"avubench {method} (detect+centroid+solve)"] = (s, xy)
    spots = [measure(f, bench.instrument(), "com").spot for f in frames]

    try:
        from photutils.centroids import centroid_2dg, centroid_com

        def cut(f, sp):
            x, y = round(sp.x), round(sp.y)
            return f[y - 10 : y + 11, x - 10 : x + 11].astype(float) - 500.0, x - 10, y - 10

        for name, fn in (("centroid_com", centroid_com), ("centroid_2dg", centroid_2dg)):

            def run(i, fn=fn):
                c, x0, y0 = cut(frames[i], spots[i])
                cx, cy = fn(c)
                return cx + x0, cy + y0

            _, s = timed(run, list(range(len(frames))))
            xy = np.array([run(i) for i in range(len(frames))])
            results[f"photutils {name} (21×21 cutout)"] = (s, xy)
    except ImportError:
        print("photutils not installed: .venv/bin/pip install photutils")
    try:
        import sep

        def sep_run(f):
            data = f.astype(np.float64)
            bkg = sep.Background(data)
            sub = data - bkg
            objs = sep.extract(sub, 5.0, err=bkg.globalrms)
            i = int(np.argmax(objs["flux"]))
            x, y, _ = sep.winpos(sub, objs["x"][i : i + 1], objs["y"][i : i + 1], [1.0])
            return float(x[0]), float(y[0])

        res, s = timed(sep_run, frames)
        results["SEP background+extract+winpos"] = (s, np.array(res))
    except ImportError:
        print("sep not installed: .venv/bin/pip install sep")

    base = results["avubench mle (detect+centroid+solve)"][0]
    truth = np.array(truths)
    print(f"{'':46} {'ms/frame':>9} {'frames/s':>9} {'× avubench mle':>15} {'RMS vs spot px':>15}")
    for name, (s, xy) in results.items():
        rms = float(np.sqrt(np.mean(np.sum((xy - truth) ** 2, axis=1))))
        print(f"{name:46} {s * 1e3:9.2f} {1 / s:9.1f} {s / base:15.2f} {rms:15.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
