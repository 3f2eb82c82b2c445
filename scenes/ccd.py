"""The objective and the CCD: reverse rays from CCD pixels through an ideal thin lens.

This is the render's camera; Mitsuba's own sensors are not used. Their films map pixels by
their own convention (with ``look_at(up=+Y)`` along +Z, columns grow towards the camera's −X
and rows towards −Y), ``thinlens`` has no principal-point offset, and a crop window with
``perspective``'s offset renders misaligned (mitsuba3 #236). Here the pixel → CCD point
mapping is :meth:`optics.camera.Camera.pixel_to_ccd_xy`, the project's one place for it, so
the render follows METHOD.md §7 by construction; ``tests/scenes`` pins its sign.

The lens and its radiometry are :mod:`optics.thinlens` (the same functions give the
analytic reference images): lens samples are uniform on the entrance pupil, pixel samples
uniform on the pixel, so a pixel's mean irradiance is the mean of ``weight · L`` over its
samples, in W m⁻², ``L`` the object-side radiance the ray sees (the source's beam carries its
own profile, :meth:`scenes.source.CollimatedSource.radiance`); the weight is the object-side
``cos⁴`` (:func:`optics.thinlens.irradiance_weight`), so the CCD receives the beam's power.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from avubench.optics.camera import Camera
from avubench.optics.thinlens import irradiance_weight, object_slope

__all__ = ["ROI", "ThinLensCCD"]


@dataclass(frozen=True)
class ROI:
    """A block of pixels: columns ``x0 … x0 + width − 1``, rows ``y0 … y0 + height − 1``."""

    x0: int
    y0: int
    width: int
    height: int

    @property
    def size(self) -> int:
        """Number of pixels."""
        return self.width * self.height

    def slices(self) -> tuple[slice, slice]:
        """``(rows, cols)`` slices of a full frame, for ``img[rows, cols]``."""
        return slice(self.y0, self.y0 + self.height), slice(self.x0, self.x0 + self.width)


@dataclass(frozen=True)
class ThinLensCCD:
    """The CCD behind an ideal thin lens of entrance-pupil radius ``pupil_radius_m``."""

    camera: Camera
    pupil_radius_m: float

    def rays_at(
        self, mi: Any, dr: Any, sampler: Any, corner_x_px: Any, corner_y_px: Any, spp: int
    ) -> tuple[Any, Any, Any, Any, Any]:
        """Rays for ``spp`` samples of each of the pixels whose lower corners are ``corner_*_px``.

        ``corner_x_px``, ``corner_y_px``: numpy arrays, each pixel's ``(col − ½, row − ½)``;
        ``sampler`` is seeded for a wavefront of ``len(corner_x_px) · spp``, pixel-major. Returns
        ``(x_px, y_px, o_PO, d_PO, weight)``: each sample's pixel position, then as
        :meth:`ray_through`.
        """
        n = len(corner_x_px)
        idx = dr.arange(mi.UInt32, n * spp) // spp
        pos = sampler.next_2d()
        x_px = dr.gather(mi.Float, mi.Float(corner_x_px), idx) + pos.x
        y_px = dr.gather(mi.Float, mi.Float(corner_y_px), idx) + pos.y
        o, d, weight = self.ray_through(mi, dr, x_px, y_px, sampler.next_2d())
        return x_px, y_px, o, d, weight

    def ray_through(self, mi: Any, dr: Any, x_px: Any, y_px: Any, lens_sample: Any) -> tuple[Any, Any, Any]:
        """The reverse ray from pixel position ``(x_px, y_px)`` through the lens point of ``lens_sample``.

        ``lens_sample`` is a point of the unit square, mapped uniformly onto the pupil. Returns
        ``(o_PO, d_PO, weight)``: ray origin on the lens and unit direction (actual ПО frame,
        metres), and irradiance weight (sr: :func:`optics.thinlens.irradiance_weight`, by the
        ray's object-side slope); scalars or drjit arrays alike.
        """
        # A distorted objective: the sample's undistorted place, and its area ratio.
        x_px, y_px, area = self.camera.ideal_pixel_xy(x_px, y_px)
        px, py = self.camera.pixel_to_ccd_xy(x_px, y_px)
        R = self.pupil_radius_m
        a = mi.warp.square_to_uniform_disk_concentric(lens_sample) * R
        zi, f = self.camera.image_distance_m, self.camera.focal_length_m
        tx, ty = object_slope(px, py, a.x, a.y, f, zi)
        d = dr.normalize(mi.Vector3f(tx, ty, 1.0))
        return mi.Vector3f(a.x, a.y, 0.0), d, irradiance_weight(tx, ty, zi, R) * area
