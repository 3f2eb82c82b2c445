"""Import of a sequential Zemax lens file (``.zmx``) as a lens :class:`Prescription`.

Read: ``NAME`` (the lens's name), ``UNIT`` (MM, CM, METER or IN), and per ``SURF`` block its
``TYPE`` (``STANDARD`` or ``EVENASPH``), ``CURV`` (curvature, 1/unit), ``DISZ`` (thickness),
``GLAS`` (a catalogue glass by name; none: air), ``DIAM`` (semi-diameter), ``CONI`` (conic),
``PARM n`` (the even asphere's coefficient of ``r^{2n}``: PARM 2 is a4, PARM 3 a6, …; PARM 1,
the ``r²`` term, is refused) and ``STOP``. The object surface (``SURF 0``) must lie at infinity
and the image surface (the last) is dropped; other keywords are ignored.

The file is untrusted input: at most :data:`~avubench.optics.lens.prescription.MAX_LENS_BYTES`
bytes, UTF-16 (with its byte-order mark) or UTF-8/Latin-1 text; every refusal is one
``ValueError`` line naming the file, the line and the surface. The result is validated as a
lens TOML file is (:func:`~avubench.optics.lens.prescription.parse_lens`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from avubench.optics.lens.glass import AIR
from avubench.optics.lens.prescription import MAX_LENS_BYTES, MAX_SURFACES, Prescription, parse_lens

__all__ = ["parse_zmx", "read_zmx"]

_UNITS_MM = {"MM": 1.0, "CM": 10.0, "METER": 1000.0, "IN": 25.4}
_TYPES = {"STANDARD", "EVENASPH"}


def _decode(raw: bytes) -> str:
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return raw.decode("utf-16")
    if raw[:3] == b"\xef\xbb\xbf":
        return raw[3:].decode("utf-8")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def read_zmx(path: str | Path) -> Prescription:
    """The prescription in the Zemax file ``path`` (module docstring)."""
    p = Path(path)
    size = p.stat().st_size
    if size > MAX_LENS_BYTES:
        raise ValueError(f"{p}: {size} bytes, a lens file is at most {MAX_LENS_BYTES}")
    return parse_zmx(_decode(p.read_bytes()), where=str(p))


def _float(where: str, word: str) -> float:
    w = word.upper()
    if w in ("INFINITY", "INF", "1.0E+10", "1E+10"):
        return math.inf
    try:
        v = float(word)
    except ValueError:
        raise ValueError(f"{where}: a number expected, got {word!r}") from None
    if math.isnan(v):
        raise ValueError(f"{where}: a number expected, got {word!r}")
    return v


def parse_zmx(text: str, where: str = "zmx") -> Prescription:
    """The prescription in the text of a ``.zmx`` file (module docstring); ``where`` names it in errors."""
    if len(text) > MAX_LENS_BYTES:
        raise ValueError(f"{where}: {len(text)} characters, a lens file is at most {MAX_LENS_BYTES}")
    name, unit = "", 1.0
    blocks: list[dict[str, Any]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if not words:
            continue
        key, args = words[0].upper(), words[1:]
        at = f"{where}: line {lineno}"
        if key == "SURF":
            if len(blocks) > MAX_SURFACES + 1:
                raise ValueError(f"{at}: more than {MAX_SURFACES} surfaces")
            blocks.append({"line": lineno, "type": "STANDARD", "parm": {}})
            continue
        if key == "NAME" and not blocks:
            name = line.strip()[4:].strip()
            continue
        if key == "UNIT" and not blocks:
            if not args or args[0].upper() not in _UNITS_MM:
                raise ValueError(f"{at}: UNIT: one of {', '.join(_UNITS_MM)} expected, got {line.strip()!r}")
            unit = _UNITS_MM[args[0].upper()]
            continue
        if not blocks:
            continue
        b = blocks[-1]
        here = f"{at} (surface {len(blocks) - 1})"
        if key in ("CURV", "DISZ", "DIAM", "CONI"):
            if not args:
                raise ValueError(f"{here}: {key}: a value expected")
            b[key] = _float(f"{here}: {key}", args[0])
        elif key == "TYPE":
            b["type"] = args[0].upper() if args else ""
        elif key == "STOP":
            b["stop"] = True
        elif key == "GLAS":
            if not args:
                raise ValueError(f"{here}: GLAS: a glass name expected")
            b["glass"] = args[0]
        elif key == "PARM":
            if len(args) < 2 or not args[0].isdigit():
                raise ValueError(f"{here}: PARM: an index and a value expected, got {line.strip()!r}")
            b["parm"][int(args[0])] = _float(f"{here}: PARM {args[0]}", args[1])
    if len(blocks) < 3:
        raise ValueError(
            f"{where}: {len(blocks)} SURF blocks: an object, at least one surface and an image expected"
        )
    obj = blocks[0]
    if not math.isinf(obj.get("DISZ", math.inf)) and abs(obj.get("DISZ", 0.0)) < 1e9:
        raise ValueError(f"{where}: line {obj['line']} (surface 0): DISZ: the object must be at infinity")
    surfaces = []
    for i, b in enumerate(blocks[1:-1], start=1):
        here = f"{where}: line {b['line']} (surface {i})"
        if b["type"] not in _TYPES:
            raise ValueError(
                f"{here}: TYPE {b['type']}: only {' and '.join(sorted(_TYPES))} surfaces are read"
            )
        if b.get("glass", "").upper() == "MIRROR":
            raise ValueError(f"{here}: GLAS MIRROR: a refracting objective is expected")
        for key in ("DISZ", "DIAM"):
            if key not in b:
                raise ValueError(f"{here}: {key}: missing")
        curv = b.get("CURV", 0.0)
        if math.isinf(curv):
            raise ValueError(f"{here}: CURV: a finite curvature expected")
        s: dict[str, Any] = {
            "radius_mm": math.inf if curv == 0.0 else unit / curv,
            "thickness_mm": b["DISZ"] * unit,
            "glass": b.get("glass", AIR),
            "semi_diameter_mm": b["DIAM"] * unit,
        }
        if b.get("CONI", 0.0):
            s["conic"] = b["CONI"]
        parm = b["parm"]
        if b["type"] == "EVENASPH" and any(parm.values()):
            if parm.get(1, 0.0):
                raise ValueError(f"{here}: PARM 1: the r² term of an even asphere is not read (use CURV)")
            if max(parm) > 16:
                raise ValueError(f"{here}: PARM {max(parm)}: at most PARM 16 (r^32)")
            top = max(n for n, v in parm.items() if v)
            # PARM n multiplies r^(2n) in the file's unit: a_(2n) in mm^(1-2n).
            s["aspheric"] = [parm.get(n, 0.0) * unit ** (1 - 2 * n) for n in range(2, top + 1)]
        if b.get("stop"):
            s["stop"] = True
        surfaces.append(s)
    return parse_lens({"name": name or Path(where).stem, "surface": surfaces}, where=where)
