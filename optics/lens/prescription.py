"""A lens prescription: its surfaces, object side first, read from the lens TOML format.

The format (``docs/LENS.md``; more keys may be added later)::

    name = "Cooke triplet, f = 50 mm"
    source = "…"            # optional: where the design is published
    [[surface]]             # object side first; one table per surface
    radius_mm = 21.48       # inf: flat
    thickness_mm = 2.0      # to the next surface (the last: to the design's image plane)
    glass = "N-SK16"        # after this surface; "air" for air
    semi_diameter_mm = 7.0
    conic = 0.0             # optional
    aspheric = []           # optional even-asphere coefficients a4, a6, … (mm^-3, mm^-5, …)
    stop = false            # exactly one surface is the stop

Lens frame (metres): ``z`` along the optical axis, light travelling towards ``+z`` from the
object (at infinity) to the image; the first vertex at ``z = 0``; ``x, y`` transverse. A
surface's sag is ``z − z_vertex = c r²/(1 + √(1 − (1 + k) c² r²)) + a4 r⁴ + a6 r⁶ + …`` with
``c = 1/R``; R > 0 puts the centre of curvature on the image side. Internally every length is
in metres (the aspheric coefficients in m⁻³, m⁻⁵, …); the files use millimetres.

The last surface's ``thickness_mm`` is the design's distance to its image plane, recorded and
not used: the image plane is placed by the caller (the paraxial focus, plus a defocus).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, replace
from importlib.resources import files
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from avubench.optics.arrays import namespace
from avubench.optics.lens.glass import AIR, glass, refractive_index

__all__ = ["MAX_LENS_BYTES", "Prescription", "Surface", "load_lens", "parse_lens", "shipped_lenses"]

#: A lens file larger than this (bytes) is refused before it is parsed.
MAX_LENS_BYTES = 1 << 20
#: At most this many surfaces in a prescription.
MAX_SURFACES = 200

_SURFACE_KEYS = {"radius_mm", "thickness_mm", "glass", "semi_diameter_mm", "conic", "aspheric", "stop"}
_TOP_KEYS = {"name", "source", "surface"}


@dataclass(frozen=True)
class Surface:
    """One refracting surface (lens frame, module docstring; metres).

    radius_m
        vertex radius of curvature R, metres (``math.inf``: flat); R > 0: centre on the image side.
    thickness_m
        axial distance to the next vertex, metres.
    glass
        the medium after this surface: a catalogue glass name, or ``"air"``.
    semi_diameter_m
        clear semi-aperture, metres: rays farther from the axis are stopped.
    conic
        conic constant k (0: sphere, −1: paraboloid), dimensionless.
    aspheric
        even-asphere coefficients ``(a4, a6, …)`` of ``r⁴, r⁶, …``, in m⁻³, m⁻⁵, ….
    stop
        True for the aperture stop.
    """

    radius_m: float
    thickness_m: float
    glass: str
    semi_diameter_m: float
    conic: float = 0.0
    aspheric: tuple[float, ...] = ()
    stop: bool = False

    @property
    def curvature(self) -> float:
        """Vertex curvature c = 1/R, m⁻¹ (0 when flat)."""
        return 0.0 if math.isinf(self.radius_m) else 1.0 / self.radius_m

    def sag(self, r2: Any, xp: Any = None) -> Any:
        """Sag ``z − z_vertex`` (m) at ``r² = x² + y²`` (m²); floats, numpy or drjit arrays."""
        xp = xp or namespace(r2)
        c, k = self.curvature, self.conic
        s = c * r2 / (1.0 + xp.sqrt(xp.maximum(1.0 - (1.0 + k) * c * c * r2, 0.0)))
        p = r2 * r2
        for a in self.aspheric:
            s = s + a * p
            p = p * r2
        return s

    def sag_slope(self, r2: Any, xp: Any = None) -> Any:
        """``d sag / d(r²)`` (m⁻¹) at ``r²`` (m²): the surface normal is ``(−2x·s′, −2y·s′, 1)``."""
        xp = xp or namespace(r2)
        c, k = self.curvature, self.conic
        d = 0.5 * c / xp.sqrt(xp.maximum(1.0 - (1.0 + k) * c * c * r2, 1e-30))
        p = r2
        for i, a in enumerate(self.aspheric):
            d = d + (i + 2) * a * p
            p = p * r2
        return d

    def scaled(self, factor: float) -> Surface:
        """This surface with every length multiplied by ``factor`` (the aspheric terms to match)."""
        return replace(
            self,
            radius_m=self.radius_m * factor,
            thickness_m=self.thickness_m * factor,
            semi_diameter_m=self.semi_diameter_m * factor,
            aspheric=tuple(a * factor ** (-(2 * i + 3)) for i, a in enumerate(self.aspheric)),
        )


@dataclass(frozen=True)
class Prescription:
    """A lens: its ``name``, its ``surfaces`` (object side first) and where it is published."""

    name: str
    surfaces: tuple[Surface, ...]
    source: str = ""

    @property
    def stop_index(self) -> int:
        """Index (0-based) of the aperture stop in :attr:`surfaces`."""
        return next(i for i, s in enumerate(self.surfaces) if s.stop)

    @property
    def vertices_m(self) -> tuple[float, ...]:
        """Axial position ``z`` of each surface's vertex, metres (the first at 0)."""
        z, out = 0.0, []
        for s in self.surfaces:
            out.append(z)
            z += s.thickness_m
        return tuple(out)

    @property
    def track_m(self) -> float:
        """First to last vertex, metres."""
        return self.vertices_m[-1]

    def indices(self, wavelength_nm: Any, xp: Any = None) -> tuple[Any, ...]:
        """Refractive index of the medium after each surface at ``wavelength_nm`` (nm; float or array),
        preceded by the object space's (air, 1): ``len(surfaces) + 1`` values."""
        return (1.0,) + tuple(refractive_index(s.glass, wavelength_nm, xp) for s in self.surfaces)

    def scaled(self, factor: float) -> Prescription:
        """This lens with every length multiplied by ``factor`` (its focal length too)."""
        return replace(self, surfaces=tuple(s.scaled(factor) for s in self.surfaces))

    def rows(self) -> tuple[tuple[Any, ...], ...]:
        """One row per surface, in the file's units: ``(surface, radius_mm, thickness_mm, glass,
        semi_diameter_mm, conic, aspheric, stop)`` (see :data:`PRESCRIPTION_COLUMNS`)."""
        return tuple(
            (
                i + 1,
                s.radius_m * 1e3,
                s.thickness_m * 1e3,
                s.glass,
                s.semi_diameter_m * 1e3,
                s.conic,
                " ".join(f"{a * 1e-3 ** (2 * j + 3):.6g}" for j, a in enumerate(s.aspheric)),
                "stop" if s.stop else "",
            )
            for i, s in enumerate(self.surfaces)
        )

    def to_toml(self) -> str:
        """The prescription in the lens TOML format (module docstring): :func:`parse_lens` reads it back."""
        out = [f"name = {_toml_str(self.name)}"]
        if self.source:
            out.append(f"source = {_toml_str(self.source)}")
        for s in self.surfaces:
            r = "inf" if math.isinf(s.radius_m) else repr(s.radius_m * 1e3)
            out += [
                "",
                "[[surface]]",
                f"radius_mm = {r}",
                f"thickness_mm = {s.thickness_m * 1e3!r}",
                f"glass = {_toml_str(s.glass)}",
                f"semi_diameter_mm = {s.semi_diameter_m * 1e3!r}",
            ]
            if s.conic:
                out.append(f"conic = {s.conic!r}")
            if s.aspheric:
                coeffs = ", ".join(repr(a * 1e-3 ** (2 * j + 3)) for j, a in enumerate(s.aspheric))
                out.append(f"aspheric = [{coeffs}]")
            if s.stop:
                out.append("stop = true")
        return "\n".join(out) + "\n"


#: The columns of :meth:`Prescription.rows`, with their units.
PRESCRIPTION_COLUMNS = (
    ("surface", ""),
    ("radius", "mm"),
    ("thickness", "mm"),
    ("glass", ""),
    ("semi-diameter", "mm"),
    ("conic", ""),
    ("aspheric a4, a6, …", "mm⁻³, mm⁻⁵, …"),
    ("stop", ""),
)
__all__ += ["PRESCRIPTION_COLUMNS"]


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _number(where: str, key: str, v: Any, *, allow_inf: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"{where}: {key}: a number expected, got {v!r}")
    v = float(v)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"{where}: {key}: a finite number expected, got {v!r}")
    return v


def _surface(where: str, d: Any) -> Surface:
    if not isinstance(d, Mapping):
        raise ValueError(f"{where}: a table expected, got {d!r}")
    unknown = sorted(set(d) - _SURFACE_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(_SURFACE_KEYS))})")
    for key in ("radius_mm", "thickness_mm", "glass", "semi_diameter_mm"):
        if key not in d:
            raise ValueError(f"{where}: {key}: missing")
    r = _number(where, "radius_mm", d["radius_mm"], allow_inf=True)
    if r == 0.0:
        raise ValueError(f"{where}: radius_mm: 0 is not a radius (a flat surface is inf)")
    t = _number(where, "thickness_mm", d["thickness_mm"])
    if t < 0.0:
        raise ValueError(f"{where}: thickness_mm: must be ≥ 0, got {t}")
    g = d["glass"]
    if not isinstance(g, str):
        raise ValueError(f'{where}: glass: a glass name or "air" expected, got {g!r}')
    if g != AIR:
        try:
            glass(g)
        except ValueError as e:
            raise ValueError(f"{where}: glass: {e}") from None
    sd = _number(where, "semi_diameter_mm", d["semi_diameter_mm"])
    if sd <= 0.0:
        raise ValueError(f"{where}: semi_diameter_mm: must be > 0, got {sd}")
    k = _number(where, "conic", d.get("conic", 0.0))
    asph = d.get("aspheric", [])
    if not isinstance(asph, list):
        raise ValueError(f"{where}: aspheric: a list of numbers (a4, a6, …) expected, got {asph!r}")
    asph = [_number(where, f"aspheric[{i}]", a) for i, a in enumerate(asph)]
    stop = d.get("stop", False)
    if not isinstance(stop, bool):
        raise ValueError(f"{where}: stop: true or false expected, got {stop!r}")
    c = 0.0 if math.isinf(r) else 1.0 / r
    if (1.0 + k) * c * c * sd * sd >= 1.0:
        raise ValueError(f"{where}: semi_diameter_mm: {sd} mm is beyond the edge of a surface of "
                         f"radius_mm {r} and conic {k}")  # fmt: skip
    return Surface(
        radius_m=r * 1e-3,
        thickness_m=t * 1e-3,
        glass=g,
        semi_diameter_m=sd * 1e-3,
        conic=k,
        aspheric=tuple(a * 1e3 ** (2 * i + 3) for i, a in enumerate(asph)),
        stop=stop,
    )


def parse_lens(data: Mapping[str, Any], where: str = "lens") -> Prescription:
    """A :class:`Prescription` from a lens file's parsed TOML ``data`` (module docstring).

    Validated here, the boundary: a wrong value raises ``ValueError`` in one line that names
    ``where`` (the file), the surface (1-based, object side first) and the key.
    """
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(_TOP_KEYS))})")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"{where}: name: a non-empty string expected, got {name!r}")
    source = data.get("source", "")
    if not isinstance(source, str):
        raise ValueError(f"{where}: source: a string expected, got {source!r}")
    rows = data.get("surface")
    if not isinstance(rows, list) or not rows:
        raise ValueError(f"{where}: surface: at least one [[surface]] table expected")
    if len(rows) > MAX_SURFACES:
        raise ValueError(f"{where}: surface: {len(rows)} surfaces, at most {MAX_SURFACES}")
    surfaces = tuple(_surface(f"{where}: surface {i + 1}", d) for i, d in enumerate(rows))
    stops = [i + 1 for i, s in enumerate(surfaces) if s.stop]
    if len(stops) != 1:
        raise ValueError(f"{where}: stop: exactly one surface must be the stop, found {len(stops)} "
                         f"({', '.join(map(str, stops)) or 'none'})")  # fmt: skip
    if surfaces[-1].glass != AIR:
        raise ValueError(f"{where}: surface {len(surfaces)}: glass: the image space must be air, "
                         f"got {surfaces[-1].glass!r}")  # fmt: skip
    return Prescription(name=name.strip(), surfaces=surfaces, source=source)


def shipped_lenses() -> tuple[str, ...]:
    """Names of the lenses shipped in ``optics/data/lenses`` (``load_lens`` takes them)."""
    folder = files("avubench.optics").joinpath("data/lenses")
    return tuple(sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml")))


def load_lens(path_or_name: str | Path) -> Prescription:
    """The prescription in the lens file ``path_or_name`` (``.toml``, or a Zemax ``.zmx``), or the
    shipped lens of that name (:func:`shipped_lenses`). Files over :data:`MAX_LENS_BYTES` are refused."""
    p = Path(path_or_name)
    if not p.exists() and str(path_or_name) in shipped_lenses():
        src = files("avubench.optics").joinpath(f"data/lenses/{path_or_name}.toml")
        return parse_lens(tomllib.loads(src.read_text(encoding="utf-8")), where=f"lens {path_or_name}")
    if not p.is_file():
        names = ", ".join(shipped_lenses())
        raise ValueError(f"lens {str(path_or_name)!r}: no such file, nor a shipped lens ({names})")
    size = p.stat().st_size
    if size > MAX_LENS_BYTES:
        raise ValueError(f"{p}: {size} bytes, a lens file is at most {MAX_LENS_BYTES}")
    if p.suffix.lower() == ".zmx":
        from avubench.optics.lens.zemax import read_zmx

        return read_zmx(p)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{p}: not a TOML file: {str(e).splitlines()[0]}") from None
    return parse_lens(data, where=str(p))
