"""Optical constants of the mirror coatings, at the source wavelength.

The complex refractive index ``n + ik`` comes from the tables that Mitsuba ships
(``mitsuba/data/ior/<material>.{eta,k}.spd``, wavelengths in nm), linearly interpolated at
the wavelength, so that an RGB render uses the same monochromatic constants as a spectral one.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

__all__ = ["conductor_ior", "normal_reflectance"]


def _ior_dir() -> Path:
    import mitsuba

    return Path(mitsuba.__file__).parent / "data" / "ior"


@cache
def _table(material: str, part: str) -> tuple[np.ndarray, np.ndarray]:
    path = _ior_dir() / f"{material}.{part}.spd"
    try:
        data = np.loadtxt(path, comments="#")
    except OSError:
        raise ValueError(f"no optical constants for material {material!r} ({path} is missing)") from None
    return data[:, 0], data[:, 1]


def conductor_ior(material: str, wavelength_nm: float) -> tuple[float, float]:
    """``(n, k)`` of a conductor at ``wavelength_nm`` (nm), from Mitsuba's tables."""
    out = []
    for part in ("eta", "k"):
        wl, v = _table(material, part)
        if not wl[0] <= wavelength_nm <= wl[-1]:
            raise ValueError(
                f"source.wavelength_nm = {wavelength_nm:g} is outside the {material} table "
                f"({wl[0]:.0f}–{wl[-1]:.0f} nm)"
            )
        out.append(float(np.interp(wavelength_nm, wl, v)))
    return out[0], out[1]


def normal_reflectance(n: float, k: float, outside_ior: float = 1.0) -> float:
    """Reflectance at normal incidence of a conductor ``n + ik`` seen from a medium of index ``outside_ior``.

    ``R = ((n − n₀)² + k²) / ((n + n₀)² + k²)``.
    """
    return ((n - outside_ior) ** 2 + k * k) / ((n + outside_ior) ** 2 + k * k)
