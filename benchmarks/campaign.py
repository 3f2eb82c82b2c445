"""Campaign speed: a 10-launch campaign of the seed's protocol (750 frames) on the default bench.

Run: ``.venv/bin/python benchmarks/campaign.py [--launches N]``

Every frame is rendered (ROI, diffraction), read by the detector (1024² frame) and measured by
the pipeline, one after another in one process; the time per frame and the whole campaign's
time are printed with the machine. Target (issue "Simulated launches"): ≤ 5 min on 2 cores.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.bench.studies.launch import launch_statistics, plan_launch, run_frame


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--launches", type=int, default=10)
    args = ap.parse_args()
    bench = load_bench()
    plans = [d for k in range(args.launches) for d in plan_launch(bench, k)]
    t0 = time.perf_counter()
    rows = [run_frame(bench, d) for d in plans]
    seconds = time.perf_counter() - t0
    st = launch_statistics(rows, bench.campaign.ue_arcsec)
    print(f"machine: {machine_description()}")
    print(
        f"{args.launches} launches, {len(rows)} frames: {seconds:.1f} s ({seconds / len(rows):.3f} s a frame)"
    )
    verdict = "met" if seconds <= 300 and args.launches == 10 else "not met" if args.launches == 10 else "n/a"
    print(f"target ≤ 5 min for 10 launches: {verdict}")
    e = st["exact"]
    w, b = (
        (e["alpha"].within_arcsec, e["gamma"].within_arcsec),
        (e["alpha"].between_arcsec, e["gamma"].between_arcsec),
    )
    print(
        f"exact solver: σ within α {w[0]:.3f}″, γ {w[1]:.3f}″; launch to launch α {b[0]:.3f}″, γ {b[1]:.3f}″"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
