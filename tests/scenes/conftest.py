"""Shared helpers of the render tests: a small, quick bench."""

from __future__ import annotations

from avubench.bench.config import load_bench

#: A 160 × 160 CCD of the default's pitch and objective, 67² samples per pixel (render noise
#: ≈ 0.003 px), geometric optics only (no diffraction): a small, quick frame.
SMALL = ["camera.width_px=160", "camera.height_px=160", "render.spp=4489", "sensor_models.diffraction=false"]


def small_bench(*overrides: str):
    return load_bench(overrides=[*SMALL, *overrides])
