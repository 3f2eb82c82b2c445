"""The master flat a bench's frames are measured with (``[pipeline] flat_field``; docs/PIPELINE.md).

``"none"``: the centroid sees the pixels as read. ``"sensor"``: the spot's signal is divided by the
sensor model's PRNU pattern (:func:`avubench.scenes.detector.master_flat`), the master flat a stand
would measure with a uniform lamp, exact for frames the simulator made with that sensor
(:mod:`avubench.pipeline.flat` applies it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.bench.config import BenchConfig

__all__ = ["frame_flat"]


def frame_flat(
    bench: BenchConfig, inst: Any, shape: tuple[int, ...], flat_field: str | None = None
) -> NDArray[np.float64] | None:
    """The master flat (``flat[row, col]``, dimensionless) a frame of ``shape`` taken by ``inst``'s
    sensor is measured with: the sensor's where ``flat_field`` (default ``bench.pipeline.flat_field``)
    is ``"sensor"``, else ``None`` (none: also a sensor without PRNU)."""
    from avubench.scenes.detector import master_flat

    choice = bench.pipeline.flat_field if flat_field is None else flat_field
    return master_flat(inst.sensor, tuple(shape)) if choice == "sensor" else None
