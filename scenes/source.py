"""The built-in source at infinity, as the render sees it.

The reticle (:class:`optics.reticle.Reticle`) lies in the focal plane, so each of its points
sends a collimated beam: the source is modelled *at infinity*, exactly, with no parallax
error at all. A reverse ray leaving the scene along ``d`` sees the light that travels along
``s = −d`` with the radiance of the reticle point ``r(s)``. The beam's footprint is imposed
where it physically is: light exists only where it left through the entrance pupil, so a
returning ray is lit only if it crosses the lens plane inside the pupil (unless
``effects.vignetting`` is off).

Stray light (``effects.stray_light``): where the returning beam misses the pupil it lands on
the housing's front face, a Lambertian annulus in the lens plane out to
``camera.housing_diameter_mm``. A reverse ray that crosses the lens plane there sees the
housing's radiance ``ρ/π · E(h)``, with ``E(h)`` the irradiance of the returned beam at that
point: next-event estimation through the (flat, first-surface) mirror, in closed form — from
``h`` back along the main return to the mirror, then along the outgoing beam to the lens
plane, which must lie in the pupil (:class:`HousingGlow`). The glow reaches the CCD through
the mirror, far out of focus.

Where the reticle sits (``source.reticle_plane``): ``"focal"``, in the focal plane, so each
point sends a collimated beam and a reverse ray's direction alone names its reticle point; the
return focuses at f, the CCD sits at ``f + δ``, and the spot is as defocused as a star's
(clipping by the pupil moves its centroid, :func:`avubench.scenes.lit.vignetting_shift_px`).
``"ccd_conjugate"``: at ``z_r`` behind the lens (:func:`avubench.optics.thinlens.conjugate_reticle_distance`,
about ``f − δ``), so the beam is not quite collimated and the lens, the mirror and the lens
again image the reticle sharply onto the CCD: a reverse ray's reticle point is
``q = a·(1 − z_r/f) − z_r·t`` from its slope ``t`` and its pupil point ``a``
(:mod:`avubench.optics.thinlens`). The housing's glow (stray light) keeps the collimated
model in both.

Radiometry: the reticle's peak radiance ``L`` gives the beam power ``P = L · A · π sin²θ``
leaving the pupil, with ``A = ∫ profile dA`` and ``sin²θ = R² / (R² + z_r²)`` (pupil radius R,
reticle distance ``z_r``, f in the focal plane), so ``L = P / (A · π sin²θ)``, W m⁻² sr⁻¹: the
stated power leaves the pupil in both planes. The beam carries its own profile: a reverse ray
that crosses the lens plane at ``a`` sees the reticle's radiance times
:func:`avubench.optics.thinlens.beam_radiance` (the ``cos⁴`` about its reticle point with which
the thin lens spreads the beam over the pupil, carried into object space), so that the power
the CCD receives (:func:`avubench.optics.thinlens.irradiance_weight`) is the power that left the
pupil and came back inside it, weighted where it left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from avubench.optics.forward import source_direction
from avubench.optics.instrument import Instrument
from avubench.optics.reticle import Reticle
from avubench.optics.thinlens import beam_radiance, conjugate_reticle_distance
from avubench.scenes.layout import Layout

__all__ = ["CollimatedSource", "HousingGlow"]


@dataclass(frozen=True)
class HousingGlow:
    """The housing face lit by the returned beam; ПО frame, metres, lens centre at the origin.

    ``s_PO``: the outgoing beam's direction (reticle centre), leaving a pupil of radius
    ``pupil_radius_m``; ``v_PO``: the main return's
    direction of travel; the mirror plane by its centre and unit normal, its clear aperture by
    in-plane axes and half-size (disk radius or square half-side); ``beam_irradiance``:
    W m⁻² of the returned beam (the beam's power over the pupil area, times the coating's
    reflectance).
    """

    outer_radius_m: float
    pupil_radius_m: float
    reflectance: float
    beam_irradiance_W_m2: float
    s_PO: tuple[float, float, float]
    v_PO: tuple[float, float, float]
    mirror_centre_PO: tuple[float, float, float]
    mirror_normal_PO: tuple[float, float, float]
    mirror_x_PO: tuple[float, float, float]
    mirror_y_PO: tuple[float, float, float]
    mirror_half_size_m: float
    mirror_disk: bool

    def radiance(self, xp: Any, hx: Any, hy: Any) -> Any:
        """Radiance (W m⁻² sr⁻¹) of the housing point ``(hx, hy, 0)`` (lens plane); 0 where unlit."""

        def dot(a: tuple[Any, Any, Any], b: tuple[float, float, float]) -> Any:
            return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

        c, n, v, s = self.mirror_centre_PO, self.mirror_normal_PO, self.v_PO, self.s_PO
        # Back along the return to the mirror plane: m = h − t·v.
        t = ((hx - c[0]) * n[0] + (hy - c[1]) * n[1] - c[2] * n[2]) / dot(v, n)
        m = (hx - t * v[0], hy - t * v[1], -t * v[2])
        rel = (m[0] - c[0], m[1] - c[1], m[2] - c[2])
        mx, my = dot(rel, self.mirror_x_PO), dot(rel, self.mirror_y_PO)
        h = self.mirror_half_size_m
        on = (mx * mx + my * my <= h * h) if self.mirror_disk else ((xp.abs(mx) <= h) & (xp.abs(my) <= h))
        # Back along the outgoing beam to the lens plane: a = m − u·s, a_z = 0.
        u = m[2] / s[2]
        ax, ay = m[0] - u * s[0], m[1] - u * s[1]
        lit = on & (ax * ax + ay * ay <= self.pupil_radius_m**2)
        cos_in = abs(v[2])
        return xp.select(lit, self.reflectance / math.pi * self.beam_irradiance_W_m2 * cos_in, 0.0)


@dataclass(frozen=True)
class CollimatedSource:
    """The lit reticle at infinity behind a pupil of radius ``pupil_radius_m``; peak radiance W m⁻² sr⁻¹."""

    reticle: Reticle
    pupil_radius_m: float
    clip_at_pupil: bool
    peak_radiance_W_m2_sr: float
    housing: HousingGlow | None = None
    #: The reticle plane's distance behind the lens (m) when it is not the focal plane.
    reticle_distance_m: float | None = None

    @classmethod
    def of(cls, inst: Instrument, lay: Layout | None = None) -> CollimatedSource:
        """The instrument's source, its radiance set by the beam power ``inst.source.power_W``.

        ``lay``: the bench state's layout, whose chief ray's path lens → mirror → lens places a
        ``"ccd_conjugate"`` reticle (:meth:`scenes.layout.Layout.chief_return`); without it the
        path is twice the mirror's distance.
        """
        ret = inst.source.reticle
        f, R = ret.focal_length_m, inst.pupil_radius_m
        z = None
        if inst.source.reticle_plane == "ccd_conjugate":
            d = 2.0 * inst.mirror.distance_m
            if lay is not None:
                d = lay.chief_return(lay.C_PO_O.T @ source_direction(inst.camera, inst.reticle_m))[0]
            z = conjugate_reticle_distance(f, inst.camera.image_distance_m, d)
        zr = f if z is None else z
        sin2 = R * R / (R * R + zr * zr)
        L = inst.source.power_W / (ret.area_m2 * math.pi * sin2)
        return cls(ret, R, inst.effects.vignetting, L, reticle_distance_m=z)

    def radiance(self, xp: Any, o_PO: Any, d_PO: Any) -> Any:
        """Radiance (W m⁻² sr⁻¹) seen by reverse rays leaving the scene from ``o_PO`` along unit ``d_PO``.

        ПО frame, metres; drjit or numpy arrays with ``.x .y .z`` (``xp``: :mod:`optics.arrays`).
        The ray must head into the ПО (``d_z < 0``); the light travels along ``s = −d``.
        """
        into = d_PO.z < 0.0
        sz = xp.maximum(-d_PO.z, 1e-30)
        rx, ry = self.reticle.point_of(-d_PO.x, -d_PO.y, sz)
        # Where the ray crosses the lens plane (a point of the pupil when it is lit).
        t = -o_PO.z / xp.select(into, d_PO.z, -1.0)
        px, py = o_PO.x + t * d_PO.x, o_PO.y + t * d_PO.y
        if self.reticle_distance_m is not None:  # q = a·(1 − z_r/f) − z_r·t, t = −point_of/f
            m = self.reticle_distance_m / self.reticle.focal_length_m
            rx, ry = m * rx + (1.0 - m) * px, m * ry + (1.0 - m) * py
        # The beam's object-side radiance where it left the lens plane, along s (slope s_xy/s_z).
        beam = beam_radiance(px, py, -d_PO.x / sz, -d_PO.y / sz, self.reticle.focal_length_m)
        L = xp.select(into, self.reticle.profile(xp, rx, ry) * beam, 0.0) * self.peak_radiance_W_m2_sr
        if self.clip_at_pupil:
            r2 = px * px + py * py
            ahead = t > 0.0
            L = xp.select(ahead & (r2 <= self.pupil_radius_m**2), L, 0.0)
            if self.housing is not None:
                on_face = ahead & (r2 > self.pupil_radius_m**2) & (r2 <= self.housing.outer_radius_m**2)
                L += xp.select(on_face, self.housing.radiance(xp, px, py), 0.0)
        return L
