"""A prescription placed in the ПО: its CCD, its reticle, and the rays between them and object space.

Frames, metres. The lens frame is :mod:`avubench.optics.lens.prescription`'s (``z`` along the axis,
light from the object towards ``+z``, the first vertex at 0). The ПО frame is the thin lens's
(:mod:`avubench.optics.thinlens`, METHOD.md §7): the entrance pupil at the origin, object space
towards ``+Z_PO``, the CCD behind it. The two share ``x, y`` (the PZS axes: the image of the slopes
``t`` at ``+EFL·t`` is METHOD.md §7's ``−f·u_xy/u_z`` for ``u = (−t, 1)``), and
``z_PO = z_EP − z_lens`` with ``z_EP`` the paraxial entrance pupil's place in the lens frame; a
direction's ``z`` changes sign. (The map is a reflection; the trace uses dot products only, which
it keeps.)

Planes, lens frame: the CCD at ``z_last + BFL + δ`` (:attr:`Objective.image_z_m`; δ the camera's
defocus); the reticle (reached through the beam splitter, unfolded) in the rear focal plane
``z_last + BFL``, or, conjugate to the CCD through the lens, the mirror and the lens again, at
``z_last + BFL + x′`` with Newton's ``x·x′ = −f²`` twice: the CCD's conjugate lies ``f²/δ`` ahead
of the front focal point F, the mirror ``m`` ahead of F mirrors it to ``2m − f²/δ``, so
``x′ = f²δ/(2mδ − f²)`` (about ``−δ``; for a lens of zero thickness, exactly the thin lens's
:func:`~avubench.optics.thinlens.conjugate_reticle_distance`).

Radiometry: a point ``P`` of an image-side plane (the CCD, the reticle) sees object space through
the lens; rays from it are drawn uniformly over a disk of area ``A`` on the last vertex's plane, at
axial distance ``z_d`` from P, wide enough to hold every ray the last surface lets through
(:meth:`Objective.sample_radius_m`). The irradiance at P of radiance ``L`` arriving along those
rays is ``E = ∫ L cos θ dω`` with ``dω = cos θ dA / r²`` and ``cos θ = z_d / r`` (both planes are
normal to the axis): ``E = ∫ L z_d² / r⁴ dA``, so each uniform sample weighs ``A z_d² / r⁴``
(sr), times its Fresnel throughput ``T`` through every surface, and 0 where a semi-diameter or the
stop stops it. Radiance is invariant along a ray between media of one index (object and image
space are air), so this weight carries the object-space radiance to the CCD exactly: integrated
over the CCD, ``∫E dA`` is the power the stop lets through towards it, less the Fresnel losses.
:meth:`Objective.etendue` is the same integral, computed by quadrature: the projected solid angle
(sr) through which a point sees object space, ``∫ T^power z_d²/r⁴ dA`` over the lit part of the disk.

Arrays: numpy or drjit alike (``xp``, :mod:`avubench.optics.arrays`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.fresnel import Coating
from avubench.optics.lens.paraxial import ParaxialFigures, paraxial_figures
from avubench.optics.lens.prescription import Prescription
from avubench.optics.lens.trace import Rays, to_plane, trace

__all__ = ["Objective", "conjugate_reticle_offset"]


def conjugate_reticle_offset(efl_m: float, defocus_m: float, mirror_from_front_focus_m: float) -> float:
    """``x′`` (m, along the light from the lens): where the reticle conjugate to a CCD ``δ`` behind the
    rear focal point lies, from the rear focal point, for a flat mirror ``m`` ahead of the front
    focal point (module docstring): ``f²δ/(2mδ − f²)``; 0 at δ = 0."""
    f2, d, m = efl_m * efl_m, defocus_m, mirror_from_front_focus_m
    return f2 * d / (2.0 * m * d - f2)


@dataclass(frozen=True)
class Objective:
    """``lens`` at ``wavelength_nm`` (nm) in the ПО, its CCD ``defocus_m`` (m) behind the rear focal
    plane, its reticle ``reticle_offset_m`` (m) behind it (0: the focal plane; see
    :func:`conjugate_reticle_offset`); ``coating`` on its glass-to-air surfaces (None: uncoated).

    ``trace_nm``: the wavelengths (nm) :meth:`reverse` and :meth:`forward` trace at, a float or one
    per ray (an array of the rays' type: a source's spectrum drawn per path); None: ``wavelength_nm``.
    The planes (CCD, reticle, pupil) stay those of ``wavelength_nm``, the design wavelength."""

    lens: Prescription
    wavelength_nm: float
    defocus_m: float = 0.0
    reticle_offset_m: float = 0.0
    coating: Coating | None = None
    trace_nm: Any = None

    @property
    def traced_nm(self) -> Any:
        """The wavelengths the rays are traced at, nm (:attr:`trace_nm`, else :attr:`wavelength_nm`)."""
        return self.wavelength_nm if self.trace_nm is None else self.trace_nm

    @cached_property
    def paraxial(self) -> ParaxialFigures:
        """The lens's paraxial figures at :attr:`wavelength_nm`."""
        return paraxial_figures(self.lens, self.wavelength_nm)

    @property
    def entrance_pupil_z_m(self) -> float:
        """The paraxial entrance pupil's place in the lens frame, m: the ПО frame's origin."""
        return self.paraxial.entrance_pupil_z_m

    @property
    def focal_plane_z_m(self) -> float:
        """The rear focal plane, lens frame, m: ``z_last + BFL``."""
        return self.lens.track_m + self.paraxial.bfl_m

    @property
    def image_z_m(self) -> float:
        """The CCD's plane, lens frame, m: the rear focal plane plus the defocus."""
        return self.focal_plane_z_m + self.defocus_m

    @property
    def reticle_z_m(self) -> float:
        """The reticle's plane, lens frame, m."""
        return self.focal_plane_z_m + self.reticle_offset_m

    @property
    def sample_z_m(self) -> float:
        """The plane of the disk that rays from an image-side point are drawn on: the last vertex's, m."""
        return self.lens.track_m

    def sample_radius_m(self, half_diagonal_m: float) -> float:
        """Radius (m) of the disk about the axis on :attr:`sample_z_m` that every ray from an image-side
        point within ``half_diagonal_m`` of the axis, at the CCD's or the reticle's plane, crosses
        before it reaches the last surface inside its semi-diameter: the semi-diameter plus the
        last surface's sag there times the steepest such ray's slope."""
        last = self.lens.surfaces[-1]
        sd = last.semi_diameter_m
        sag = abs(float(last.sag(sd * sd)))
        z_d = min(self.image_z_m, self.reticle_z_m) - self.sample_z_m - sag
        if z_d <= 0.0:
            raise ValueError(f"lens {self.lens.name}: the image-side plane lies inside the last surface")
        return sd + sag * (sd + half_diagonal_m) / z_d

    # --- frames ------------------------------------------------------------------------
    def po_point(self, x: Any, y: Any, z: Any) -> tuple[Any, Any, Any]:
        """A point between the lens frame and the ПО frame (either way: the map is its own inverse), m."""
        return x, y, self.entrance_pupil_z_m - z

    @staticmethod
    def po_direction(dx: Any, dy: Any, dz: Any) -> tuple[Any, Any, Any]:
        """A direction between the lens frame and the ПО frame (either way)."""
        return dx, dy, -dz

    # --- rays --------------------------------------------------------------------------
    def reverse(
        self, xp: Any, px: Any, py: Any, z_from_m: float, ax: Any, ay: Any, clip: bool = True
    ) -> tuple[Rays, Any]:
        """The rays from image-side points ``(px, py)`` on the plane ``z_from_m`` (lens frame, m) through
        ``(ax, ay)`` on :attr:`sample_z_m`, traced out through every surface (semi-diameters and stop
        where ``clip``, total reflection, Fresnel loss): ``(rays in object space, lens frame;
        geometric weight z_d²/r⁴ in m⁻², the sample's share of the projected solid angle per unit
        disk area)``."""
        z_d = z_from_m - self.sample_z_m
        ex, ey = ax - px, ay - py
        r2 = ex * ex + ey * ey + z_d * z_d
        inv = 1.0 / xp.sqrt(r2)
        zero = 0.0 * ex
        start = Rays(px + zero, py + zero, z_from_m + zero, ex * inv, ey * inv, -z_d * inv,
                     zero == zero, 1.0 + zero, zero)  # fmt: skip
        out = trace(self.lens, start, self.traced_nm, xp=xp, reverse=True, coating=self.coating, clip=clip)
        return out, z_d * z_d / (r2 * r2)

    def forward(self, xp: Any, rays: Rays, z_to_m: float, clip: bool = True) -> Rays:
        """``rays`` (object space, lens frame) traced in through every surface to the plane ``z_to_m``
        (lens frame, m); ``clip``: stopped by the semi-diameters and the stop (else only by a missed
        surface or total reflection)."""
        out = trace(self.lens, rays, self.traced_nm, xp=xp, coating=self.coating, clip=clip)
        return to_plane(out, z_to_m)

    def etendue(
        self, z_from_m: float, px: float = 0.0, py: float = 0.0, power: int = 1, n_azimuth: int = 64,
        n_radius: int = 32,
    ) -> float:  # fmt: skip
        """``∫ T^power z_d²/r⁴ dA`` (sr): the projected solid angle through which the image-side point
        ``(px, py)`` of the plane ``z_from_m`` (lens frame, m) sees object space, each ray weighted by
        its Fresnel throughput ``T`` to the ``power`` (module docstring).

        By quadrature in polar coordinates about the axis on :attr:`sample_z_m`: along each of
        ``n_azimuth`` azimuths, the lit radius found by bisection (to 10⁻¹² of the disk), then
        Gauss–Legendre of ``n_radius`` nodes over it. The lit region must be star-shaped about the
        axis (a point near the axis: the stop's image is a convex disk about it)."""
        r_max = self.sample_radius_m(math.hypot(px, py))
        phi = (np.arange(n_azimuth) + 0.5) * (2.0 * math.pi / n_azimuth)
        c, s = np.cos(phi), np.sin(phi)

        def lit(rho: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[Any, Any, Any]:
            rays, g = self.reverse(NUMPY, px, py, z_from_m, rho * c, rho * s)
            return rays.alive, rays.throughput, g

        lo, hi = np.zeros(n_azimuth), np.full(n_azimuth, r_max)
        if not np.all(lit(lo, c, s)[0]):
            return 0.0
        for _ in range(42):  # 2⁻⁴² of the disk's radius
            mid = 0.5 * (lo + hi)
            ok = lit(mid, c, s)[0]
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        x, w = np.polynomial.legendre.leggauss(n_radius)
        rho = 0.5 * lo[:, None] * (x[None, :] + 1.0)
        alive, thr, g = lit(rho.ravel(), np.repeat(c, n_radius), np.repeat(s, n_radius))
        f = np.where(alive, thr**power * g, 0.0).reshape(n_azimuth, n_radius) * rho
        return float(np.sum(f * (0.5 * lo[:, None] * w[None, :])) * (2.0 * math.pi / n_azimuth))
