"""The settings' schema engine: keys declared once, checked at the boundary, read and written as TOML.

A *section* is a frozen dataclass whose fields are declared with :func:`param` (or
:func:`optional`): each field carries its default, and in its :class:`Spec` its unit, meaning,
allowed range or choices, and the comment that ``default.toml`` prints above it. Nothing here
knows a particular section: :mod:`avubench.bench.sections` and :mod:`avubench.bench.params`
declare them, :mod:`avubench.bench.config` puts them together into a bench.

An *optional* key has no default value: absent means what its :attr:`Spec.absent` says, or, where
it :attr:`~Spec.inherits`, the value of another key (``campaign.sensor_noise_psi_arcsec`` absent:
as ``campaign.sensor_noise_arcsec``). Files written before such keys were optional spelled their
absence with a sentinel (−1, 0 or ""); :attr:`Spec.old_absent` names it, and such a value still loads,
as absent.

Values are in the units of their keys (``focal_length_mm``: millimetres); a bad one raises
:class:`BenchError` with one line naming the key and what is allowed.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import math
import sys
import textwrap
import types
import typing
from dataclasses import dataclass, field
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "BenchError",
    "Key",
    "Spec",
    "build_section",
    "check_value",
    "format_override",
    "keys_of",
    "optional",
    "overlay",
    "param",
    "parse_override",
    "section_defaults",
    "section_toml",
    "toml_value",
]

#: How old files spelled an optional key's absence (:attr:`Spec.old_absent`).
OLD_ABSENT = ("", "negative", "zero", "empty")


class BenchError(ValueError):
    """A bench file, key or value that cannot be used; its message is one line."""


@dataclass(frozen=True)
class Spec:
    """What a key allows and means: unit, meaning, range (open or closed ends) or choices.

    ``note``: the comment printed above the key in ``default.toml`` (plain text, wrapped there).
    ``optional``: the key may be absent (its default); ``inherits`` (``section.key``) is the key
    whose value it takes then, else ``absent`` says in words what absence means. ``old_absent``: how
    files written before the key was optional spelled its absence, one of :data:`OLD_ABSENT`
    (``"negative"``: −1 ≤ value < 0, ``"zero"``: 0, ``"empty"``: ``""``), read as absent.
    ``described``: the allowed values in words, for a text key whose value is checked where it is
    read (``camera.objective``: ``"thin"`` or a lens).
    """

    unit: str
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    note: str = ""
    optional: bool = False
    inherits: str = ""
    absent: str = ""
    old_absent: str = ""
    described: str = ""

    def __post_init__(self) -> None:
        if self.old_absent not in OLD_ABSENT:
            raise ValueError(f"Spec.old_absent must be one of {OLD_ABSENT}; got {self.old_absent!r}")
        if (self.inherits or self.absent or self.old_absent) and not self.optional:
            raise ValueError("Spec: inherits, absent and old_absent are for optional keys")

    def allowed(self) -> str:
        """The allowed values, in words (an optional key's absence included)."""
        return f"{self.values()}, or absent" if self.optional else self.values()

    def values(self) -> str:
        """The allowed values in words, absence aside."""
        if self.described:
            text = self.described
        elif self.choices:
            text = "one of " + ", ".join(repr(c) for c in self.choices)
        elif self.unit == "bool":
            text = "true or false"
        elif self.unit == "text":
            text = "any text"
        else:
            lo = "" if self.lo is None else f"{self.lo:g} {'<' if self.lo_open else '≤'} "
            hi = "" if self.hi is None else f" {'<' if self.hi_open else '≤'} {self.hi:g}"
            unit = f" {self.unit}" if self.unit not in ("", "1") else ""
            text = f"{lo}value{hi}{unit}"
        return text

    @property
    def absence(self) -> str:
        """What the key's absence means, in words (optional keys; else empty)."""
        if not self.optional:
            return ""
        return f"as {self.inherits}" if self.inherits else self.absent

    def is_old_absent(self, value: Any) -> bool:
        """Whether ``value`` is how an old file wrote this key's absence (:attr:`old_absent`)."""
        if self.old_absent == "negative":
            return isinstance(value, (int, float)) and not isinstance(value, bool) and -1.0 <= value < 0.0
        if self.old_absent == "zero":
            return isinstance(value, (int, float)) and not isinstance(value, bool) and value == 0
        if self.old_absent == "empty":
            return value == ""
        return False


def param(
    default: Any, unit: str, doc: str, lo: float | None = None, hi: float | None = None, **kw: Any
) -> Any:
    """A section field: its ``default`` and its :class:`Spec` (``unit``, ``doc``, range, ``kw``)."""
    return field(default=default, metadata={"spec": Spec(unit, doc, lo, hi, **kw)})


def optional(unit: str, doc: str, lo: float | None = None, hi: float | None = None, **kw: Any) -> Any:
    """An optional section field: absent (``None``) by default; ``kw`` says what absence means."""
    return field(default=None, metadata={"spec": Spec(unit, doc, lo, hi, optional=True, **kw)})


@dataclass(frozen=True)
class Key:
    """One declared key of a section: its name, value type (``None`` stripped), spec and default."""

    name: str
    type: Any
    spec: Spec
    default: Any


def _base_type(hint: Any) -> Any:
    """``float | None`` → ``float``; other hints unchanged."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return args[0] if len(args) == 1 else hint
    return hint


@functools.cache
def keys_of(cls: type) -> tuple[Key, ...]:
    """The declared keys of section ``cls``, in declaration order."""
    hints = typing.get_type_hints(cls)
    return tuple(
        Key(f.name, _base_type(hints[f.name]), f.metadata["spec"], f.default) for f in dataclasses.fields(cls)
    )


def section_defaults(cls: type) -> dict[str, Any]:
    """Key → default value of section ``cls`` (``None`` for an optional key)."""
    return {k.name: k.default for k in keys_of(cls)}


def check_value(key: str, typ: Any, spec: Spec, value: Any) -> Any:
    """``value`` coerced to ``typ`` and range-checked, or a :class:`BenchError` naming ``key``.

    An optional key takes ``None`` (absent), and its :attr:`Spec.old_absent` sentinel as ``None``.
    """
    if spec.optional and (value is None or spec.is_old_absent(value)):
        return None
    if value is None:
        raise BenchError(f"{key} must be given; allowed: {spec.allowed()}")
    if typ == tuple[str, ...]:
        if (
            not isinstance(value, (list, tuple))
            or not value
            or any(v not in spec.choices for v in value)
            or len(set(value)) != len(value)
        ):
            raise BenchError(f"{key} = {value!r} must be a list of distinct names, each {spec.allowed()}")
        return tuple(value)
    if typ is str:
        if spec.unit == "text" and isinstance(value, (int, datetime.date, datetime.time)):
            value = value.isoformat() if not isinstance(value, int) else str(value)  # TOML's dates, numbers
        if not isinstance(value, str) or (spec.choices and value not in spec.choices):
            raise BenchError(f"{key} = {value!r} is not allowed; allowed: {spec.allowed()}")
        return value
    if typ is bool:
        if isinstance(value, str) and value.lower() in ("yes", "no"):
            return value.lower() == "yes"  # as the tables print booleans
        if not isinstance(value, bool):
            raise BenchError(f"{key} = {value!r} must be true or false (or yes or no)")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BenchError(
            f"{key} = {value!r} must be {'an integer' if typ is int else 'a number'}; "
            f"allowed: {spec.allowed()}"
        )
    if typ is int:
        if isinstance(value, float) and not value.is_integer():
            raise BenchError(f"{key} = {value!r} must be an integer; allowed: {spec.allowed()}")
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise BenchError(f"{key} = {value!r} must be finite; allowed: {spec.allowed()}")
    bad_lo = spec.lo is not None and (value <= spec.lo if spec.lo_open else value < spec.lo)
    bad_hi = spec.hi is not None and (value >= spec.hi if spec.hi_open else value > spec.hi)
    if bad_lo or bad_hi:
        raise BenchError(f"{key} = {value!r} is out of range; allowed: {spec.allowed()}")
    return value


def build_section(name: str, cls: type, table: dict[str, Any]) -> Any:
    """Section ``cls`` (named ``name``) from key → value, every value checked (:func:`check_value`)."""
    values = {}
    for k in keys_of(cls):
        if k.name not in table:
            raise BenchError(f"missing key '{name}.{k.name}' ({k.spec.doc})")
        values[k.name] = check_value(f"{name}.{k.name}", k.type, k.spec, table[k.name])
    return cls(**values)


def overlay(data: dict[str, dict[str, Any]], updates: dict[str, Any], where: str) -> list[str]:
    """Write ``updates`` (section → key → value) into ``data``, refusing unknown names; the
    ``section.key`` names written."""
    written = []
    for name, table in updates.items():
        if name not in data:
            raise BenchError(f"{where}: unknown section [{name}]; sections: {', '.join(data)}")
        if not isinstance(table, dict):
            raise BenchError(f"{where}: [{name}] must be a table of keys; got {table!r}")
        for key, value in table.items():
            if key not in data[name]:
                raise BenchError(
                    f"{where}: unknown key '{name}.{key}'; keys of [{name}]: {', '.join(data[name])}"
                )
            data[name][key] = value
            written.append(f"{name}.{key}")
    return written


def parse_override(text: str) -> tuple[str, str, Any]:
    """``section.key=value`` → (section, key, value); the value is read as TOML, else as a string."""
    if "=" not in text:
        raise BenchError(f"--set {text!r}: expected section.key=value")
    dotted, raw = (s.strip() for s in text.split("=", 1))
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise BenchError(f"--set {text!r}: the key must be section.key, e.g. camera.focal_length_mm")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return parts[0], parts[1], value


def format_override(key: str, value: Any) -> str:
    """``section.key=value`` text that :func:`parse_override` reads back as ``value`` (the --set form)."""
    return f"{key}={toml_value(value)}"


#: A TOML basic string's escapes: the quote, the backslash and every control character.
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    **{chr(i): f"\\u{i:04x}" for i in (*range(0x20), 0x7F)},
}


def toml_value(value: Any) -> str:
    """``value`` (bool, int, float, str, or a list or tuple of them) as a TOML value."""
    if value is None:
        raise ValueError("TOML has no null: leave an absent key out")
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + "".join(_ESCAPES.get(c, c) for c in value) + '"'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _comment(text: str, width: int = 98) -> list[str]:
    return [f"# {line}" for para in text.split("\n") for line in textwrap.wrap(para, width)]


def section_toml(name: str, cls: type, values: dict[str, Any], notes: bool) -> list[str]:
    """The lines of section ``[name]`` holding ``values`` (key → value; ``None``: absent, left out).

    ``notes``: with each key's :attr:`Spec.note` above it, and each absent optional key as a
    comment saying what its absence means (``default.toml``'s form)."""
    lines = [f"[{name}]"]
    for k in keys_of(cls):
        if notes and k.spec.note:
            lines += _comment(k.spec.note)
        value = values[k.name]
        if value is not None:
            lines.append(f"{k.name} = {toml_value(value)}")
        elif notes:
            lines.append(f"# {k.name} absent: {k.spec.absence} (or set it: {k.spec.values()})")
    return lines
