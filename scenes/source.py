"""The built-in source at infinity, as the render sees it.

The reticle (:class:`optics.reticle.Reticle`) lies in the focal plane, so each of its points
sends a collimated beam: the source is modelled *at infinity*, exactly, with no parallax
error at all. A reverse ray leaving the scene along ``d`` sees the light that travels along
``s = −d`` with the radiance of the reticle point ``r(s)``. The beam's footprint is imposed
where it physically is: light exists only where it left through the entrance pupil, so a
returning ray is lit only if it crosses the lens plane inside the pupil (unless
``effects.vignetting`` is off).

Radiometry: the reticle's peak radiance ``L`` gives the beam power ``P = L · A · π sin²θ``
leaving the pupil, with ``A = ∫ profile dA`` and ``sin²θ = R² / (R² + f²)`` (pupil radius R),
so ``L = P / (A · π sin²θ)``, W m⁻² sr⁻¹.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from bench.config import BenchConfig
from optics.reticle import Reticle
from optics.units import MM, NM, UM

__all__ = ["CollimatedSource", "reticle_of"]


def reticle_of(bench: BenchConfig) -> Reticle:
    """The bench's reticle, in metres."""
    s = bench.source
    return Reticle(
        focal_length_m=bench.camera.focal_length_mm * MM,
        centre_m=bench.reticle_m(),
        shape=s.reticle_shape,
        diameter_m=s.reticle_diameter_um * UM,
        bar_length_m=s.crosshair_length_um * UM,
        bar_width_m=s.crosshair_width_um * UM,
        sigma_m=s.reticle_sigma_um * UM,
    )


@dataclass(frozen=True)
class CollimatedSource:
    """The lit reticle at infinity behind a pupil of radius ``pupil_radius_m``; peak radiance W m⁻² sr⁻¹."""

    reticle: Reticle
    pupil_radius_m: float
    clip_at_pupil: bool
    peak_radiance_W_m2_sr: float

    @classmethod
    def from_bench(cls, bench: BenchConfig) -> CollimatedSource:
        """The bench's source, its radiance set by ``source.power_nw``."""
        ret = reticle_of(bench)
        f, R = ret.focal_length_m, bench.camera.entrance_pupil_mm * MM / 2.0
        sin2 = R * R / (R * R + f * f)
        L = bench.source.power_nw * NM / (ret.area_m2 * math.pi * sin2)
        return cls(ret, R, bench.effects.vignetting, L)

    def radiance(self, xp: Any, o_PO: Any, d_PO: Any) -> Any:
        """Radiance (W m⁻² sr⁻¹) seen by reverse rays leaving the scene from ``o_PO`` along unit ``d_PO``.

        PO frame, metres; drjit or numpy arrays with ``.x .y .z`` (``xp``: :mod:`optics.arrays`).
        The ray must head into the ПО (``d_z < 0``); the light travels along ``s = −d``.
        """
        into = d_PO.z < 0.0
        sz = xp.maximum(-d_PO.z, 1e-30)
        rx, ry = self.reticle.point_of(-d_PO.x, -d_PO.y, sz)
        L = xp.select(into, self.reticle.profile(xp, rx, ry), 0.0) * self.peak_radiance_W_m2_sr
        if self.clip_at_pupil:
            t = -o_PO.z / xp.select(into, d_PO.z, -1.0)
            px, py = o_PO.x + t * d_PO.x, o_PO.y + t * d_PO.y
            L = xp.select((t > 0.0) & (px * px + py * py <= self.pupil_radius_m**2), L, 0.0)
        return L
