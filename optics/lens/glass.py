"""Optical glasses: the refractive index of a catalogue glass by its Sellmeier formula.

``n²(λ) − 1 = Σᵢ Bᵢ λ² / (λ² − Cᵢ)`` with λ in µm (``Cᵢ`` in µm²), the index relative to air,
as the makers' catalogues and every lens-design code give it. The coefficients ship in
``optics/data/glasses.toml`` (its header names the source: the SCHOTT and OHARA catalogues);
``"air"`` is the medium of index 1 between the elements.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from functools import cache
from importlib.resources import files
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["AIR", "D_LINE_NM", "Glass", "catalog", "glass", "refractive_index"]

#: The name of the medium between elements (index 1, relative to air).
AIR = "air"
#: The helium d line, nm: the wavelength of the catalogues' nd.
D_LINE_NM = 587.5618


@dataclass(frozen=True)
class Glass:
    """A catalogue glass: its Sellmeier coefficients ``B`` (dimensionless) and ``C_um2`` (µm²), the
    wavelength range of the maker's fit (µm), and the catalogue's ``nd`` and Abbe number ``vd``."""

    name: str
    maker: str
    catalog: str
    nd: float
    vd: float
    B: tuple[float, float, float]
    C_um2: tuple[float, float, float]
    range_um: tuple[float, float]

    def index(self, wavelength_nm: Any, xp: Any = None) -> Any:
        """Refractive index at ``wavelength_nm`` (nm; a float, or a numpy or drjit array alike).

        A float outside the maker's fit range is refused (the formula extrapolates badly); arrays
        are not checked here (the caller checks the wavelengths it draws)."""
        if isinstance(wavelength_nm, (int, float)):
            lo, hi = self.range_um
            if not lo * 1e3 <= wavelength_nm <= hi * 1e3:
                raise ValueError(
                    f"glass {self.name}: wavelength {wavelength_nm} nm outside its Sellmeier fit "
                    f"({lo * 1e3:g}–{hi * 1e3:g} nm)"
                )
            sqrt: Any = math.sqrt
        else:
            from avubench.optics.arrays import namespace

            sqrt = (xp or namespace(wavelength_nm)).sqrt
        l2 = (wavelength_nm * 1e-3) * (wavelength_nm * 1e-3)
        s = 1.0
        for b, c in zip(self.B, self.C_um2, strict=True):
            s = s + b * l2 / (l2 - c)
        return sqrt(s)


def _triple(name: str, key: str, value: Any, n: int = 3) -> tuple[float, ...]:
    if not (isinstance(value, list) and len(value) == n and all(isinstance(v, (int, float)) for v in value)):
        raise ValueError(f"glasses.toml: [{name}] {key}: {n} numbers expected, got {value!r}")
    return tuple(float(v) for v in value)


@cache
def catalog() -> dict[str, Glass]:
    """Every shipped glass by its catalogue name (``optics/data/glasses.toml``)."""
    data = tomllib.loads(files("avubench.optics").joinpath("data/glasses.toml").read_text(encoding="utf-8"))
    out = {}
    for name, g in data.items():
        out[name] = Glass(
            name=name,
            maker=str(g["maker"]),
            catalog=str(g["catalog"]),
            nd=float(g["nd"]),
            vd=float(g["vd"]),
            B=_triple(name, "B", g["B"]),  # type: ignore[arg-type]
            C_um2=_triple(name, "C_um2", g["C_um2"]),  # type: ignore[arg-type]
            range_um=_triple(name, "range_um", g["range_um"], 2),  # type: ignore[arg-type]
        )
    return out


def glass(name: str) -> Glass:
    """The catalogue glass ``name`` (exact catalogue spelling, e.g. ``"N-BK7"``, ``"S-LAH66"``)."""
    cat = catalog()
    if name not in cat:
        raise ValueError(f"unknown glass {name!r}: the catalog has {', '.join(sorted(cat))}")
    return cat[name]


def refractive_index(name: str, wavelength_nm: Any, xp: Any = None) -> Any:
    """Index (relative to air) of glass ``name`` at ``wavelength_nm`` (nm); 1 for :data:`AIR`."""
    if name == AIR:
        return 1.0
    return glass(name).index(wavelength_nm, xp)
