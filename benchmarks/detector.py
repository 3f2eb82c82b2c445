"""Detector speed: a 1024² frame through every detector model, the fixed patterns drawn for each
frame against kept per sensor (``scenes.detector.fixed_patterns``), side by side in one run.

Run: ``.venv/bin/python benchmarks/detector.py``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.scenes import detector


def main() -> int:
    inst = load_bench().instrument()
    E = np.zeros((inst.camera.height_px, inst.camera.width_px))
    E[500:505, 500:505] = 1e-4
    detector.detect_frame(inst, E, 0)
    frames = 10
    t0 = time.perf_counter()
    for s in range(1, frames + 1):
        detector.fixed_patterns.cache_clear()
        detector.detect_frame(inst, E, s)
    drawn = (time.perf_counter() - t0) / frames
    t0 = time.perf_counter()
    for s in range(1, frames + 1):
        detector.detect_frame(inst, E, s)
    kept = (time.perf_counter() - t0) / frames
    print(f"machine: {machine_description()}")
    print(f"detector, {E.shape[1]}×{E.shape[0]} frame, all models on, mean of {frames} frames:")
    print(f"  fixed patterns drawn for each frame: {drawn * 1e3:.1f} ms")
    print(f"  fixed patterns kept per sensor:      {kept * 1e3:.1f} ms  ({drawn / kept:.2f}× faster)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
