"""A stand's launch folder (docs/REPLAY.md): ``launch.csv`` and the bench the stand knows, read and written.

``launch.csv`` has one row per frame, in any order, with the columns ``launch, segment, t_s,
phi_deg, psi_deg, theta_deg`` (the angle sensors' *readings*, deg) and either ``frame`` (the
frame's path relative to the folder: any format :func:`avubench.pipeline.images.load_image`
reads) or ``spot_x_px, spot_y_px`` (the spot as the head reports it, METHOD.md §7 pixels).
Other columns are kept as they are. Beside it, ``bench.toml``: the nominal mounting, passport,
bores and camera, i.e. what the stand knows (its ``mounting.alpha_arcsec`` etc. are not used).

:func:`read_launch_rows` turns the CSV into :class:`LaunchRow` s and :class:`BadRow` s (a row that
cannot be used, with why); :func:`save_frame` and :func:`write_launch_folder` write a simulated
campaign's frames as such a folder (``avubench campaign --save-frames``).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.studies.launch import FrameDraw
from avubench.optics.geometry import GimbalAngles
from avubench.optics.units import DEG, to_deg

__all__ = [
    "BENCH_TOML",
    "LAUNCH_CSV",
    "READINGS",
    "REQUIRED",
    "BadRow",
    "LaunchRow",
    "frame_file",
    "read_launch_rows",
    "save_frame",
    "stand_bench",
    "write_launch_folder",
]

LAUNCH_CSV = "launch.csv"
BENCH_TOML = "bench.toml"
#: The angle-sensor readings' columns, deg.
READINGS = ("phi_deg", "psi_deg", "theta_deg")
#: Columns every launch.csv has, besides ``frame`` or ``spot_x_px, spot_y_px``.
REQUIRED = ("launch", "segment", "t_s", *READINGS)
SPOT = ("spot_x_px", "spot_y_px")


@dataclass(frozen=True)
class LaunchRow:
    """One usable row of ``launch.csv``: its line, launch, segment, time (s), readings (rad), and
    the frame's path (relative to the folder) or the reported spot (px); ``values``: every column
    as read."""

    line: int
    launch: Any
    segment: Any
    t_s: float
    readings: GimbalAngles
    frame: str | None
    spot_px: tuple[float, float] | None
    values: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class BadRow:
    """A row left out: its line in ``launch.csv``, its launch as written, why (a word) and the detail."""

    line: int
    launch: str
    reason: str
    detail: str

    def to_json(self) -> dict[str, Any]:
        """``line``, ``launch``, ``reason``, ``detail``."""
        return {"line": self.line, "launch": self.launch, "reason": self.reason, "detail": self.detail}


def _label(text: str) -> Any:
    """A launch or segment label: an integer where it reads as one, else the text."""
    try:
        return int(text)
    except ValueError:
        return text.strip()


def read_launch_rows(folder: str | Path) -> tuple[list[LaunchRow | BadRow], tuple[str, ...]]:
    """The rows of ``folder/launch.csv`` (module docstring), in file order, and its columns.

    A missing file, no header, or missing columns raise :class:`ValueError` (one line); a row
    whose values cannot be read becomes a :class:`BadRow` (``bad_value``, ``missing_frame``)."""
    path = Path(folder) / LAUNCH_CSV
    if not path.is_file():
        raise ValueError(f"{folder}: no {LAUNCH_CSV} (a launch folder holds launch.csv and bench.toml)")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            columns = tuple(c.strip() for c in (reader.fieldnames or ()))
            raw = [{(k or "").strip(): (v or "") for k, v in r.items()} for r in reader]
    except (UnicodeDecodeError, csv.Error) as e:
        raise ValueError(f"{path}: not a readable CSV file ({e})") from None
    missing = [c for c in REQUIRED if c not in columns]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; needs {', '.join(REQUIRED)}")
    has_frame, has_spot = "frame" in columns, all(c in columns for c in SPOT)
    if not (has_frame or has_spot):
        raise ValueError(f"{path}: needs a 'frame' column, or 'spot_x_px' and 'spot_y_px'")
    ints = all(isinstance(_label(r["launch"]), int) for r in raw if r["launch"].strip())
    out: list[LaunchRow | BadRow] = []
    for i, r in enumerate(raw):
        line = i + 2  # the header is line 1
        launch = r["launch"].strip()
        try:
            if not launch:
                raise ValueError("no launch")
            t_s = float(r["t_s"])
            deg = [float(r[c]) for c in READINGS]
            if not all(math.isfinite(v) for v in (t_s, *deg)):
                raise ValueError("a time or reading that is not finite")
            frame = r.get("frame", "").strip() if has_frame else ""
            spot = None
            if not frame and has_spot and r["spot_x_px"].strip():
                spot = (float(r["spot_x_px"]), float(r["spot_y_px"]))
        except ValueError as e:
            out.append(BadRow(line, launch, "bad_value", str(e)))
            continue
        if not frame and spot is None:
            out.append(BadRow(line, launch, "missing_frame", "neither a frame nor a spot on this row"))
            continue
        readings = GimbalAngles(*(v * DEG for v in deg))
        label = int(launch) if ints else launch
        seg = _label(r["segment"])
        out.append(LaunchRow(line, label, seg, t_s, readings, frame or None, spot, dict(r)))
    return out, columns


def stand_bench(bench: BenchConfig) -> BenchConfig:
    """What the stand knows of ``bench``: everything but the actual mounting deviation, which is
    set to the nominal (α = γ = β_f = 0), the unknown the calibration solves for."""
    return bench.with_values(
        {"mounting.alpha_arcsec": 0.0, "mounting.gamma_arcsec": 0.0, "mounting.beta_f_arcsec": 0.0}
    )


def frame_file(d: FrameDraw) -> str:
    """Where ``campaign --save-frames`` writes frame ``d``, relative to the folder."""
    return f"frames/L{d.launch:03d}_S{d.segment:02d}_F{d.frame:04d}.png"


def save_frame(out: str | Path, d: FrameDraw, dn: np.ndarray) -> None:
    """Write frame ``d``'s DN (uint16, ``img[row, col]``) as a 16-bit PNG under ``out`` (in whichever
    process measures it: a campaign's launches run as tasks)."""
    from avubench.bench.output.files import write_png

    write_png(Path(out) / frame_file(d), np.asarray(dn, dtype=np.uint16))


def write_launch_folder(out: str | Path, bench: BenchConfig, draws: list[FrameDraw]) -> None:
    """Write ``out/launch.csv`` (the readings as read, noise and quantisation included) for the saved
    frames of ``draws`` and ``out/bench.toml`` (:func:`stand_bench`)."""
    from avubench.bench.output.files import atomic_path
    from avubench.bench.output.tables_io import write_rows_csv

    rows = [
        {
            "launch": d.launch, "segment": d.segment, "t_s": d.t_s, "frame": frame_file(d),
            "phi_deg": to_deg(d.readings.phi), "psi_deg": to_deg(d.readings.psi),
            "theta_deg": to_deg(d.readings.theta), "frame_index": d.frame, "seed": d.seed,
        }
        for d in draws
    ]  # fmt: skip
    write_rows_csv(rows, Path(out) / LAUNCH_CSV)
    with atomic_path(Path(out) / BENCH_TOML) as tmp:
        tmp.write_text(stand_bench(bench).to_toml(), encoding="utf-8")
