"""Shared helpers of the render tests: a small bench and centroids in a window."""

from __future__ import annotations

import numpy as np
import pytest

from bench.config import load_bench

#: A 160 × 160 CCD of the default's pitch and objective: a small frame keeps the suite fast.
SMALL = ["camera.width_px=160", "camera.height_px=160"]


def small_bench(*overrides: str):
    return load_bench(overrides=[*SMALL, *overrides])


def centroid(img: np.ndarray, x0: int = 0, y0: int = 0) -> tuple[float, float, float]:
    """Centre of mass (x_px, y_px) of ``img`` whose [0, 0] is pixel (x0, y0), and its sum."""
    img = np.asarray(img, dtype=np.float64)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    total = img.sum()
    return (img * cols).sum() / total + x0, (img * rows).sum() / total + y0, total


@pytest.fixture(scope="session")
def mi():
    from scenes.variant import import_mitsuba

    return import_mitsuba()
