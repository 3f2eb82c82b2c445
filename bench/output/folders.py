"""A result's folder holds one kind of result, whole: its marker, its temporary sibling, its swap.

- **One kind.** Every folder a result is saved into carries :data:`MARKER` (``.avubench.json``):
  ``{"kind": "campaign", "version": …, "written": ISO 8601 UTC, "files": {name: {"size": bytes,
  "sha256": …}}}``. A folder that holds another kind (or files no avubench marked) is refused in
  one line unless ``overwrite`` is asked for (the CLI's ``--overwrite``); an empty or absent
  folder takes any kind. A folder of a dataset from before markers (its ``plan.json`` or
  ``frame_*.json``) counts as a dataset.
- **Whole.** A result set is written into a temporary sibling (``.NAME.avustage-PID-XXXX``) and,
  only once every file is there and complete, swapped in for the folder (one atomic exchange
  where Linux offers ``renameat2``; else two renames); the old contents then go. A rerun thus
  replaces the whole set (stale frames, ``launch.csv`` or plots of an earlier run go with it),
  and an interrupted or failed run leaves the old result intact and no mix. A sibling left by a
  killed run (its process gone) is removed when the next result is saved beside it.
- **Complete.** Before the swap each file is checked: a file of known content has its size; a
  PDF ends with ``%%EOF``, a PNG with its ``IEND`` chunk, a Parquet file with ``PAR1``, a JSON
  file parses, an EXR starts with its magic number. The marker then records each file's size
  and SHA-256.

A dataset's folder is built frame by frame and resumed (:mod:`avubench.bench.studies.dataset`):
it is checked and marked (:func:`claim_folder`) but not swapped.
"""

from __future__ import annotations

import ctypes
import datetime
import json
import os
import secrets
import shutil
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from avubench import __version__
from avubench.bench.output.files import OutputError, atomic_path, ensure_dir, sha256_file, write_files

__all__ = [
    "MARKER", "ResultFolder", "check_complete", "check_folder", "claim_folder", "folder_kind", "read_marker",
    "write_result_set",
]  # fmt: skip

#: The marker's name, in every result folder.
MARKER = ".avubench.json"
_STAGE_MARK = ".avustage-"
#: Files that mark a dataset written before markers were.
_LEGACY_DATASET = ("plan.json", "frame_*.json")


def read_marker(folder: str | Path) -> dict[str, Any] | None:
    """The marker of ``folder`` (a dict), or ``None`` where it has none (or none that parses)."""
    try:
        data = json.loads((Path(folder) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and isinstance(data.get("kind"), str) else None


def folder_kind(folder: str | Path, ignore: Iterable[str] = ()) -> str | None:
    """What ``folder`` holds: a marker's kind, ``"dataset"`` for a dataset from before markers,
    ``""`` for files no avubench marked, ``None`` where it is absent or empty (but the names
    ``ignore``: files the result being saved carries in)."""
    p = Path(folder)
    if not p.is_dir():
        return None
    marker = read_marker(p)
    if marker is not None:
        return str(marker["kind"])
    skip = set(ignore)
    names = [q.name for q in p.iterdir() if not q.name.startswith(".avubench.") and q.name not in skip]
    if not names:
        return None
    if any(next(p.glob(g), None) is not None for g in _LEGACY_DATASET):
        return "dataset"
    return ""


def check_folder(
    target: str | Path, kind: str, overwrite: bool = False, replace: bool = True, ignore: Iterable[str] = ()
) -> str | None:
    """What ``target`` holds (:func:`folder_kind`, ``ignore`` as there); :class:`OutputError` (one
    line) where it is another kind than ``kind`` and ``overwrite`` is not asked for, or
    (``replace``: the folder is to be swapped whole) where it holds the current folder."""
    target = Path(os.path.abspath(target))
    if target.exists() and not target.is_dir():
        raise OutputError(f"cannot write into '{target}': it is not a folder")
    if replace:
        cwd = Path.cwd().resolve()
        if target.resolve() == cwd or target.resolve() in cwd.parents:
            raise OutputError(
                f"'{target}' holds the current folder, which a result cannot replace; give a sub-folder"
            )
    found = folder_kind(target, ignore)
    if found is None or found == kind or overwrite:
        return found
    if found:
        what = f"{'an' if found[0] in 'aeiou' else 'a'} {found} result"
    else:
        names = sorted(q.name for q in target.iterdir() if q.name not in set(ignore))
        what = "files no avubench marked (" + ", ".join(names[:3]) + (", …" if len(names) > 3 else "") + ")"
    raise OutputError(
        f"'{target}' holds {what}, not a {kind} result; give another --out, or --overwrite to replace it"
    )


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's: alive
        return True
    return True


def _remove_dead_stages(target: Path) -> None:
    """Remove temporary siblings of ``target`` whose writer's process is gone."""
    for p in target.parent.glob(f".{target.name}{_STAGE_MARK}*"):
        try:
            pid = int(p.name[len(f".{target.name}{_STAGE_MARK}") :].split("-", 1)[0])
        except ValueError:
            continue
        if not _alive(pid):
            shutil.rmtree(p, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Swap ``a`` and ``b`` in one step (Linux ``renameat2(RENAME_EXCHANGE)``); whether it was done."""
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    return fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def _swap_in(stage: Path, target: Path) -> None:
    """Put ``stage`` in ``target``'s place; remove what ``target`` held."""
    if not target.exists():
        os.rename(stage, target)
    elif _exchange(stage, target):
        shutil.rmtree(stage)  # it holds the old contents now
    else:
        old = target.parent / f".{target.name}{_STAGE_MARK}{os.getpid()}-old-{secrets.token_hex(4)}"
        os.rename(target, old)
        os.rename(stage, target)
        shutil.rmtree(old)


def _tail(path: Path, n: int = 1024) -> bytes:
    with open(path, "rb") as f:
        f.seek(max(0, path.stat().st_size - n))
        return f.read()


def _parses(path: Path) -> bool:
    json.loads(path.read_text(encoding="utf-8"))  # a ValueError where it does not
    return True


#: How a complete file of each suffix looks: a check of its path, true where it is whole.
_COMPLETE: dict[str, Callable[[Path], bool]] = {
    ".pdf": lambda p: b"%%EOF" in _tail(p),
    ".png": lambda p: _tail(p, 12)[-12:] == b"\x00\x00\x00\x00IEND\xaeB`\x82",
    ".parquet": lambda p: _tail(p, 4) == b"PAR1",
    ".json": lambda p: _parses(p),
    ".exr": lambda p: p.read_bytes()[:4] == b"\x76\x2f\x31\x01",
}


def check_complete(path: Path, size: int | None = None) -> str | None:
    """Why the file at ``path`` is not complete (:data:`_COMPLETE`, or not ``size`` bytes), or ``None``."""
    try:
        got = path.stat().st_size
        if size is not None and got != size:
            return f"{got} bytes of {size}"
        check = _COMPLETE.get(path.suffix.lower())
        if check is not None and not check(path):
            return f"not a whole {path.suffix[1:].upper()} file"
    except (OSError, ValueError):
        return "unreadable"
    return None


class ResultFolder:
    """The folder ``target`` for a result of ``kind``: checked now (:func:`check_folder`), written in
    :attr:`stage` and swapped in by :meth:`commit` (module docstring); ``ignore``: names in
    ``target`` the result carries in (:func:`folder_kind`).

    As a context manager it discards the stage where the block ends without a commit (an error,
    Ctrl-C): ``target`` is left as it was. ``overwrite``: replace a folder of another kind."""

    def __init__(
        self, target: str | Path, kind: str, overwrite: bool = False, ignore: Iterable[str] = ()
    ) -> None:
        if not str(target).strip():
            ensure_dir(target)  # its one-line message for an empty name
        self.target = Path(os.path.realpath(target))  # a link: the folder it leads to
        self.kind = kind
        check_folder(self.target, kind, overwrite, ignore=ignore)
        self._stage: Path | None = None
        self._sizes: dict[str, int | None] = {}

    @property
    def stage(self) -> Path:
        """The temporary sibling the result is written into (made on first use)."""
        if self._stage is None:
            parent = ensure_dir(self.target.parent)
            _remove_dead_stages(self.target)
            name = f".{self.target.name}{_STAGE_MARK}{os.getpid()}-{secrets.token_hex(4)}"
            self._stage = ensure_dir(parent / name)
        return self._stage

    def write(self, files: Mapping[str, Any]) -> None:
        """Write ``files`` (name → :data:`~avubench.bench.output.files.FileContent`) into the stage."""
        self._sizes |= write_files(self.stage, files, movable=self.target)

    def commit(self) -> Path:
        """Check every file of the stage, write the marker, swap the stage in; ``target``.

        Raises :class:`OutputError` (and leaves ``target`` as it was) where a file is not complete."""
        stage = self.stage
        listing: dict[str, dict[str, Any]] = {}
        for p in sorted(q for q in stage.rglob("*") if q.is_file() and q.name != MARKER):
            name = p.relative_to(stage).as_posix()
            why = check_complete(p, self._sizes.get(name))
            if why is not None:
                self.discard()
                raise OutputError(
                    f"'{name}' was not written whole ({why}); '{self.target}' is left as it was"
                )
            listing[name] = {"size": p.stat().st_size, "sha256": sha256_file(p)}
        marker = {
            "kind": self.kind,
            "version": __version__,
            "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "files": listing,
        }
        try:
            with atomic_path(stage / MARKER) as tmp:
                tmp.write_text(json.dumps(marker, indent=2) + "\n", encoding="utf-8")
            _swap_in(stage, self.target)
        except OSError as e:
            self.discard()
            raise OutputError(f"cannot write '{self.target}': {e.strerror or e}") from None
        self._stage = None
        return self.target

    def discard(self) -> None:
        """Remove the stage; ``target`` stays as it was."""
        if self._stage is not None:
            shutil.rmtree(self._stage, ignore_errors=True)
            self._stage = None

    def __enter__(self) -> ResultFolder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.discard()


def write_result_set(
    folder: str | Path | ResultFolder,
    files: Mapping[str, Any],
    kind: str,
    overwrite: bool = False,
    finish: Callable[[Path], Mapping[str, Any]] | None = None,
) -> Path:
    """Save a result of ``kind``: ``files`` (name → :data:`~avubench.bench.output.files.FileContent`)
    in order into ``folder``'s stage, then ``finish(stage)`` (files made from those, a PDF, and the
    files it returns), then
    the check and the swap (module docstring). ``folder``: a path, or a :class:`ResultFolder` the
    caller opened before its run (a campaign's frames are written into its stage as they come).
    The one place where a result set reaches the disk (:meth:`Result.save
    <avubench.bench.output.result.Result.save>`); returns the folder."""
    if isinstance(folder, ResultFolder):
        rf = folder
    else:
        inside = Path(os.path.realpath(folder))
        carried = [
            n for n, c in files.items() if isinstance(c, Path) and Path(os.path.realpath(c)).parent == inside
        ]
        rf = ResultFolder(folder, kind, overwrite, carried)
    with rf:
        rf.write(files)
        if finish is not None:
            rf.write(finish(rf.stage))
        return rf.commit()


def claim_folder(folder: str | Path, kind: str, overwrite: bool = False) -> Path:
    """Check ``folder`` for a result built in place (a dataset: frame by frame, resumed) and mark
    it; with ``overwrite``, a folder of another kind is emptied first. The folder."""
    out = ensure_dir(folder)
    found = check_folder(out, kind, overwrite, replace=False)
    if found not in (None, kind):
        for p in out.iterdir():
            if p.name.startswith(".avubench."):
                continue  # the marker, rewritten below, and a run's lock
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
    marker = read_marker(out)
    if marker is None or marker.get("kind") != kind:
        record = {
            "kind": kind,
            "version": __version__,
            "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        }
        with atomic_path(out / MARKER) as tmp:
            tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return out
