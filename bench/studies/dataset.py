"""Synthetic datasets at scale: many frames with exact ground truth, rendered on Dask.

``avubench dataset [BENCH] --frames N --out DIR [--seed S] [--workers K | --scheduler ADDRESS]
[--sampling grid|random|lhs|edge] [--suite NAME] [--sweep key=start:stop:n] [--files KEY,…]
[--store folder|zarr]``

Plan: the spots are placed over the field (a grid, uniform random, or a Latin hypercube, 10 %
in from the edges; ``edge``: uniform random on the lit field's rim, where the pupil lets under
:data:`EDGE_MAX_FRACTION` of the beam back, or with ``--dark-frames`` in the window's outer band,
a tenth of its width and height deep) by turning the gimbals φ, ψ off the bench's attitude until the analytic
spot lands on each target; each ``--sweep`` multiplies the plan by its values of a bench key.
Each frame gets its own seed, drawn from ``(seed, index)``.

Run: each frame is one task on a dask.distributed cluster (a local one of ``--workers``
processes by default, or the one at ``--scheduler``). A task receives plain data (the bench
as TOML text, the frame's overrides, offsets and seed), builds its own scene, and writes its
files atomically (:mod:`bench.render_job`): nothing from Mitsuba is pickled, and a frame
depends on nothing but its plan, so the same seed gives byte-identical frames whatever the
worker count. A frame whose record (written last) is already there is not rendered again, so
a rerun after a kill completes the set; a crashed worker's frames are retried. The folder holds
one plan and one run at a time (:mod:`avubench.bench.studies.dataset_folder`).

The set: per frame the files of ``files`` (:mod:`avubench.bench.output.frame_files`; by default
the irradiance EXR, the DN frame as 16-bit PNG and float32 EXR, a PNG preview and the JSON record,
and where asked the DN frame as 16-bit FITS); ``manifest.parquet`` with one row per frame (the
truth, and ``<key>_path``, ``<key>_sha256`` of each file the set has: its columns say which);
``bench.toml``, the fully resolved bench; ``versions.json``, the packages and machine. Another
``files`` is another plan (:func:`~avubench.bench.studies.dataset_folder.plan_fingerprint`).

``store="zarr"`` (``--store zarr``): no per-frame files; each frame is a chunk of one Zarr store's
arrays (:mod:`avubench.bench.output.frame_store`: the DN, and the irradiance where asked), written by
its task (:func:`store_task`), and the manifest's row its truth and its chunks' hashes; a killed
run resumes from the journal of rows (:mod:`avubench.bench.studies.dataset_store`). Another store
is another plan.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.bench.config import BenchConfig, BenchError, bench_from_toml, format_override
from avubench.bench.limits import LIMITS, check_count
from avubench.bench.output.files import atomic_path, ensure_dir, sha256_file, write_files, write_json
from avubench.bench.output.folders import claim_folder
from avubench.bench.output.frame_files import DEFAULT_FILES, FRAME_FILES, check_files
from avubench.bench.output.frame_store import (
    DEFAULT_STORE_FILES,
    STORE_FILES,
    STORE_NAME,
    StoreError,
    check_store_files,
    frame_sha256,
    read_frame,
    write_frame,
)
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.samplings import SAMPLINGS
from avubench.bench.studies.cluster import dask_cluster, first_line, worker_setup
from avubench.bench.studies.dataset_folder import DatasetError, check_plan, folder_lock, plan_fingerprint
from avubench.bench.studies.dataset_store import Journal, prepare_store
from avubench.optics.forward import predict_spot, spot_response
from avubench.scenes.lit import LitField, lit_field

__all__ = [
    "LIT_MIN_FRACTION",
    "MAX_FRAMES",
    "MAX_SEED",
    "SAMPLINGS",
    "STORES",
    "DatasetError",
    "DatasetSummary",
    "FrameSpec",
    "disk_estimate_bytes",
    "frame_seeds",
    "offsets_for_spot",
    "parse_sweep",
    "plan_frames",
    "render_task",
    "run_dataset",
    "store_task",
]


#: ``edge`` sampling's rim of the lit field: where under this share of the beam comes back.
EDGE_MAX_FRACTION = 0.3
#: The most frames a set may hold (all sweep combinations together).
MAX_FRAMES = LIMITS["frames"]
#: The largest seed a plan takes (:func:`frame_seeds`).
MAX_SEED = (1 << 63) - 1
#: The share of the beam that must come back for a spot position to count as lit.
LIT_MIN_FRACTION = 0.1
#: Where a set's frames go: files in its folder (the default), or one Zarr store.
STORES = ("folder", "zarr")


@dataclass(frozen=True)
class DatasetSummary(Result):
    """What a dataset run did: its folder, frames in the set, rendered now and resumed, seconds,
    and where its frames are (``store``: ``"folder"``, files; ``"zarr"``, one Zarr store).

    Its product is the folder itself, written as the frames finish: ``save`` writes nothing more
    (:meth:`files` is empty)."""

    out_dir: str
    frames: int
    rendered: int
    resumed: int
    seconds: float
    workers: int | None
    scheduler: str | None
    store: str = "folder"

    def tables(self) -> list[Table]:
        """The run as a key–value table (what ``avubench dataset`` prints)."""
        rows = [(k, v) for k, v in self.to_json().items() if k != "out_dir"]
        return [Table.of(f"dataset in {self.out_dir}", ("quantity", "value"), rows)]

    def files(self) -> dict[str, Any]:
        """Nothing: the dataset's folder is its product, written by :func:`run_dataset`."""
        return {}

    def save(self, folder: str | Path | Any = None, overwrite: bool = False) -> Path:
        """Nothing to write (:meth:`files`): the dataset's folder, built by :func:`run_dataset`."""
        return Path(self.out_dir)


@dataclass(frozen=True)
class FrameSpec:
    """One planned frame: its bench overrides, target spot (px), gimbal offsets (rad) and seed.

    ``d_phi, d_psi, d_theta``: the platform's true angles minus the bench's attitude (rad);
    ``None`` for φ, ψ: the worker finds those that put the analytic spot on ``target_px``.
    ``readings_deg``: the angle sensors' readings, when they differ from the truth (campaign
    frames); ``info``: the frame's place in a launch, as (name, value) pairs.
    """

    index: int
    stem: str
    values: tuple[tuple[str, Any], ...]
    target_px: tuple[float, float]
    d_phi: float | None
    d_psi: float | None
    seed: int
    d_theta: float = 0.0
    readings_deg: tuple[float, float, float] | None = None
    info: tuple[tuple[str, float], ...] = ()


def parse_sweep(text: str) -> tuple[str, list[float]]:
    """``section.key=start:stop:n`` → (key, n evenly spaced values from start to stop), n ≤ 10⁷."""
    try:
        key, rng = text.split("=", 1)
        start, stop, n = rng.split(":")
        count = int(n)
        first, last = float(start), float(stop)
    except ValueError:
        raise BenchError(
            f"--sweep {text!r}: expected section.key=start:stop:n, e.g. camera.defocus_um=0:40:5"
        ) from None
    if count < 1:
        raise BenchError(f"--sweep {text!r}: n must be at least 1")
    if count > MAX_FRAMES:
        raise BenchError(
            f"--sweep {text!r}: n = {count} is more than the {MAX_FRAMES:,} frames a set may hold"
        )
    values = np.linspace(first, last, count) if count > 1 else np.array([first])
    return key.strip(), [float(v) for v in values]


def _window(bench: BenchConfig) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The field spots are placed in: ``(lo, span)`` px, 10 % in from the CCD's edges."""
    w, h = bench.camera.width_px, bench.camera.height_px
    return np.array([0.1 * (w - 1), 0.1 * (h - 1)]), np.array([0.8 * (w - 1), 0.8 * (h - 1)])


def _grid(lo: NDArray[np.float64], span: NDArray[np.float64], k: int) -> NDArray[np.float64]:
    """A k × k grid over the window, row by row (k = 1: its centre)."""
    u = np.linspace(0.0, 1.0, k) if k > 1 else np.array([0.5])
    gx, gy = np.meshgrid(lo[0] + u * span[0], lo[1] + u * span[1])
    return np.column_stack([gx.ravel(), gy.ravel()])


def _targets(
    bench: BenchConfig, n: int, sampling: str, seed: int, lit: LitField | None = None
) -> list[tuple[float, float]]:
    """``n`` spot positions (px) over the window; with ``lit``, only where the spot is lit.

    A grid has exactly ``n`` points: a square grid over the window fine enough to have ``n`` of
    its points lit, those nearest the lit field's centre kept where it has more (the whole grid
    when the window is lit and ``n`` is a square). Random and Latin-hypercube points outside the lit
    field are dropped and more are drawn.
    """
    lo, span = _window(bench)

    def keep(pts: NDArray[np.float64]) -> NDArray[np.float64]:
        """The points lit enough; for ``edge``, only those on the lit field's rim."""
        if lit is None:
            return pts
        f = lit.at(pts[:, 0], pts[:, 1])
        ok = f >= LIT_MIN_FRACTION
        if sampling == "edge":
            ok &= f < EDGE_MAX_FRACTION
        return pts[ok]

    if sampling == "grid":
        k = math.ceil(math.sqrt(n))
        while len(kept := keep(_grid(lo, span, k))) < n:
            # The lit share of the window sets the next size to try; a step of one at the end.
            k = max(k + 1, math.ceil(k * math.sqrt(n / max(len(kept), 1)) * 0.99))
            if k * k > 10 * MAX_FRAMES:
                why = f"the lit field is too small for a grid of {n} spots"
                raise BenchError(f"{why}; use --sampling random, or --dark-frames")
        if len(kept) > n:  # the n nearest the lit field's centre, in row order
            centre = kept.mean(axis=0)
            near = np.sort(np.argsort(np.hypot(*(kept - centre).T), kind="stable")[:n])
            kept = kept[near]
        pts = kept
    elif sampling in ("random", "lhs", "edge"):
        rng = np.random.default_rng([seed, {"random": 1, "lhs": 2, "edge": 3}[sampling]])
        found: list[NDArray[np.float64]] = []
        got, m, draws = 0, n, 0
        while got < n:
            if sampling in ("random", "edge"):
                u = rng.uniform(size=(m, 2))
                if sampling == "edge" and lit is None:  # the window's outer band
                    u = u[np.any(np.abs(u - 0.5) > 0.4, axis=1)]
            else:  # a Latin hypercube: one point in each of m rows and each of m columns
                u = (np.column_stack([rng.permutation(m), rng.permutation(m)]) + rng.uniform(size=(m, 2))) / m
            found.append(keep(lo + u * span))
            got += len(found[-1])
            m = max(16, 2 * (n - got))
            draws += 1
            if draws > 10_000:
                raise BenchError(f"the lit field is too small for {n} {sampling} spots; use --dark-frames")
        pts = np.concatenate(found)[:n]
    else:
        raise BenchError(f"--sampling must be one of {', '.join(SAMPLINGS)}; got {sampling!r}")
    return list(zip(pts[:, 0].tolist(), pts[:, 1].tolist(), strict=True))


def _lit(bench: BenchConfig, cache: dict[Any, LitField]) -> LitField:
    """The bench's lit field over the window (:func:`avubench.scenes.lit.lit_field`), refused
    with one line where no spot position gets enough light back."""
    inst = bench.instrument()
    key = (inst.geometry, inst.gimbal, inst.camera, inst.entrance_pupil_m, inst.mirror, inst.effects,
           inst.source.reticle)  # fmt: skip
    if key not in cache:
        lo, span = _window(bench)
        cache[key] = lit_field(inst, (lo[0], lo[1], lo[0] + span[0], lo[1] + span[1]))
        if cache[key].fraction.max() < LIT_MIN_FRACTION:
            raise BenchError(
                f"no spot position on the CCD gets {LIT_MIN_FRACTION:.0%} of the beam back past the mirror"
                " and the pupil; --dark-frames renders the dark frames anyway"
            )
    return cache[key]


def offsets_for_spot(bench: BenchConfig, target_px: tuple[float, float]) -> tuple[float, float]:
    """Offsets (rad) of φ, ψ from the bench's attitude that put the analytic spot on ``target_px``."""
    geom, cam, ret, g0 = bench.geometry(), bench.camera_model(), bench.reticle_m(), bench.gimbal_angles()
    d = np.zeros(2)
    for _ in range(30):
        s, J = spot_response(geom, g0, cam, ret, (float(d[0]), float(d[1])))
        r = s - np.asarray(target_px)
        if np.max(np.abs(r)) < 1e-9:
            break
        d = d - np.linalg.solve(J, r)
    return float(d[0]), float(d[1])


def _campaign_frames(
    bench: BenchConfig, frames: int, combo: tuple[tuple[str, Any], ...], first: int
) -> list[FrameSpec]:
    """The first ``frames`` frames of the bench's launches (:mod:`bench.launch`), as specs."""
    from avubench.bench.studies.launch import plan_launch, truth_values
    from avubench.optics.units import to_deg

    per_launch = bench.campaign.segments * bench.campaign.frames_per_segment
    draws = [d for k in range(math.ceil(frames / per_launch)) for d in plan_launch(bench, k)][:frames]
    g0, cam = bench.gimbal_angles(), bench.camera_model()
    specs = []
    for i, d in enumerate(draws, start=first):
        values = truth_values(bench, d)
        tb = bench.with_values(values)
        spot = predict_spot(tb.geometry(), d.true_gimbal, cam, tb.reticle_m()).spot_px
        r = d.readings
        t = d.true_gimbal
        specs.append(
            FrameSpec(
                index=i,
                stem=f"frame_{i:06d}",
                values=(*combo, *values.items()),
                target_px=spot,
                d_phi=t.phi - g0.phi,
                d_psi=t.psi - g0.psi,
                seed=d.seed,
                d_theta=t.theta - g0.theta,
                readings_deg=(to_deg(r.phi), to_deg(r.psi), to_deg(r.theta)),
                info=(
                    ("launch", d.launch),
                    ("segment", d.segment),
                    ("frame_in_segment", d.frame),
                    ("t_s", d.t_s),
                ),
            )
        )
    return specs


def plan_frames(
    bench: BenchConfig,
    frames: int,
    sampling: str = "grid",
    seed: int | None = None,
    sweeps: list[str] | None = None,
    dark_frames: bool = False,
) -> list[FrameSpec]:
    """The frames of a set: ``frames`` spot positions for each combination of the sweeps' values.

    The spots are where the returned beam is lit (at least :data:`LIT_MIN_FRACTION` of it back)
    unless ``dark_frames``. ``campaign`` takes the frames of the paper's launch protocol instead
    (``[campaign]``), their seeds the launches' (``campaign.seed``): a ``seed`` beside it, which
    would change nothing, is refused. ``seed``: the plan's and its frames' (default 1).
    """
    check_count("frames", frames)
    if sampling == "campaign" and seed is not None:
        raise BenchError(
            f"--sampling campaign draws its frames from the bench's launches, whose seed is campaign.seed "
            f"({bench.campaign.seed}): give --set campaign.seed=S rather than --seed"
        )
    seed = 1 if seed is None else seed
    frame_seeds(seed, 0)  # a seed out of range: refused before any work
    parsed = [parse_sweep(s) for s in (sweeps or [])]
    total = frames * math.prod(len(vals) for _, vals in parsed)
    if total > MAX_FRAMES:
        raise BenchError(
            f"the plan has {total:,} frames ({frames:,} × the sweeps' values); a set may hold {MAX_FRAMES:,}"
        )
    combos = list(itertools.product(*[[(k, v) for v in vals] for k, vals in parsed])) or [()]
    seeds = frame_seeds(seed, total)
    lit_cache: dict[Any, LitField] = {}
    specs: list[FrameSpec] = []
    for combo in combos:
        b = bench.with_values(dict(combo))  # validates each swept key and value
        if sampling == "campaign":
            specs += _campaign_frames(b, frames, combo, len(specs))
            continue
        first = len(specs)
        lit = None if dark_frames else _lit(b, lit_cache)
        for k, target in enumerate(_targets(b, frames, sampling, seed, lit)):
            i = first + k  # the gimbal offsets are found by the frame's worker (FrameSpec)
            specs.append(FrameSpec(i, f"frame_{i:06d}", tuple(combo), target, None, None, int(seeds[i])))
    return specs


def disk_estimate_bytes(
    bench: BenchConfig, frames: int, files: str | Sequence[str] = DEFAULT_FILES, store: str = "folder"
) -> int:
    """At most how many bytes ``frames`` frames of ``files`` take: per frame each image file's pixels
    uncompressed (float32 EXR: 4 bytes a pixel; 16-bit PNG and FITS: 2) and 20 kB for the preview,
    the record and the headers; in a Zarr ``store``, each array's pixels uncompressed (uint16 DN: 2,
    float32 irradiance: 4) and 2 kB for the frame's manifest row."""
    if store == "zarr":
        per_px, extra = sum(STORE_FILES[k].bytes_per_px for k in check_store_files(files)), 2_000
    else:
        per_px, extra = sum(FRAME_FILES[k].bytes_per_px for k in check_files(files)), 20_000
    return frames * (bench.camera.width_px * bench.camera.height_px * per_px + extra)


def frame_seeds(seed: int, n: int) -> NDArray[np.int64]:
    """The seeds of frames 0 … n − 1 of a plan of seed ``seed``: SplitMix64 of ``(key, index)``, 31 bits.

    The key is ``seed << 32`` for a seed under 2³² (the frames of those seeds are what they always
    were) and, for 2³² ≤ seed < 2⁶³, 64 bits of :class:`numpy.random.SeedSequence` of the whole
    seed, so that seeds which agree in their low 32 bits (1 and 4294967297) give other frames; a
    seed outside 0 … 2⁶³ − 1 is refused in one line. Each frame's seed depends on its index alone,
    not on the plan's size, so a larger set of the same seed begins with the same frames.
    """
    if not 0 <= seed <= MAX_SEED:
        raise BenchError(f"--seed {seed}: a seed is an integer from 0 to 2⁶³ − 1 ({MAX_SEED})")
    if seed < 1 << 32:
        key = np.uint64(seed) << np.uint64(32)
    else:
        key = np.random.SeedSequence(seed).generate_state(1, np.uint64)[0]
    with np.errstate(over="ignore"):
        z = key + np.arange(n, dtype=np.uint64) + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    return (z & np.uint64(0x7FFFFFFF)).astype(np.int64)


def _row(
    spec: FrameSpec, record: dict[str, Any], files: dict[str, tuple[str, str]], timing: dict[str, float]
) -> dict[str, Any]:
    """Frame ``spec``'s manifest row: its plan, ``<key>_path`` and ``<key>_sha256`` of each of its
    ``files`` (key → (path in the set, SHA-256)), its truth ``record``'s fields and ``timing`` (s)."""
    row: dict[str, Any] = {
        "index": spec.index,
        "stem": spec.stem,
        "seed": spec.seed,
        # The frame's bench values as ``section.key=value`` text, as --set reads them.
        "overrides": json.dumps([format_override(k, v) for k, v in spec.values]),
        "target_x_px": spec.target_px[0],
        "target_y_px": spec.target_px[1],
    }
    for key, (name, digest) in files.items():  # the frame's files, in the record's order
        row[f"{key}_path"] = name
        row[f"{key}_sha256"] = digest
    for k, v in record["truth"].items():
        row[k] = json.dumps(v) if isinstance(v, list) else v
    if spec.readings_deg is not None:
        row |= dict(
            zip(("reading_phi_deg", "reading_psi_deg", "reading_theta_deg"), spec.readings_deg, strict=True)
        )
    row |= dict(spec.info)
    row["spot_mean_electrons_e"] = record["sensor"]["spot_mean_electrons_e"]
    row.update({f"time_{k}": v for k, v in timing.items()})
    return row


def _file_hashes(out: Path, names: dict[str, str]) -> dict[str, tuple[str, str]]:
    """Each of a frame's files (key → name in ``out``) with the SHA-256 of its bytes."""
    return {key: (name, sha256_file(out / name)) for key, name in names.items()}


@functools.lru_cache(maxsize=4)
def _set_bench(bench_toml: str) -> BenchConfig:
    """The set's bench, parsed once per worker process (a frame adds only its own values)."""
    return bench_from_toml(bench_toml, "dataset")


def _render_frame(bench_toml: str, spec: FrameSpec, files: Sequence[str]) -> Any:
    """Frame ``spec`` rendered and read out (a :class:`~avubench.bench.studies.render_job.RenderResult`
    of ``files``): its bench, the gimbal offsets that put its spot on target, its seed."""
    from avubench.bench.studies.render_job import run_render

    bench = _set_bench(bench_toml)
    bench = bench.with_values(dict(spec.values)) if spec.values else bench
    d_phi, d_psi = (
        (spec.d_phi, spec.d_psi) if spec.d_phi is not None else offsets_for_spot(bench, spec.target_px)
    )
    g = bench.gimbal_angles().offset(d_phi, d_psi, spec.d_theta)
    return run_render(bench, spec.stem, gimbal=g, files=files, seed=spec.seed)


def render_task(
    bench_toml: str, spec: FrameSpec, out_dir: str, threads: int = 0, files: tuple[str, ...] = DEFAULT_FILES
) -> dict[str, Any]:
    """Render and write one frame (in a worker) as ``files`` (keys of
    :data:`~avubench.bench.output.frame_files.FRAME_FILES`, the record among them): its manifest
    row. Plain data in, plain data out."""
    worker_setup(threads)  # first: the LLVM path, one BLAS thread, the worker's drjit threads

    out = Path(out_dir)
    record_path = out / f"{spec.stem}.json"
    if record_path.exists():  # written last: the frame is complete ...
        record = json.loads(record_path.read_text(encoding="utf-8"))
        same_plan = record.get("render", {}).get("seed") == spec.seed  # ... and of this plan
        names = record.get("files", {})
        if same_plan and set(names) == set(files) and all((out / n).exists() for n in names.values()):
            return _row(spec, record, _file_hashes(out, names), {"resumed": 1.0})
    t0 = time.perf_counter()
    rec = _render_frame(bench_toml, spec, files)
    t_write = time.perf_counter()
    write_files(out, rec.files())  # in place, the record JSON last: a frame with one is complete
    timing = {**rec.timing, "write_s": time.perf_counter() - t_write}
    timing |= {"task_s": time.perf_counter() - t0, "resumed": 0.0}
    return _row(spec, rec.record(), _file_hashes(out, rec.file_names), timing)


def store_task(
    bench_toml: str,
    spec: FrameSpec,
    out_dir: str,
    threads: int = 0,
    files: tuple[str, ...] = DEFAULT_STORE_FILES,
    done: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Render one frame (in a worker) into its chunks of the set's Zarr store, one for each of
    ``files`` (keys of :data:`~avubench.bench.output.frame_store.STORE_FILES`): its manifest row,
    with the chunks' hashes, returned once their writes have. ``done``: the frame's row from an
    earlier run (:class:`~avubench.bench.studies.dataset_store.Journal`); where each of its chunks
    still has the row's hash, the frame is not rendered again. Plain data in, plain data out."""
    worker_setup(threads)
    out = Path(out_dir)
    if done is not None and done.get("seed") == spec.seed and _chunks_intact(out, spec.index, files, done):
        return {k: v for k, v in done.items() if not k.startswith("time_")} | {"time_resumed": 1.0}
    t0 = time.perf_counter()
    rec = _render_frame(bench_toml, spec, ("record_json",))  # its record: the row; no file is written
    t_write = time.perf_counter()
    path = f"{STORE_NAME}/"
    hashes = {
        k: (path + STORE_FILES[k].name, write_frame(out, k, spec.index, STORE_FILES[k].content(rec)))
        for k in files
    }
    timing = {**rec.timing, "write_s": time.perf_counter() - t_write}
    timing |= {"task_s": time.perf_counter() - t0, "resumed": 0.0}
    row = _row(spec, rec.record(), hashes, timing)
    # The records a set of files keeps in each frame's JSON, whole, beside the truth's columns.
    return row | {"render_json": json.dumps(rec.render), "sensor_json": json.dumps(rec.sensor)}


def _chunks_intact(out: Path, index: int, files: Sequence[str], row: dict[str, Any]) -> bool:
    """Whether frame ``index``'s chunk of each of ``files`` holds the pixels ``row`` has the hash of."""
    for k in files:
        try:
            pixels = read_frame(out, k, index)
        except StoreError:
            return False
        if frame_sha256(pixels, k) != row.get(f"{k}_sha256"):
            return False
    return True


def _versions() -> dict[str, Any]:
    from importlib.metadata import PackageNotFoundError, version

    from avubench.bench.output.machine import machine_description

    out: dict[str, Any] = {"machine": machine_description()}
    for pkg in ("avubench", "numpy", "scipy", "mitsuba", "drjit", "opencv-contrib-python-headless",
                "OpenEXR", "dask", "distributed", "pyarrow"):  # fmt: skip
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def write_manifest(rows: list[dict[str, Any]], path: Path) -> None:
    """The rows as a Parquet table, sorted by frame index, written atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(sorted(rows, key=lambda r: r["index"]))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def run_dataset(
    bench: BenchConfig,
    out_dir: str | Path,
    specs: list[FrameSpec],
    workers: int = 2,
    scheduler: str | None = None,
    task: Callable[..., dict[str, Any]] | None = None,
    retries: int = 2,
    progress: Progress | None = None,
    overwrite: bool = False,
    connect_timeout_s: float | None = None,
    suite: dict[str, Any] | None = None,
    llvm_threads: int | None = None,
    files: str | Sequence[str] | None = None,
    store: str = "folder",
) -> DatasetSummary:
    """Render ``specs`` into ``out_dir`` on Dask and write the set's files; a summary.

    The cluster is reached first: a scheduler that does not answer as Dask within
    ``connect_timeout_s`` (default 15 s, :mod:`bench.studies.cluster`) ends the run with one line
    before anything is written. The folder holds one plan and one run at a time
    (:mod:`avubench.bench.studies.dataset_folder`): another plan is refused unless ``overwrite``.
    Interrupted (Ctrl-C), the run cancels its frames, writes the manifest of those done and
    raises ``KeyboardInterrupt``; the workers ignore the signal and print nothing.
    ``progress`` hears of each finished frame, stage ``"dataset"``. ``suite``: the benchmark suite
    the plan is (:meth:`avubench.bench.studies.suites.Suite.tag`), recorded in ``plan.json``.
    ``llvm_threads``: drjit's threads in each worker (default: the cores shared out among the
    local workers; on a scheduler's, each machine's cores over the Dask threads on it).
    ``store``: ``"folder"`` (each frame its files) or ``"zarr"`` (every frame a chunk of one Zarr
    store's arrays, :mod:`avubench.bench.studies.dataset_store`). ``files``: each frame's files
    (:func:`~avubench.bench.output.frame_files.check_files`; default
    :data:`~avubench.bench.output.frame_files.DEFAULT_FILES`), or in a Zarr store its arrays
    (:func:`~avubench.bench.output.frame_store.check_store_files`; default
    :data:`~avubench.bench.output.frame_store.DEFAULT_STORE_FILES`), refused in one line before
    anything is done; ``task`` (default :func:`render_task`, or :func:`store_task` for a store) is
    called with them as ``files=``. Another ``files`` or ``store`` into a folder is another plan.
    """
    from avubench.scenes.variant import configure_llvm

    if store not in STORES:
        raise DatasetError(f"store must be one of {', '.join(STORES)}; got {store!r}")
    zarr = store == "zarr"
    if zarr:
        keys = check_store_files(DEFAULT_STORE_FILES if files is None else files)
        own_files: tuple[str, ...] | None = keys  # a store's plan always says its arrays
    else:
        keys = check_files(DEFAULT_FILES if files is None else files)
        own_files = None if keys == DEFAULT_FILES else keys  # the default: as plans before --files
    task = task or (store_task if zarr else render_task)
    configure_llvm()  # before any worker starts: they inherit DRJIT_LIBLLVM_PATH
    with dask_cluster(workers, scheduler, connect_timeout_s, DatasetError) as (client, threads):
        threads = threads if llvm_threads is None else llvm_threads
        out = ensure_dir(out_dir)
        with folder_lock(out):
            claim_folder(out, "dataset", overwrite)  # a folder of another kind is refused
            fingerprint = plan_fingerprint(bench, specs, suite, own_files, "zarr" if zarr else None)
            check_plan(out, fingerprint, overwrite)
            journal = None
            if zarr:
                prepare_store(out, bench, specs, keys)
                journal = Journal(out)
            with atomic_path(out / "bench.toml") as tmp:
                tmp.write_text(bench.to_toml(), encoding="utf-8")
            write_json(out / "versions.json", _versions())
            t0 = time.perf_counter()
            each = functools.partial(task, files=keys)
            rows = _render_all(client, threads, bench.to_toml(), out, specs, each, retries, progress, journal)
            seconds = time.perf_counter() - t0
    resumed = sum(int(r.get("time_resumed", 0.0)) for r in rows)
    return DatasetSummary(
        out_dir=str(out),
        frames=len(rows),
        rendered=len(rows) - resumed,
        resumed=resumed,
        seconds=seconds,
        workers=workers if not scheduler else None,
        scheduler=scheduler,
        store=store,
    )


def _render_all(
    client: Any,
    threads: int,
    text: str,
    out: Path,
    specs: list[FrameSpec],
    task: Callable[..., dict[str, Any]],
    retries: int,
    progress: Progress | None,
    journal: Journal | None = None,
) -> list[dict[str, Any]]:
    """Every frame's manifest row, as the tasks finish; the manifest is written whatever happens.
    With a ``journal`` (a Zarr store's), each task gets its frame's row of an earlier run as
    ``done=``, each row is journalled as it comes, and the manifest holds every row the journal
    knows."""
    from dask.distributed import as_completed

    def submit(s: FrameSpec) -> Any:
        more = {} if journal is None else {"done": journal.known(s.index)}
        return client.submit(task, text, s, str(out), threads, **more, retries=retries, pure=False)

    rows: list[dict[str, Any]] = []
    futures = [submit(s) for s in specs]
    step = counter(progress, "dataset", len(futures))
    try:
        for fut in as_completed(futures):
            try:
                rows.append(fut.result())
            except Exception as e:  # a frame failed even after its retries
                raise DatasetError(
                    f"a frame failed after {retries} retries ({type(e).__name__}: {first_line(e)}); "
                    f"{len(rows)} frames are complete in {out}, and a rerun completes the set"
                ) from None
            if journal is not None:
                journal.add(rows[-1])
            step()
    finally:  # done, failed or interrupted: what is done is in the manifest
        for f in futures:
            f.cancel()
        try:
            if journal is None:
                write_manifest(rows, out / "manifest.parquet")
            else:
                journal.close(write_manifest)
        except OSError as e:  # a full disk: the frames are whole (each record last), the manifest is not
            raise DatasetError(
                f"could not write the manifest of {out} ({e.strerror or first_line(e)}): its {len(rows)} "
                "frames done are kept; make room and rerun the same command, which resumes them and writes it"
            ) from None
    return rows
