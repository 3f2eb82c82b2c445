"""Coverage of the result's U (JCGM 101): over many simulated instruments, how often the truth lies
within α̂ ± U, γ̂ ± U, for the paper solver and the exact solver.

    .venv/bin/python benchmarks/uncertainty_coverage.py [--instruments N] [--launches L] [--workers K]
        [--set KEY=VALUE ...]

Each instrument is a campaign of the default bench (shrunk by the ``--set`` defaults below: a
128² CCD, 1369 samples a pixel, 2 frames a segment) with its own ``campaign.seed``, so its fixed
errors (the mirror's passport, the bores' knowledge, the angle sensors' zero, scale and harmonic
errors) are drawn anew, as are its launches: every frame rendered, read by the detector, measured
by the pipeline and solved (``avubench.api.campaign``), then its result ± U
(``bench/studies/uncertainty.py``). The truth is the bench's mounting (α, γ), about which the
launches' thermal changes scatter. Printed: the coverage per solver and angle with its 95 %
(Wilson) interval, the mean U, and the RMS of (α̂ − truth)/u (1 where u is honest).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

import avubench as ab
from avubench.bench.output.machine import machine_description
from avubench.bench.statistics import wilson_interval

SMALL = ["camera.width_px=128", "camera.height_px=128", "render.spp=1369", "campaign.frames_per_segment=2"]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--instruments", type=int, default=100)
    p.add_argument("--launches", type=int, default=4)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args(argv)
    from avubench.bench.config import load_bench

    sets = [*SMALL, *args.sets]
    base = load_bench(None, sets)
    truth = {"alpha": base.mounting.alpha_arcsec, "gamma": base.mounting.gamma_arcsec}
    hits = {(s, a): 0 for s in ("paper", "exact") for a in truth}
    widths, pulls = {k: [] for k in hits}, {k: [] for k in hits}
    t0 = time.perf_counter()
    for i in range(args.instruments):
        camp = ab.campaign(base.with_values({"campaign.seed": 1000 + i}), args.launches, workers=args.workers)
        for (solver, ang), _ in hits.items():
            e = getattr(camp.results[solver], ang)
            hits[solver, ang] += abs(e.value - truth[ang]) <= e.U
            widths[solver, ang].append(e.U)
            pulls[solver, ang].append((e.value - truth[ang]) / e.u)
        print(f"\r{i + 1}/{args.instruments} instruments", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    n = args.instruments
    print(f"coverage of ±U (95 %) over {n} instruments of {args.launches} launches each "
          f"({', '.join(sets)})")  # fmt: skip
    head = f"{'solver':7s} {'angle':6s} {'inside':>7s} {'coverage':>9s} {'95 % interval':>16s}"
    print(f"{head} {'mean U, ″':>10s} {'RMS pull':>9s}")
    for (solver, ang), k in hits.items():
        lo, hi = wilson_interval(k, n)
        rms = float(np.sqrt(np.mean(np.square(pulls[solver, ang]))))
        print(f"{solver:7s} {ang:6s} {k:7d} {k / n:9.3f} {f'[{lo:.3f}, {hi:.3f}]':>16s} "
              f"{np.mean(widths[solver, ang]):10.3f} {rms:9.3f}")  # fmt: skip
    print(f"{time.perf_counter() - t0:.0f} s; machine: {machine_description()}")


if __name__ == "__main__":
    main()
