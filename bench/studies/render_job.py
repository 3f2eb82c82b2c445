"""Render frames of a bench to files: irradiance EXR, JSON sidecar, PNG preview.

Per frame ``<stem>``:

- ``<stem>.exr``: float32 CCD irradiance in W m⁻² (channel ``Y``), ``img[row, col]``, the
  whole frame (zeros outside the rendered ROI). Its header carries ``units``, the truth
  record (``avubench_truth``, JSON), how it was rendered (``avubench_render``, JSON) and the
  resolved bench (``avubench_bench``, TOML).
- ``<stem>.json``: the same truth and render records, and the file names.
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
from avubench.scenes.memory import check_memory
from avubench.scenes.render import IRRADIANCE_UNIT, RenderedFrame, render_frame, render_memory_bytes

__all__ = ["check_render_memory", "frame_summary", "render_to_files", "write_frame"]


def frame_summary(frame: RenderedFrame, pixel_pitch_um: float) -> dict[str, Any]:
    """Total flux and the centre of mass of the rendered ROI, beside the analytic spot."""
    roi = frame.roi
    img = frame.irradiance[roi.slices()].astype(np.float64)
    total = float(img.sum())
    rows, cols = np.mgrid[0 : roi.height, 0 : roi.width]
    com = (
        (float((img * cols).sum() / total) + roi.x0, float((img * rows).sum() / total) + roi.y0)
        if total > 0
        else (float("nan"), float("nan"))
    )
    return {
        "flux_W": total * (pixel_pitch_um * 1e-6) ** 2,
        "peak_irradiance_W_m2": float(img.max()),
        "centroid_x_px": com[0],
        "centroid_y_px": com[1],
    }


def write_frame(
    out_dir: Path, stem: str, bench: BenchConfig, frame: RenderedFrame, truth: dict[str, Any]
) -> dict[str, Any]:
    """Write one rendered frame's files, and its DN frame; returns its JSON record."""
    t0 = time.perf_counter()
    det = detect_frame(bench.instrument(), frame.irradiance, frame.seed)
    t_sensor = time.perf_counter() - t0
    render = {**frame.metadata(), **frame_summary(frame, bench.camera.pixel_pitch_um)}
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


def check_render_memory(
    bench: BenchConfig, *, full: bool = False, workers: int = 1, max_memory: int | None = None
) -> None:
    """Refuse, before any work, a command whose frames would need more than ``max_memory`` bytes
    (:func:`avubench.scenes.render.render_memory_bytes` of the bench's frame, ``workers`` of them
    at once; default limit: a share of the machine's, :mod:`avubench.scenes.memory`)."""
    inst, settings = bench.render_inputs()
    full = full or settings.full
    need = render_memory_bytes(inst, settings, full=full) * max(1, workers)
    c = bench.camera
    what = f"a {c.width_px}×{c.height_px} px frame{' (--full)' if full else ''}"
    check_memory(need, what + (f" in each of {workers} workers" if workers > 1 else ""), max_memory)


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
