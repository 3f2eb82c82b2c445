"""Render a frame of a bench, and its DN frame: a :class:`RenderResult`, whose ``save(dir)`` writes
the irradiance EXR, a JSON sidecar, a PNG preview and the DN frame (by default: the files of
:data:`~avubench.bench.output.frame_files.DEFAULT_FILES`; ``run_render(..., files=...)`` picks
others, :mod:`avubench.bench.output.frame_files`).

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
- ``<stem>_dn.fits``, where asked for: the DN frame as 16-bit FITS, the truth in its header.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.frame_files import DEFAULT_FILES, FRAME_FILES, check_files
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.truth import truth_record
from avubench.optics.geometry import GimbalAngles
from avubench.scenes.detector import detect_frame
from avubench.scenes.memory import check_memory
from avubench.scenes.render import (
    RenderedFrame,
    light_centre_px,
    render_frame,
    render_memory_bytes,
)

__all__ = ["RenderResult", "check_render_memory", "frame_summary", "run_render"]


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


@dataclass(frozen=True)
class RenderResult(Result):
    """One rendered frame and its DN frame (module docstring): the frame (irradiance in W m⁻²,
    ``img[row, col]``), the DN (uint16), the truth, render and sensor records, the bench as TOML,
    and the timings (s; kept out of the files, so that a seed always gives the same bytes);
    ``file_keys``: the files it is written as (:func:`~avubench.bench.output.frame_files.check_files`)."""

    kind: ClassVar[str] = "render"
    stem: str
    frame: RenderedFrame = field(repr=False)
    dn: np.ndarray = field(repr=False)
    truth: dict[str, Any]
    render: dict[str, Any]
    sensor: dict[str, Any]
    timing: dict[str, float]
    bench_toml: str = field(repr=False)
    file_keys: tuple[str, ...] = DEFAULT_FILES

    @property
    def file_names(self) -> dict[str, str]:
        """The frame's files by key (:data:`~avubench.bench.output.frame_files.FRAME_FILES`), those
        of :attr:`file_keys`."""
        return {k: f"{self.stem}{FRAME_FILES[k].suffix}" for k in self.file_keys}

    def record(self) -> dict[str, Any]:
        """The JSON sidecar: ``truth``, ``render``, ``sensor`` and ``files``."""
        return {"truth": self.truth, "render": self.render, "sensor": self.sensor, "files": self.file_names}

    def to_json(self) -> dict[str, Any]:
        """:meth:`record` with the ``timing`` (what ``avubench render --json`` prints)."""
        return {**self.record(), "timing": self.timing}

    def tables(self) -> list[Table]:
        """The files, the variant, the time, the ROI, and the analytic spot beside the rendered centroid."""
        rend, truth = self.render, self.truth
        values = {
            **self.file_names,
            "variant": rend["mitsuba_variant"],
            "seconds": self.timing["render_s"],
            "spp": rend["spp"],
            "roi (x0, y0, w, h) px": [
                rend["roi_x0_px"], rend["roi_y0_px"], rend["roi_width_px"], rend["roi_height_px"]
            ],
            "analytic spot (x, y) px": [truth["spot_x_px"], truth["spot_y_px"]],
            "rendered centroid (x, y) px": [rend["centroid_x_px"], rend["centroid_y_px"]],
            "flux, W": rend["flux_W"],
        }  # fmt: skip
        return [Table.of(f"rendered {self.stem}", ("key", "value"), list(values.items()))]

    def files(self) -> dict[str, Any]:
        """The frame's files of :attr:`file_keys` (:mod:`avubench.bench.output.frame_files`), the
        record last: a frame with one is complete."""
        names = self.file_names
        order = sorted(self.file_keys, key=lambda k: k == "record_json")
        return {names[k]: FRAME_FILES[k].content(self) for k in order}


def run_render(
    bench: BenchConfig,
    stem: str = "frame_0000",
    gimbal: GimbalAngles | None = None,
    files: str | Sequence[str] = DEFAULT_FILES,
    **render_args: Any,
) -> RenderResult:
    """Render ``bench`` at ``gimbal`` (rad; default its own) and read it out with its detector; nothing
    is written (:meth:`RenderResult.save`, which writes ``files``: keys of
    :data:`~avubench.bench.output.frame_files.FRAME_FILES`). ``render_args`` go to
    :func:`avubench.scenes.render.render_frame` (``seed``, ``spp``, ``full``)."""
    g = bench.gimbal_angles() if gimbal is None else gimbal
    frame = render_frame(bench.instrument(g), bench.render_settings(), **render_args)
    t0 = time.perf_counter()
    det = detect_frame(bench.instrument(), frame.irradiance, frame.seed)
    t_sensor = time.perf_counter() - t0
    render = {**frame.metadata(), **frame_summary(frame, bench.camera.pixel_pitch_um)}
    # The second truth of a frame: the centre of its noise-free light, beside the chief ray's spot.
    truth = {
        **truth_record(bench, g),
        "light_x_px": render["centroid_x_px"],
        "light_y_px": render["centroid_y_px"],
    }
    sensor = {**det.info, "saturated_px": int(det.saturated.sum()), "sensor_seed": bench.sensor.sensor_seed}
    timing = {"render_s": frame.seconds, **frame.timings, "sensor_s": t_sensor}
    keys = check_files(files)
    return RenderResult(stem, frame, det.dn, truth, render, sensor, timing, bench.to_toml(), keys)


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
