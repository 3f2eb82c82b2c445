"""Fresnel transmittance of a refracting surface: uncoated, or with a single-layer coating.

Unpolarised light, ``T = 1 − (R_s + R_p)/2`` at each surface, the two polarisations' powers
averaged anew at every surface (the polarisation a surface leaves is not carried to the next:
the usual radiometric approximation, exact on the axis). Uncoated, ``R`` is Fresnel's; with a
:class:`Coating` (a film of index ``n_f`` and thickness ``d`` on every glass-to-air surface),

    R = (r₀₁² + r₁₂² + 2 r₀₁ r₁₂ cos 2δ) / (1 + r₀₁² r₁₂² + 2 r₀₁ r₁₂ cos 2δ),  δ = 2π n_f d cos θ_f / λ

per polarisation, with the amplitude coefficients ``r`` of the two faces of the film (non-absorbing,
real ``r``). Cemented (glass-to-glass) surfaces are uncoated. Angles enter through their cosines
(dimensionless); wavelengths in nm. Floats, numpy or drjit arrays alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["MGF2_QUARTER_WAVE", "Coating", "transmittance"]


@dataclass(frozen=True)
class Coating:
    """A single-layer antireflection film: its index ``index`` (dimensionless, dispersion neglected)
    and its physical thickness ``thickness_nm`` (nm)."""

    name: str
    index: float
    thickness_nm: float

    @classmethod
    def quarter_wave(cls, name: str, index: float, design_nm: float) -> Coating:
        """The film a quarter wave thick at ``design_nm`` (nm) at normal incidence."""
        return cls(name, index, design_nm / (4.0 * index))


#: MgF₂ (n = 1.38), a quarter wave at 550 nm: the classic single-layer coating.
MGF2_QUARTER_WAVE = Coating.quarter_wave("MgF2, quarter wave at 550 nm", 1.38, 550.0)


def _r_pair(na: Any, ca: Any, nb: Any, cb: Any) -> tuple[Any, Any]:
    """Amplitude reflection coefficients ``(r_s, r_p)`` of the interface a → b (cosines ``ca``, ``cb``)."""
    rs = (na * ca - nb * cb) / (na * ca + nb * cb)
    rp = (nb * ca - na * cb) / (nb * ca + na * cb)
    return rs, rp


def transmittance(
    n1: Any,
    n2: Any,
    cos_i: Any,
    cos_t: Any,
    xp: Any,
    coating: Coating | None = None,
    wavelength_nm: Any = 550.0,
) -> Any:
    """Power transmittance (0–1) of the surface from index ``n1`` into ``n2``, at incidence cosine
    ``cos_i`` and refraction cosine ``cos_t`` (both ≥ 0), with ``coating`` on it or none."""
    if coating is None:
        rs, rp = _r_pair(n1, cos_i, n2, cos_t)
        return 1.0 - 0.5 * (rs * rs + rp * rp)
    nf = coating.index
    sin2 = (n1 * n1) * (1.0 - cos_i * cos_i)  # (n sin θ)², the same in every layer
    cf = xp.sqrt(xp.maximum(1.0 - sin2 / (nf * nf), 0.0))
    cos2d = xp.cos(4.0 * 3.141592653589793 * nf * coating.thickness_nm * cf / wavelength_nm)
    rs01, rp01 = _r_pair(n1, cos_i, nf, cf)
    rs12, rp12 = _r_pair(nf, cf, n2, cos_t)
    total = 0.0
    for a, b in ((rs01, rs12), (rp01, rp12)):
        ab = 2.0 * a * b * cos2d
        total = total + (a * a + b * b + ab) / (1.0 + a * a * b * b + ab)
    return 1.0 - 0.5 * total
