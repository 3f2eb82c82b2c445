"""The CLI's image commands: ``avubench centroid IMAGE`` and ``avubench solve IMAGE [BENCH]``.

A frame written by avubench carries its bench and truth in its EXR header: then the DN are
turned into photo-electrons with that bench's gain, the spot is looked for near the truth's
spot, and α, γ are solved at the truth's gimbal readings. The render's irradiance EXR (its
header's ``units`` is W/m^2) is measured in W/m² as it is. Any other image is taken as it is:
pixel values as counts, the brightest spot, and (for ``solve``) the given or default bench. The
report's ``counts_unit`` says which (``e-``, ``DN`` or ``W/m^2``).

A frame must have its bench's size: one whose shape is not the header bench's camera, or (for
``solve``) not the camera of the bench it is solved with, is refused
(:func:`avubench.pipeline.images.check_frame_shape`, ``frame_size_mismatch``), never measured in
another camera's pixels (a 128² frame on the 1024² bench would be solved 3° off).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from avubench.bench.config import BenchConfig, bench_from_toml, load_bench
from avubench.bench.studies.methods import method_name
from avubench.pipeline.images import check_frame_shape, load_image
from avubench.pipeline.measure import gimbal_of_truth, measure
from avubench.pipeline.plugins import Plugin
from avubench.pipeline.solve import solve_spot
from avubench.scenes.render import IRRADIANCE_UNIT

__all__ = ["centroid_report", "solve_image_report"]


def _camera_shape(bench: BenchConfig) -> tuple[int, int]:
    """The bench camera's ``(rows, cols)``."""
    return bench.camera.height_px, bench.camera.width_px


def _frame_bench(img: Any) -> BenchConfig | None:
    """The bench of the frame's header, which must have the frame's size (module docstring)."""
    text = img.metadata.get("bench")
    if not text:
        return None
    bench = bench_from_toml(text, f"{img.path} (header)")
    check_frame_shape(img.data.shape, _camera_shape(bench), img.path, "the camera of the bench in its header")
    return bench


def _expected(img: Any) -> tuple[float, float] | None:
    truth = img.metadata.get("truth") or {}
    if "spot_x_px" in truth and "spot_y_px" in truth:
        return float(truth["spot_x_px"]), float(truth["spot_y_px"])
    return None


def _report(img: Any, bench: BenchConfig | None, method: str | Plugin, solve: bool) -> dict[str, Any]:
    truth = img.metadata.get("truth") or {}
    gimbal = gimbal_of_truth(truth) if truth else None
    inst = bench.instrument(gimbal) if bench is not None else None
    # An irradiance EXR (the render's own, W/m²) is measured in its own units: the detector's
    # gain and offset are for DN frames. α, γ then come from its centroid as from any other.
    irradiance = img.metadata.get("units") == IRRADIANCE_UNIT
    m = measure(img.data, None if irradiance else inst, method, _expected(img), solve=False)
    if solve and inst is not None and m.centroid is not None and math.isfinite(m.centroid.x):
        m = dataclasses.replace(m, solution=solve_spot(inst, (m.centroid.x, m.centroid.y)))
    units = IRRADIANCE_UNIT if irradiance else ("e-" if inst is not None and inst.sensor.on("adc") else "DN")
    rep: dict[str, Any] = {
        "image": img.path,
        "shape": list(img.data.shape),
        "dtype": img.dtype,
        "method": method_name(method),
        "bench": bench.origin if bench is not None else None,
        "nonfinite_px": img.nonfinite,
        "counts_unit": units,
        **m.to_dict(),
    }
    if not solve:
        rep.pop("solution")
    if truth and m.centroid is not None:
        rep["truth_spot_px"] = [truth.get("spot_x_px"), truth.get("spot_y_px")]
        rep["centroid_minus_truth_px"] = [
            m.centroid.x - truth["spot_x_px"],
            m.centroid.y - truth["spot_y_px"],
        ]
    return rep


def centroid_report(path: str, method: str | Plugin = "mle") -> dict[str, Any]:
    """The spot and its centroid in the image at ``path``."""
    img = load_image(path)
    return _report(img, _frame_bench(img), method, solve=False)


def solve_image_report(
    path: str, bench_path: str | None, overrides: list[str], method: str | Plugin = "mle"
) -> dict[str, Any]:
    """The spot, its centroid and α, γ by both solvers, from the image at ``path``; the frame must
    have the size of the bench's camera (module docstring)."""
    given = load_bench(bench_path, overrides) if bench_path is not None else None
    img = load_image(path, shape=_camera_shape(given) if given is not None else None)
    header = _frame_bench(img)
    bench = given
    if bench is None:
        bench = header.with_overrides(overrides) if header is not None else load_bench(None, overrides)
        whose = "the bench in its header" if header is not None else f"bench {bench.origin}"
        whose = f"the camera of {whose}{' with --set' if overrides else ''}"
        check_frame_shape(img.data.shape, _camera_shape(bench), img.path, whose)
    return _report(img, bench, method, solve=True)
