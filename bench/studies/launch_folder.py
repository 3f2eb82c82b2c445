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
import dataclasses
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
    "EXTRA",
    "LAUNCH_CSV",
    "MAX_ROWS",
    "READINGS",
    "REQUIRED",
    "USER_SIDE",
    "BadRow",
    "LaunchRow",
    "ReplayBench",
    "frame_file",
    "read_launch_rows",
    "replay_bench",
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
#: The column a row's fields beyond the header go into.
EXTRA = "extra"
#: The most rows a launch.csv may have by default (``--max-rows``).
MAX_ROWS = 100_000


@dataclass(frozen=True)
class LaunchRow:
    """One usable row of ``launch.csv``: its line, launch, segment, time (s), readings (rad), and
    the frame's path (relative to the folder) or the reported spot (px); ``values``: every column
    as read; ``sha256``: the frame file's, where it was read (:func:`read_launch_rows`)."""

    line: int
    launch: Any
    segment: Any
    t_s: float
    readings: GimbalAngles
    frame: str | None
    spot_px: tuple[float, float] | None
    values: dict[str, str] = field(default_factory=dict)
    sha256: str = ""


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


def _number(r: dict[str, str], column: str) -> float:
    """Column ``column`` of row ``r`` as a finite number, or a :class:`ValueError` naming the column."""
    text = r.get(column, "")
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{column}: {text.strip()[:40]!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{column}: {text.strip()!r} is not finite")
    return v


def _inside(folder: Path, frame: str) -> Path | None:
    """The frame at ``frame`` (as written in launch.csv) resolved inside ``folder``, or ``None``
    where it is absolute or leads outside (by ``..`` or a symlink). Decided on the path alone:
    whether anything exists outside is never looked at, nor said."""
    if Path(frame).is_absolute() or frame.startswith(("/", "\\")):
        return None
    try:
        root = folder.resolve()
        path = (folder / frame).resolve()
    except (OSError, RuntimeError):  # a symlink loop, a name too long
        return None
    return path if path.is_relative_to(root) and path != root else None


def _screen(folder: Path, rows: list[LaunchRow | BadRow]) -> list[LaunchRow | BadRow]:
    """The rows with those that must not be measured turned into :class:`BadRow` s:
    ``path_outside_folder`` (:func:`_inside`), ``duplicate_row`` (the (launch, segment, t_s) of an
    earlier row) and ``duplicate_frame`` (the same file as an earlier row's, or one with the same
    SHA-256). The first row is kept and named; the frames' SHA-256 are kept on the rows."""
    from avubench.bench.studies.replay import sha256_of

    out: list[LaunchRow | BadRow] = []
    keys: dict[tuple[str, str, float], int] = {}
    files: dict[Path, int] = {}
    digests: dict[str, int] = {}
    for r in rows:
        if isinstance(r, BadRow):
            out.append(r)
            continue
        launch = str(r.launch)
        key = (launch, str(r.segment), r.t_s)
        if key in keys:
            out.append(BadRow(r.line, launch, "duplicate_row",
                              f"launch, segment and t_s as on line {keys[key]}"))  # fmt: skip
            continue
        keys[key] = r.line
        if r.frame is None:
            out.append(r)
            continue
        path = _inside(folder, r.frame)
        if path is None:
            why = "a frame's path must be relative and lead to a file inside the launch folder"
            out.append(BadRow(r.line, launch, "path_outside_folder", why))
            continue
        if path in files:
            out.append(BadRow(r.line, launch, "duplicate_frame", f"the frame of line {files[path]}"))
            continue
        files[path] = r.line
        try:
            digest = sha256_of(path) if path.is_file() else ""
        except OSError:
            digest = ""  # unreadable: the measurement says so
        if digest and digest in digests:
            out.append(BadRow(r.line, launch, "duplicate_frame",
                              f"the same bytes (SHA-256) as line {digests[digest]}'s frame"))  # fmt: skip
            continue
        if digest:
            digests[digest] = r.line
        out.append(dataclasses.replace(r, sha256=digest))
    return out


def read_launch_rows(
    folder: str | Path, max_rows: int = MAX_ROWS
) -> tuple[list[LaunchRow | BadRow], tuple[str, ...]]:
    """The rows of ``folder/launch.csv`` (module docstring), in file order, and its columns.

    A UTF-8 BOM and spaces after the commas are accepted. A missing file, no header, missing
    columns or more than ``max_rows`` rows raise :class:`ValueError` (one line); a row that cannot
    be used becomes a :class:`BadRow`: ``bad_value`` (naming the column), ``missing_frame``,
    ``path_outside_folder``, ``duplicate_row``, ``duplicate_frame`` (:func:`_screen`). Fields past
    the header's columns are kept, joined by commas, in the column :data:`EXTRA`."""
    folder = Path(folder)
    path = folder / LAUNCH_CSV
    if not path.is_file():
        raise ValueError(f"{folder}: no {LAUNCH_CSV} (a launch folder holds launch.csv and bench.toml)")
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f, skipinitialspace=True)
            columns = tuple(c.strip() for c in (reader.fieldnames or ()))
            raw = []
            for r in reader:
                if len(raw) == max_rows:
                    raise ValueError(f"{path}: more than {max_rows:,} rows (the limit; --max-rows raises it)")
                row = {(k or "").strip(): (v or "") for k, v in r.items() if k is not None}
                if r.get(None):
                    row[EXTRA if EXTRA not in columns else f"_{EXTRA}"] = ",".join(r[None])
                raw.append(row)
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
                raise ValueError("launch: empty")
            t_s = _number(r, "t_s")
            deg = [_number(r, c) for c in READINGS]
            frame = r.get("frame", "").strip() if has_frame else ""
            spot = None
            if not frame and has_spot and r["spot_x_px"].strip():
                spot = (_number(r, "spot_x_px"), _number(r, "spot_y_px"))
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
    return _screen(folder, out), columns


#: What only the user's side decides (the BENCH argument, ``--acceptance FILE``, ``--set``): a
#: launch folder's ``bench.toml`` describes its data and cannot set these. Section → keys.
USER_SIDE: dict[str, tuple[str, ...]] = {
    "acceptance": (
        "alpha_tolerance_arcsec", "gamma_tolerance_arcsec", "reference_alpha_arcsec",
        "reference_gamma_arcsec", "within_sigma_limit_arcsec", "between_sigma_limit_arcsec",
        "min_good_frames",
    ),
    # The Type-B uncertainties the result's U rests on (bench/studies/uncertainty.py).
    "campaign": (
        "passport_sigma_arcsec", "passport_h_sigma_arcsec", "bore_knowledge_arcsec", "sensor_zero_arcsec",
        "sensor_scale_ppm", "sensor_harmonic_arcsec",
    ),
}  # fmt: skip


@dataclass(frozen=True)
class ReplayBench:
    """The bench a replay judges by (:func:`replay_bench`), where its criteria came from
    (``{"path", "sha256", "overrides"}``) and the warnings to print (one line each)."""

    bench: BenchConfig
    acceptance_source: dict[str, Any]
    warnings: tuple[str, ...] = ()


def _toml_table(path: Path, what: str) -> dict[str, Any]:
    import tomllib

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except OSError as e:
        raise ValueError(f"cannot read {what} '{path}': {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{what} '{path}' is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{what} '{path}' is not valid TOML: {e}") from None
    for name, table in data.items():
        if not isinstance(table, dict):
            raise ValueError(f"{path}: [{name}] must be a table of keys; got {table!r}")
    return data


def replay_bench(
    folder: str | Path,
    bench_path: str | Path | None = None,
    overrides: list[str] | tuple[str, ...] = (),
    acceptance_path: str | Path | None = None,
) -> ReplayBench:
    """The bench a replay of ``folder`` runs on: ``bench_path`` (the user's BENCH), else the
    folder's ``bench.toml`` without the keys of :data:`USER_SIDE` (present: one warning; they take
    the shipped default's values); then ``acceptance_path`` (a TOML file of ``[acceptance]``
    keys), then ``overrides`` (``--set``). The criteria's source is the last file that set them.

    A missing folder, a missing bench file and a ``test_date`` that is not ISO 8601 raise
    :class:`ValueError` in one line; bad keys :class:`~avubench.bench.config.BenchError`."""
    from avubench.bench.config import DEFAULT_BENCH, BenchError, load_bench
    from avubench.bench.studies.acceptance import parse_test_date
    from avubench.bench.studies.replay import sha256_of

    src = Path(folder)
    if not src.is_dir():
        raise ValueError(f"{src}: no folder (give the launch folder: launch.csv, frames, bench.toml)")
    warnings: list[str] = []
    if bench_path is not None:
        bench, source = load_bench(bench_path), Path(bench_path)
    else:
        path = src / BENCH_TOML
        if not path.is_file():
            raise ValueError(f"{path}: no bench file (give BENCH, or put {BENCH_TOML} in the launch folder)")
        data = _toml_table(path, "bench file")
        ignored = [f"{s}.{k}" for s, keys in USER_SIDE.items() for k in data.get(s, {}) if k in keys]
        values = {
            f"{s}.{k}": v
            for s, table in data.items()
            for k, v in table.items()
            if k not in USER_SIDE.get(s, ())
        }
        try:
            bench = dataclasses.replace(load_bench().with_values(values), origin=str(path))
        except BenchError as e:
            raise BenchError(f"{path}: {e}") from None
        if ignored:
            warnings.append(
                f"{path}: {', '.join(ignored)} ignored: a launch folder does not set its own acceptance"
                " criteria or uncertainties (they come from BENCH, --acceptance FILE or --set;"
                " docs/REPLAY.md)"
            )
        source = DEFAULT_BENCH
    if acceptance_path is not None:
        source = Path(acceptance_path)
        data = _toml_table(source, "acceptance file")
        other = sorted(set(data) - set(USER_SIDE))
        if other:
            raise ValueError(
                f"{source}: an acceptance file holds [acceptance] only; it has [{'], ['.join(other)}]"
            )
        alien = [f"{s}.{k}" for s, table in data.items() for k in table if k not in USER_SIDE[s]]
        if alien:
            allowed = ", ".join(f"campaign.{k}" for k in USER_SIDE["campaign"])
            raise ValueError(
                f"{source}: {', '.join(alien)}: not a criterion or an uncertainty of the user's side"
                f" (an acceptance file holds [acceptance] and {allowed})"
            )
        bench = bench.with_values({f"{s}.{k}": v for s, table in data.items() for k, v in table.items()})
    bench = bench.with_overrides(list(overrides))
    parse_test_date(bench.acceptance.test_date)  # refused here, before any work

    def user_side(o: str) -> bool:
        section, _, rest = o.strip().partition(".")
        return section.strip() == "acceptance" or rest.split("=", 1)[0].strip() in USER_SIDE.get(
            section.strip(), ()
        )

    sets = [o for o in overrides if user_side(o)]
    return ReplayBench(
        bench, {"path": str(source), "sha256": sha256_of(source), "overrides": sets}, tuple(warnings)
    )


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
    frames of ``draws`` and ``out/bench.toml`` (:func:`stand_bench`, without acceptance criteria)."""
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
        tmp.write_text(_without_user_side(stand_bench(bench).to_toml()), encoding="utf-8")


def _without_user_side(text: str) -> str:
    """A resolved bench's TOML (:meth:`BenchConfig.to_toml`) without the keys of :data:`USER_SIDE`:
    a launch folder's bench.toml does not carry acceptance criteria."""
    section, kept = "", []
    for line in text.splitlines():
        if line.startswith("["):
            section = line.strip("[] ")
        elif line.split("=", 1)[0].strip() in USER_SIDE.get(section, ()):
            continue
        kept.append(line)
    return "\n".join(kept) + "\n"
