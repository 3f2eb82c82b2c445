"""Render frames of a bench to files: irradiance EXR, JSON sidecar, PNG preview.

Per frame ``<stem>``:

- ``<stem>.exr``: float32 CCD irradiance in W m⁻² (channel ``Y``), ``img[row, col]``, the
  whole frame (zeros outside the rendered ROI). Its header carries ``units``, the truth
  record (``avubench_truth``, JSON), how it was rendered (``avubench_render``, JSON) and the
  resolved bench (``avubench_bench``, TOML).
- ``<stem>.json``: the same truth and render records, and the file names. The truth record
  (:mod:`bench.truth`) gains the centre of the frame's noise-free light, ``light_x_px``,
  ``light_y_px`` (the render's ``centroid_x_px``, ``centroid_y_px``: the whole frame's irradiance
  centroid), beside the chief ray's ``spot_x_px``, ``spot_y_px``.
- ``<stem>.png``: the ROI magnified, analytic spots marked (:mod:`bench.preview`).
- ``<stem>_dn.png`` and ``<stem>_dn.exr``: the DN frame of the detector models
  (:mod:`scenes.detector`), 16-bit PNG and float32 EXR (channel ``Y``, ``units = DN``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.files import ensure_dir, json_text, write_exr, write_json, write_png
from avubench.bench.output.preview import preview_image
from avubench.bench.truth import truth_record
from avubench.optics.geometry import GimbalAngles
from avubench.scenes.detector import detect_frame
from avubench.scenes.render import IRRADIANCE_UNIT, RenderedFrame, light_centre_px, render_frame

__all__ = ["frame_summary", "render_to_files", "write_frame"]


def frame_summary(frame: RenderedFrame, pixel_pitch_um: float) -> dict[str, Any]:
    """Total flux and the centre of the frame's light (:func:`avubench.scenes.render.light_centre_px`),
    both over the whole frame (a little of the diffracted light lands outside the ROI), beside the
    analytic spot."""
    x, y = light_centre_px(frame.irradiance)
    return {
        "flux_W": float(frame.irradiance.sum(dtype=np.float64)) * (pixel_pitch_um * 1e-6) ** 2,
        "peak_irradiance_W_m2": float(frame.irradiance.max()),
        "centroid_x_px": x,
        "centroid_y_px": y,
    }


def write_frame(
    out_dir: Path, stem: str, bench: BenchConfig, frame: RenderedFrame, truth: dict[str, Any]
) -> dict[str, Any]:
    """Write one rendered frame's files, and its DN frame; returns its JSON record."""
    t0 = time.perf_counter()
    det = detect_frame(bench.instrument(), frame.irradiance, frame.seed)
    t_sensor = time.perf_counter() - t0
    render = {**frame.metadata(), **frame_summary(frame, bench.camera.pixel_pitch_um)}
    # The second truth of a frame: the centre of its noise-free light, beside the chief ray's spot.
    truth = {**truth, "light_x_px": render["centroid_x_px"], "light_y_px": render["centroid_y_px"]}
    sensor = {**det.info, "saturated_px": int(det.saturated.sum()), "sensor_seed": bench.sensor.sensor_seed}
    files = {
        "irradiance_exr": f"{stem}.exr",
        "record_json": f"{stem}.json",
        "preview_png": f"{stem}.png",
        "dn_png": f"{stem}_dn.png",
        "dn_exr": f"{stem}_dn.exr",
    }
    attrs = {
        "units": IRRADIANCE_UNIT,
        "avubench_truth": json_text(truth, indent=None, ascii_only=True),
        "avubench_render": json_text(render, indent=None, ascii_only=True),
        "avubench_sensor": json_text(sensor, indent=None, ascii_only=True),
        "avubench_bench": bench.to_toml(),
    }
    write_exr(out_dir / files["irradiance_exr"], frame.irradiance, attrs)
    write_exr(out_dir / files["dn_exr"], det.dn.astype(np.float32), {**attrs, "units": "DN"})
    write_png(out_dir / files["dn_png"], det.dn)
    roi = frame.roi
    write_png(
        out_dir / files["preview_png"],
        preview_image(frame.irradiance, (roi.x0, roi.y0, roi.width, roi.height), frame.spots),
    )
    record = {"truth": truth, "render": render, "sensor": sensor, "files": files}
    write_json(out_dir / files["record_json"], record)
    # Timings stay out of the files, so that a seed always gives the same bytes.
    timing = {"render_s": frame.seconds, **frame.timings, "sensor_s": t_sensor}
    timing["write_s"] = time.perf_counter() - t0 - t_sensor
    return {**record, "timing": timing}


def render_to_files(
    bench: BenchConfig,
    out_dir: str | Path,
    stem: str = "frame_0000",
    gimbal: GimbalAngles | None = None,
    **render_args: Any,
) -> dict[str, Any]:
    """Render ``bench`` at ``gimbal`` (rad; default its own) and write the frame's files to ``out_dir``."""
    out = ensure_dir(out_dir)
    g = bench.gimbal_angles() if gimbal is None else gimbal
    frame = render_frame(bench.instrument(g), bench.render_settings(), **render_args)
    return write_frame(out, stem, bench, frame, truth_record(bench, g))
