"""The built-in source's reticle, in the plane conjugate to the CCD (the focal plane).

A reticle point ``r = (r_x, r_y)`` (metres, PZS axes) sends its collimated beam along
``s = normalize(−r_x, −r_y, f)`` in the actual ПО frame (METHOD.md §7); a beam direction ``s``
comes from the point ``r(s) = −f·(s_x, s_y)/s_z``. The lit pattern is one of

- ``pinhole``: a uniformly lit disk of diameter ``diameter_m``;
- ``crosshair``: two uniformly lit bars, ``bar_length_m × bar_width_m``, crossed at the centre;
- ``gaussian``: a diffuser spot of Gaussian radiance profile, standard deviation ``sigma_m``.

``profile`` gives the radiance relative to the peak; it takes numpy or drjit arrays (``xp``,
see :mod:`optics.arrays`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["RETICLE_SHAPES", "Reticle"]

RETICLE_SHAPES = ("pinhole", "crosshair", "gaussian")


@dataclass(frozen=True)
class Reticle:
    """A lit reticle centred at ``centre_m`` in the focal plane of an objective of focal length f (m)."""

    focal_length_m: float
    centre_m: tuple[float, float]
    shape: str = "pinhole"
    diameter_m: float = 30e-6
    bar_length_m: float = 120e-6
    bar_width_m: float = 10e-6
    sigma_m: float = 10e-6

    def __post_init__(self) -> None:
        if self.shape not in RETICLE_SHAPES:
            raise ValueError(f"reticle shape must be one of {', '.join(RETICLE_SHAPES)}; got {self.shape!r}")

    @property
    def area_m2(self) -> float:
        """``∫ profile dA``, m²: the lit area (Gaussian: ``2πσ²``)."""
        if self.shape == "pinhole":
            return math.pi * self.diameter_m**2 / 4.0
        if self.shape == "crosshair":
            return 2.0 * self.bar_length_m * self.bar_width_m - self.bar_width_m**2
        return 2.0 * math.pi * self.sigma_m**2

    @property
    def half_extent_m(self) -> float:
        """Radius about the centre holding all the light, m (Gaussian: 5σ, 4e-6 of the peak)."""
        if self.shape == "pinhole":
            return self.diameter_m / 2.0
        if self.shape == "crosshair":
            return math.hypot(self.bar_length_m / 2.0, self.bar_width_m / 2.0)
        return 5.0 * self.sigma_m

    def point_of(self, sx: Any, sy: Any, sz: Any) -> tuple[Any, Any]:
        """Reticle point ``−f·(s_x, s_y)/s_z`` (m) of the beam direction ``s`` (ПО frame, ``s_z > 0``)."""
        return -self.focal_length_m * sx / sz, -self.focal_length_m * sy / sz

    def profile(self, xp: Any, rx: Any, ry: Any) -> Any:
        """Radiance at reticle point ``(rx, ry)`` (m) relative to the peak, in [0, 1]."""
        dx, dy = rx - self.centre_m[0], ry - self.centre_m[1]
        if self.shape == "pinhole":
            return xp.select(dx * dx + dy * dy <= (self.diameter_m / 2.0) ** 2, 1.0, 0.0)
        if self.shape == "crosshair":
            hl, hw = self.bar_length_m / 2.0, self.bar_width_m / 2.0
            ax, ay = xp.abs(dx), xp.abs(dy)
            on = ((ax <= hl) & (ay <= hw)) | ((ax <= hw) & (ay <= hl))
            return xp.select(on, 1.0, 0.0)
        return xp.exp((dx * dx + dy * dy) * (-0.5 / self.sigma_m**2))
