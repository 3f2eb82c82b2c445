"""Output files: float EXR with metadata, PNG previews, JSON sidecars, all written atomically.

Every file is written to a temporary name in its folder and moved into place, so an
interrupted run leaves either the whole file or none. A folder that cannot be written, or a
full disk, raises :class:`OutputError` with a one-line message.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # numpy is imported where an image is written or read: JSON needs none of it
    import numpy as np
    from numpy.typing import NDArray

__all__ = [
    "OutputError",
    "atomic_path",
    "ensure_dir",
    "json_text",
    "read_exr",
    "remove_files",
    "remove_temporaries",
    "sha256_file",
    "strict",
    "temporaries",
    "write_exr",
    "write_files",
    "write_fits",
    "write_json",
    "write_png",
    "write_text",
]


def sha256_file(path: str | Path) -> str:
    """The SHA-256 of a file's bytes, hex, read a MiB at a time (the one hash of files: frames,
    manifests, markers, inputs). An unreadable file raises :class:`OSError`."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


_UMASK = os.umask(0)
os.umask(_UMASK)
#: What marks an unfinished temporary's name: ``.NAME.avubench-XXXXXXXX.SUFFIX``.
_TEMP_MARK = ".avubench-"


class OutputError(OSError):
    """An output that cannot be written; its message is one line."""


def ensure_dir(path: str | Path) -> Path:
    """Create ``path`` (and parents) if needed; :class:`OutputError` if it cannot be a writable folder."""
    if not str(path).strip():
        raise OutputError("the output folder's name is empty; give a folder, e.g. --out results")
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"cannot create output folder '{p}': {e.strerror or e}") from None
    if not os.access(p, os.W_OK):
        raise OutputError(f"output folder '{p}' is not writable")
    return p


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path``; on success it replaces ``path``, on failure it is removed."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}{_TEMP_MARK}", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; a finished file gets the usual mode
    try:
        yield Path(tmp)
        os.replace(tmp, target)
    except OSError as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise OutputError(f"cannot write '{target}': {e.strerror or e}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def temporaries(folder: str | Path) -> list[Path]:
    """Unfinished temporaries of :func:`atomic_path` in ``folder`` (left by a killed writer)."""
    return sorted(Path(folder).glob(f".*{_TEMP_MARK}*"))


def remove_files(paths: list[Path]) -> int:
    """Remove ``paths`` (one already gone is no error); how many there were."""
    for p in paths:
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
    return len(paths)


def remove_temporaries(folder: str | Path) -> int:
    """Remove :func:`temporaries`; how many there were."""
    return remove_files(temporaries(folder))


def _write(path: str | Path, writer: Callable[[Path], None]) -> Path:
    with atomic_path(path) as tmp:
        writer(tmp)
    return Path(path)


def strict(obj: Any) -> Any:
    """``obj`` with every non-finite float (NaN, ±inf) as ``None``: JSON that strict parsers read."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict(v) for v in obj]
    np = sys.modules.get("numpy")  # a numpy scalar exists only where numpy was loaded
    if np is not None and isinstance(obj, np.generic):
        return strict(obj.item())
    return obj


def json_text(obj: Any, indent: int | None = 2, ascii_only: bool = False) -> str:
    """Strict JSON text of ``obj``: a non-finite number is written ``null``, never ``NaN``."""
    return json.dumps(strict(obj), indent=indent, ensure_ascii=ascii_only, allow_nan=False)


def write_json(path: str | Path, obj: Any) -> Path:
    """``obj`` as indented UTF-8 strict JSON (:func:`json_text`)."""
    text = json_text(obj) + "\n"
    return _write(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_text(path: str | Path, text: str) -> Path:
    """``text`` as a UTF-8 file, atomically."""
    return _write(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_exr(path: str | Path, image: NDArray[Any], attributes: dict[str, str], channel: str = "Y") -> Path:
    """A single-channel float32 EXR (ZIP-compressed) with string ``attributes`` in its header."""
    import numpy as np
    import OpenEXR

    img = np.ascontiguousarray(image, dtype=np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, **attributes}

    def writer(p: Path) -> None:
        with OpenEXR.File(header, {channel: img}) as f:
            f.write(str(p))

    return _write(path, writer)


def write_fits(
    path: str | Path,
    image: NDArray[Any],
    cards: Mapping[str, tuple[Any, str]],
    comments: tuple[str, ...] = (),
) -> Path:
    """A FITS image (astropy): ``image`` in the primary HDU in its own dtype, ``img[row, col]``
    (``NAXIS1`` = columns); a ``uint16`` frame is stored as FITS stores unsigned 16-bit pixels,
    ``BITPIX = 16`` with ``BZERO = 32768``, and astropy reads it back as ``uint16``.

    ``cards``: keyword → (value, comment), in order; a keyword longer than 8 characters (or not
    upper case) is written as a ``HIERARCH`` card, a string too long for one card goes on in
    ``CONTINUE`` cards (8-character keywords only). ``comments``: ``COMMENT`` cards, after them.
    Nothing time-dependent is written (no ``DATE``, no checksum): the same pixels and cards give
    the same bytes."""
    import numpy as np
    from astropy.io import fits

    header = fits.Header()
    for key, (value, comment) in cards.items():
        long = len(key) > 8 or key != key.upper()
        header.append(fits.Card(f"HIERARCH {key}" if long else key, value, comment))
    for line in comments:
        header.add_comment(line)
    hdu = fits.PrimaryHDU(np.ascontiguousarray(image), header=header)
    return _write(path, lambda p: hdu.writeto(p, overwrite=True))


def read_exr(path: str | Path, channel: str = "Y") -> tuple[NDArray[np.float32], dict[str, Any]]:
    """``(image, header)`` of an EXR written by :func:`write_exr`."""
    import numpy as np
    import OpenEXR

    from avubench.pipeline.images import native_output_captured

    with native_output_captured(), OpenEXR.File(str(path)) as f:
        header = dict(f.header())
        pixels = np.array(f.channels()[channel].pixels, dtype=np.float32)
    return pixels, header


def write_png(path: str | Path, image: NDArray[Any]) -> Path:
    """An 8- or 16-bit grey or BGR PNG (OpenCV)."""
    import cv2

    from avubench.pipeline.images import native_output_captured

    def writer(p: Path) -> None:
        with native_output_captured() as said:  # libpng's "Write Error" lines go into the one-line error
            try:
                ok = cv2.imwrite(str(p), image)
            except cv2.error as e:
                ok, said = False, [str(e).strip().splitlines()[-1]]
        if not ok:
            raise OSError(f"OpenCV could not write '{p.name}'" + (f" ({'; '.join(said)})" if said else ""))

    return _write(path, writer)


#: What a file of a result set holds: text (UTF-8), bytes, a writer of the temporary path it is
#: given, a mapping of names to contents (a sub-folder), or a :class:`~pathlib.Path`: a file or
#: folder already written (a campaign's frames), moved in or copied.
FileContent = str | bytes | Callable[[Path], object] | Mapping[str, Any] | Path


def _bring(src: Path, dest: Path, movable: Path | None) -> None:
    """Put the file or folder ``src`` at ``dest``: moved where it lies inside ``movable`` (a folder
    about to be replaced), copied otherwise; nothing where it is ``dest`` already."""
    src, dest = Path(os.path.realpath(src)), Path(os.path.realpath(dest))
    if src == dest:
        return
    try:
        if movable is not None and src.is_relative_to(os.path.realpath(movable)):
            os.replace(src, dest)
        elif src.is_dir():
            shutil.copytree(src, dest)
        else:
            shutil.copy2(src, dest)
    except OSError as e:
        raise OutputError(f"cannot write '{dest}': {e.strerror or e}") from None


def write_files(
    folder: str | Path, files: Mapping[str, Any], movable: Path | None = None
) -> dict[str, int | None]:
    """Write ``files`` (name → :data:`FileContent`) into ``folder`` (created if needed), each
    atomically, in order, in place; each name (relative, ``/``-separated) → its size in bytes
    where the content fixes it (text, bytes), else ``None``. ``movable``: a folder whose files
    (:class:`~pathlib.Path` contents) may be moved rather than copied. A result's folder is
    written whole by :func:`avubench.bench.output.folders.write_result_set`; this writes in place
    (a dataset's frames)."""
    out = ensure_dir(folder)
    sizes: dict[str, int | None] = {}
    for name, content in files.items():
        p = out / name
        if isinstance(content, Mapping):
            sizes |= {f"{name}/{k}": v for k, v in write_files(p, content, movable).items()}
        elif isinstance(content, Path):
            _bring(content, p, movable)
        elif isinstance(content, str):
            data = content.encode("utf-8")
            _write(p, lambda t, b=data: t.write_bytes(b))
            sizes[name] = len(data)
        elif isinstance(content, bytes):
            _write(p, lambda t, b=content: t.write_bytes(b))
            sizes[name] = len(content)
        else:
            _write(p, content)
            sizes[name] = None
    return sizes
