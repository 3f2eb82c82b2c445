"""A real objective in the render: the CCD's reverse rays and the reticle's light traced through its
prescription, surface by surface.

:class:`LensCCD` stands beside :class:`~avubench.scenes.ccd.ThinLensCCD` with its interface
(``rays_at``, ``ray_through``): a reverse ray leaves a CCD pixel sample (the pixel → CCD point map is
:meth:`avubench.optics.camera.Camera.pixel_to_ccd_xy`, as for the thin lens) towards a point drawn
uniformly on a disk at the last vertex, and is traced out through every surface
(:meth:`avubench.optics.lens.objective.Objective.reverse`: vignetting by every semi-diameter and the
stop, Fresnel loss) into object space, where the scene (the mirror) takes it as it takes the thin
lens's rays. :class:`LensReticle` stands beside :class:`~avubench.scenes.source.CollimatedSource`:
a reverse ray that leaves the scene back into the ПО is traced in through the prescription to the
reticle's plane (the rear focal plane, reached through the beam splitter, or the CCD's conjugate:
:mod:`avubench.optics.lens.objective`) and sees the reticle's radiance there.

Radiometry (:mod:`avubench.optics.lens.objective`'s docstring): a sample of the disk of area ``A``
weighs ``A z_d²/r⁴ · T`` (sr), so that a pixel's mean of ``weight · L`` over its samples is its
irradiance (W m⁻²) and ``∫E dA`` over the CCD is the power the stop lets through towards it, less
the Fresnel losses. Both passes' Fresnel losses and vignetting are traced, so the lens's
transmission is in the image and the bench's ``source.objective_transmission`` stays for what the
prescription does not hold (1 by default). The reticle's peak radiance is set so that the beam
leaving the lens carries ``source.power_W``: ``L = P / (A_reticle · G)``, with ``G`` the étendue
through which the reticle's centre sees object space, Fresnel-weighted
(:meth:`~avubench.optics.lens.objective.Objective.etendue`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.optics.arrays import NUMPY
from avubench.optics.camera import Camera
from avubench.optics.forward import source_direction
from avubench.optics.instrument import Instrument
from avubench.optics.lens.objective import Objective, conjugate_reticle_offset
from avubench.optics.lens.spot import pupil_grid, spot
from avubench.optics.lens.trace import Rays
from avubench.optics.reticle import Reticle
from avubench.scenes.ccd import ThinLensCCD
from avubench.scenes.layout import Layout

__all__ = ["LensCCD", "LensReticle", "lens_blur_px", "lens_reach_px", "objective_of"]


def objective_of(inst: Instrument, lay: Layout | None = None) -> Objective:
    """The instrument's prescription (``inst.objective``, which must be set) placed in its ПО: the CCD
    ``inst.camera.defocus_m`` behind the rear focal plane, the reticle in that plane or, for
    ``source.reticle_plane = "ccd_conjugate"``, conjugate to the CCD through the lens, the mirror
    and the lens again (the chief ray's path lens → mirror → lens from ``lay``, else twice the
    mirror's distance; :func:`~avubench.optics.lens.objective.conjugate_reticle_offset`)."""
    if inst.objective is None:
        raise ValueError("objective_of: the instrument has the thin lens (inst.objective is None)")
    ob = Objective(inst.objective, inst.source.wavelength_nm, inst.camera.defocus_m)
    if inst.source.reticle_plane != "ccd_conjugate":
        return ob
    path = 2.0 * inst.mirror.distance_m
    if lay is not None:
        path = lay.chief_return(lay.C_PO_O.T @ source_direction(inst.camera, inst.reticle_m))[0]
    par = ob.paraxial
    front_focus = ob.entrance_pupil_z_m + par.ffl_m  # from the pupil, towards the object
    offset = conjugate_reticle_offset(par.efl_m, inst.camera.defocus_m, 0.5 * path - front_focus)
    return dataclasses.replace(ob, reticle_offset_m=offset)


def _half_diagonal_m(camera: Camera) -> float:
    """The farthest CCD point from the axis (the principal point), m."""
    cx, cy = camera.c_px
    corners = ((-0.5, -0.5), (camera.width_px - 0.5, -0.5), (-0.5, camera.height_px - 0.5),
               (camera.width_px - 0.5, camera.height_px - 0.5))  # fmt: skip
    return max(math.hypot(x - cx, y - cy) for x, y in corners) * camera.pixel_pitch_m


@dataclass(frozen=True)
class LensCCD:
    """The CCD behind ``objective``: reverse rays from its pixels traced through the prescription.

    ``camera`` maps pixels to CCD points (the camera the render traces, its pixels split for
    diffraction where they are); ``sample_radius_m``: the disk on the last vertex's plane the rays
    are drawn on (:meth:`~avubench.optics.lens.objective.Objective.sample_radius_m` for the whole CCD).
    """

    camera: Camera
    objective: Objective
    sample_radius_m: float

    @classmethod
    def of(cls, camera: Camera, objective: Objective) -> LensCCD:
        """The CCD of ``camera`` behind ``objective``, its sampling disk wide enough for every pixel."""
        return cls(camera, objective, objective.sample_radius_m(_half_diagonal_m(camera)))

    #: The pixel samples are the thin lens's (a pixel's position, then a point of the disk).
    rays_at = ThinLensCCD.rays_at

    def ray_through(self, mi: Any, dr: Any, x_px: Any, y_px: Any, lens_sample: Any) -> tuple[Any, Any, Any]:
        """The reverse ray from pixel position ``(x_px, y_px)`` through the disk point of ``lens_sample``.

        ``lens_sample``: a point of the unit square, mapped uniformly onto the sampling disk. Returns
        ``(o_PO, d_PO, weight)``: the ray leaving the lens's first surface and its unit direction
        (actual ПО frame, metres), and its irradiance weight ``A z_d²/r⁴ · T`` (sr; 0 where the ray is
        stopped, its origin and direction then any finite ray's); drjit arrays.
        """
        ob, R = self.objective, self.sample_radius_m
        px, py = self.camera.pixel_to_ccd_xy(x_px, y_px)
        a = mi.warp.square_to_uniform_disk_concentric(lens_sample) * R
        rays, g = ob.reverse(dr, px, py, ob.image_z_m, a.x, a.y)
        alive = rays.alive
        ox, oy, oz = ob.po_point(rays.x, rays.y, rays.z)
        dx, dy, dz = ob.po_direction(rays.dx, rays.dy, rays.dz)
        o = mi.Vector3f(dr.select(alive, ox, 0.0), dr.select(alive, oy, 0.0), dr.select(alive, oz, 0.0))
        d = mi.Vector3f(dr.select(alive, dx, 0.0), dr.select(alive, dy, 0.0), dr.select(alive, dz, 1.0))
        weight = dr.select(alive, (math.pi * R * R) * g * rays.throughput, 0.0)
        return o, d, weight


@functools.lru_cache(maxsize=8)
def _etendue(ob: Objective, z_m: float, x_m: float, y_m: float) -> float:
    """:meth:`~avubench.optics.lens.objective.Objective.etendue` of the point ``(x_m, y_m)`` of the
    plane ``z_m`` (lens frame, m), sr, kept: a frame at a new attitude sees the same reticle through
    the same lens (a quadrature of 0.05 s a frame otherwise)."""
    return ob.etendue(z_m, x_m, y_m)


@dataclass(frozen=True)
class LensReticle:
    """The lit reticle behind ``objective``, seen through it; peak radiance W m⁻² sr⁻¹.

    ``clip``: the returning rays are stopped by the semi-diameters and the stop on their way in
    (``effects.vignetting``; off, only a missed surface or total reflection stops them).
    """

    reticle: Reticle
    objective: Objective
    clip: bool
    peak_radiance_W_m2_sr: float
    #: The housing's glow is the thin lens's only (``effects.stray_light`` does not combine with a lens).
    housing: None = None

    @classmethod
    def of(cls, inst: Instrument, lay: Layout | None = None) -> LensReticle:
        """The instrument's reticle behind its prescription, its radiance set so that the beam leaving
        the lens carries ``inst.source.power_W`` (module docstring)."""
        ob = objective_of(inst, lay)
        ret = inst.source.reticle
        G = _etendue(ob, ob.reticle_z_m, *ret.centre_m)
        if not G > 0.0:
            raise ValueError(f"lens {ob.lens.name}: no light from the reticle's centre leaves the lens")
        return cls(ret, ob, inst.effects.vignetting, inst.source.power_W / (ret.area_m2 * G))

    def radiance(self, xp: Any, o_PO: Any, d_PO: Any) -> Any:
        """Radiance (W m⁻² sr⁻¹) seen by reverse rays leaving the scene from ``o_PO`` along unit ``d_PO``.

        ПО frame, metres (``.x .y .z`` arrays; ``xp``: :mod:`optics.arrays`, or the drjit module). A
        ray heading into the ПО (``d_z < 0``) is traced in through the prescription to the reticle's
        plane; it sees the reticle's radiance there times its Fresnel throughput, 0 where stopped.
        """
        ob = self.objective
        x, y, z = ob.po_point(o_PO.x, o_PO.y, o_PO.z)
        dx, dy, dz = ob.po_direction(d_PO.x, d_PO.y, d_PO.z)
        zero = 0.0 * x
        into = d_PO.z < 0.0
        rays = Rays(x, y, z, dx, dy, xp.select(into, dz, 1.0), into, 1.0 + zero, zero)
        out = ob.forward(xp, rays, ob.reticle_z_m, self.clip)
        L = self.reticle.profile(xp, out.x, out.y) * out.throughput * self.peak_radiance_W_m2_sr
        return xp.select(out.alive, L, 0.0)


def _wavelengths_nm(inst: Instrument, ob: Objective) -> list[float]:
    """The wavelengths an ROI allowance is taken at: the design wavelength and, with a spectrum
    (``inst.source.spectrum``), the spectrum's shortest and longest (the lens's colour), nm."""
    nm = [ob.wavelength_nm]
    if inst.source.spectrum is not None:
        nm += list(inst.source.spectrum.range_nm)
    return nm


def _reach_m(
    ob: Objective, cam: Camera, spots: dict[str, tuple[float, float]], wl: float, n_pupil: int
) -> float:
    """The farthest (m) a spot diagram of ``n_pupil`` rays across the pupil at ``wl`` nm lands from
    the thin lens's image of the same direction, over ``spots`` (pixel positions)."""
    zi = cam.image_distance_m
    reach = 0.0
    for xy in spots.values():
        u = cam.pixel_to_direction(np.asarray(xy, dtype=float))
        t = (-u[0] / u[2], -u[1] / u[2])
        s = spot(ob.lens, t, wl, n_pupil=n_pupil, defocus_m=ob.defocus_m, par=ob.paraxial)
        if len(s.x_m):
            reach = max(reach, float(np.max(np.hypot(s.x_m - zi * t[0], s.y_m - zi * t[1]))))
    return reach


def lens_reach_px(inst: Instrument, spots: dict[str, tuple[float, float]], n_pupil: int = 24) -> float:
    """How far (px) the prescription's light from a distant point can land from the thin lens's image of
    the same direction, at the farthest of ``spots`` (pixel positions): one pass in through the lens
    (its distortion, aberrations and the CCD's defocus), a spot diagram
    (:func:`~avubench.optics.lens.spot.spot`) of ``n_pupil`` rays across the pupil, their farthest
    from the thin lens's image, widened by the spacing of two rays, for those between; the largest
    over the wavelengths of :func:`_wavelengths_nm`. A star's ROI allowance
    (:func:`avubench.scenes.star.render_star`)."""
    ob, cam = objective_of(inst), inst.camera
    reach = max(_reach_m(ob, cam, spots, wl, n_pupil) for wl in _wavelengths_nm(inst, ob))
    return reach * (1.0 + 2.0 / n_pupil) / cam.pixel_pitch_m


def lens_blur_px(inst: Instrument, spots: dict[str, tuple[float, float]], n_pupil: int = 24) -> float:
    """How far (px) the prescription's light can land from the thin lens's image of the same direction,
    at the farthest of ``spots`` (pixel positions): the ROI's allowance for the lens's aberrations
    and distortion on both passes.

    The way in: the spot diagram of :func:`lens_reach_px`. The way out: the reticle's centre sends
    its beam through the lens not quite collimated (the lens's aberrations); the largest angle of
    its rays to the axis, times the image distance, adds. Each is widened by the spacing of two
    rays, for those between. With a spectrum, the largest of these over the design wavelength and
    the spectrum's shortest and longest (the lens's colour on both passes)."""
    ob0, cam = objective_of(inst), inst.camera
    zi = cam.image_distance_m
    blur = 0.0
    for wl in _wavelengths_nm(inst, ob0):
        ob = dataclasses.replace(ob0, trace_nm=wl)
        R = ob.sample_radius_m(0.0)
        gx, gy = pupil_grid(n_pupil)
        cx, cy = inst.source.reticle.centre_m
        out, _ = ob.reverse(NUMPY, cx, cy, ob.reticle_z_m, gx * R, gy * R)
        f = ob.paraxial.efl_m
        # The beam of the reticle's centre leaves along (−c, f); its rays' slopes about that direction.
        tx, ty = out.dx / out.dz - cx / f, out.dy / out.dz - cy / f
        spread = float(np.max(np.hypot(tx, ty)[out.alive], initial=0.0))
        reach = _reach_m(ob, cam, spots, wl, n_pupil)
        blur = max(blur, (reach + spread * zi) * (1.0 + 2.0 / n_pupil) / cam.pixel_pitch_m)
    return blur
