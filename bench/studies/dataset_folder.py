"""A dataset folder holds one plan, one run at a time, and no leftovers.

- **One plan.** ``plan.json`` stores the plan's fingerprint: the resolved bench, the frame count,
  a SHA-256 over every frame's spec (stem, bench values, target, offsets, seed), the avubench
  version and, where they are not the default ones, the files each frame is written as
  (``dataset --files``) and the store they are written to (``dataset --store zarr``). A run with
  another plan into the same folder (another ``--files`` or ``--store`` included) is refused with
  one line that names the difference, unless ``overwrite`` is asked for: then every frame file,
  the Zarr store, the manifest and its journal are removed first and the whole plan is rendered
  anew.
- **One run.** ``.avubench.lock`` holds the running process's host and pid. A second run into
  the folder is refused while that process lives; a lock left by a killed run (its process is
  gone) is taken over.
- **No leftovers.** Unfinished temporaries of :func:`avubench.bench.output.files.atomic_path`
  (a killed writer's) are removed when a run starts.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import os
import shutil
import socket
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from avubench import __version__
from avubench.bench.config import BenchConfig
from avubench.bench.output.files import remove_temporaries, write_json
from avubench.bench.output.frame_store import STORE_NAME

__all__ = [
    "JOURNAL_NAME", "LOCK_NAME", "PLAN_NAME", "DatasetError", "check_plan", "folder_lock", "lock_record",
    "plan_fingerprint",
]  # fmt: skip

PLAN_NAME = "plan.json"
LOCK_NAME = ".avubench.lock"
#: The rows of a Zarr set's finished frames, a line each, until a run's end writes the manifest
#: (:mod:`avubench.bench.studies.dataset_store`).
JOURNAL_NAME = "manifest.jsonl"
#: The files a frame of a set consists of, by their stem's pattern.
FRAME_PATTERNS = ("frame_*.exr", "frame_*.png", "frame_*.fits", "frame_*.json")


class DatasetError(RuntimeError):
    """A dataset run that could not complete; its message is one line."""


def plan_fingerprint(
    bench: BenchConfig,
    specs: Sequence[Any],
    suite: dict[str, Any] | None = None,
    files: Sequence[str] | None = None,
    store: str | None = None,
) -> dict[str, Any]:
    """What makes a plan: the resolved bench, the frames and a hash of their specs, the version,
    the benchmark suite it is (:mod:`avubench.bench.studies.suites`; ``None``: none), the files
    of each frame (:mod:`avubench.bench.output.frame_files`; ``None``: the default ones, recorded
    as nothing, so that a set from before ``files`` keeps its fingerprint) and the store they are
    written to (``"zarr"``: :mod:`avubench.bench.output.frame_store`; ``None``: files in the
    folder, recorded as nothing)."""
    h = hashlib.sha256()
    for s in specs:
        h.update(repr((s.stem, s.values, s.target_px, s.d_phi, s.d_psi, s.d_theta, s.seed)).encode())
    plan = {
        "schema": "avubench.plan/1",
        "avubench": __version__,
        "frames": len(specs),
        "specs_sha256": h.hexdigest(),
        "bench": bench.to_dict(),
    }
    if suite is not None:
        plan["suite"] = suite
    if files is not None:
        plan["files"] = list(files)
    if store is not None:
        plan["store"] = store
    return plan


def _difference(old: dict[str, Any], new: dict[str, Any]) -> str:
    """The first differences between two fingerprints, in words."""
    diffs = []
    if old.get("frames") != new["frames"]:
        diffs.append(f"frames {old.get('frames')} → {new['frames']}")
    ob, nb = old.get("bench", {}), new["bench"]
    for section, table in nb.items():
        for key, value in table.items():
            was = ob.get(section, {}).get(key)
            if was != value:
                diffs.append(f"{section}.{key} {was!r} → {value!r}")
    if old.get("suite") != new.get("suite"):
        diffs.append(f"suite {old.get('suite')} → {new.get('suite')}")
    if old.get("store") != new.get("store"):
        diffs.append(f"store {old.get('store') or 'folder'} → {new.get('store') or 'folder'}")
    if old.get("files") != new.get("files"):
        diffs.append(f"files {_files(old)} → {_files(new)}")
    if old.get("avubench") != new["avubench"]:
        diffs.append(f"avubench {old.get('avubench')} → {new['avubench']}")
    if not diffs:
        diffs.append("the frames' targets or seeds (--sampling, --seed or --sweep)")
    shown = ", ".join(diffs[:4]) + (f" and {len(diffs) - 4} more" if len(diffs) > 4 else "")
    return shown


def _files(plan: dict[str, Any]) -> str:
    """A plan's files, as ``--files`` takes them (``default`` where the plan records none)."""
    return ",".join(plan["files"]) if plan.get("files") else "default"


def check_plan(out: Path, fingerprint: dict[str, Any], overwrite: bool) -> None:
    """Refuse a plan other than the folder's, or (``overwrite``) clear the folder for it; then store it."""
    path = out / PLAN_NAME
    old = None
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            old = {}
    elif any(out.glob("frame_*.json")):
        old = {}  # frames of a set from before plans were stored: their plan is unknown
    if old is not None and old != fingerprint:
        if not overwrite:
            what = _difference(old, fingerprint) if old else "its plan is not recorded"
            raise DatasetError(
                f"{out} holds another dataset ({what}); use --overwrite to render this plan anew there,"
                " or another --out"
            )
        for pattern in FRAME_PATTERNS:
            for p in out.glob(pattern):
                p.unlink()
        shutil.rmtree(out / STORE_NAME, ignore_errors=True)
        for name in ("manifest.parquet", JOURNAL_NAME):
            with contextlib.suppress(FileNotFoundError):
                (out / name).unlink()
    write_json(path, fingerprint)


def _process_start(pid: int) -> str | None:
    """``"BOOT_ID:TICKS"``: the boot and the start time (clock ticks after boot) of process ``pid``,
    from ``/proc``; ``None`` where there is no ``/proc`` or no such process."""
    try:
        boot = Path("/proc/sys/kernel/random/boot_id").read_text().strip()
        stat = Path(f"/proc/{pid}/stat").read_text()
        return f"{boot}:{stat[stat.rindex(')') + 2 :].split()[19]}"
    except (OSError, ValueError, IndexError):
        return None


def lock_record(pid: int) -> dict[str, Any]:
    """What a run's lock holds: host, pid, since, and the process's start (:func:`_process_start`)."""
    return {"host": socket.gethostname(), "pid": pid, "since": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "start": _process_start(pid)}  # fmt: skip


def _same_run(held: dict[str, Any], pid: int) -> bool:
    """Whether the live process ``pid`` is the run that wrote the lock ``held``."""
    start, now = held.get("start"), _process_start(pid)
    if start and now:
        return bool(start == now)
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode("utf-8", "replace").split("\0")
    except OSError:
        return True  # nothing to tell by: the lock stands
    return _is_avubench(argv)


def _is_avubench(argv: list[str]) -> bool:
    """Whether a command line runs avubench: its console script (``…/avubench``) or ``python -m
    avubench``. Not a word anywhere in it: the interpreter's own path may hold "avubench" (a
    checkout's ``.venv``) for any Python process."""
    if any(Path(a).name == "avubench" for a in argv[:2]):
        return True
    return any(a == "-m" and b.split(".")[0] == "avubench" for a, b in itertools.pairwise(argv))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold ``out``'s lock for the run; refuse one another live run holds; take a stale one.

    The lock records the host, the process id and that process's start (boot id and start time,
    from ``/proc``). A lock is stale when its process is gone, or when the process now at that id
    started at another time (the id was reused: after a reboot, in a container) or, for a lock
    without a start time, is no avubench (``/proc/PID/cmdline``): a stale lock whose id is alive
    is taken over with one warning on stderr."""
    path = out / LOCK_NAME
    me = lock_record(os.getpid())
    for _ in range(2):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                held = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                held = {}
            held = held if isinstance(held, dict) else {}
            pid = held.get("pid")
            here = held.get("host") == me["host"]
            if here and isinstance(pid, int) and _alive(pid):
                if _same_run(held, pid):
                    raise DatasetError(
                        f"{out} is being written by another avubench run (pid {pid}, since"
                        f" {held.get('since', '?')}); wait for it to end, or use another --out"
                    ) from None
                print(
                    f"avubench: warning: {path}: taking over a stale lock (pid {pid} is alive but is not"
                    " the avubench run that wrote it)",
                    file=sys.stderr,
                )
            elif held.get("host") not in (None, me["host"]):
                raise DatasetError(
                    f"{out} is locked by a run on {held['host']} (pid {pid}); if that run has"
                    f" ended, remove {path}"
                ) from None
            path.unlink(missing_ok=True)  # a killed run's lock: taken over
            continue
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(me, f)
        break
    else:  # pragma: no cover - another process took the stale lock between our two tries
        raise DatasetError(f"{out} is being written by another avubench run; use another --out")
    try:
        remove_temporaries(out)
        yield
    finally:
        path.unlink(missing_ok=True)
