"""Angle and length unit conversions (internal units: radians and metres)."""

from __future__ import annotations

import math

__all__ = [
    "ARCSEC",
    "DEG",
    "MM",
    "NM",
    "NW",
    "UM",
    "arcsec",
    "deg",
    "to_arcsec",
    "to_deg",
]

#: One arcsecond, in radians.
ARCSEC = math.pi / (180.0 * 3600.0)
#: One degree, in radians.
DEG = math.pi / 180.0
#: One millimetre, one micrometre and one nanometre, in metres.
MM = 1e-3
UM = 1e-6
NM = 1e-9
#: One nanowatt, in watts.
NW = 1e-9


def arcsec(value: float) -> float:
    """Arcseconds → radians."""
    return value * ARCSEC


def deg(value: float) -> float:
    """Degrees → radians."""
    return value * DEG


def to_arcsec(value: float) -> float:
    """Radians → arcseconds."""
    return value / ARCSEC


def to_deg(value: float) -> float:
    """Radians → degrees."""
    return value / DEG
