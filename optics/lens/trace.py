"""Real rays through a prescription, surface by surface: exact intersections, Snell's law, vignetting.

Lens frame and units of :mod:`avubench.optics.lens.prescription` (metres; ``z`` along the axis,
first vertex at 0). A :class:`Rays` bundle holds component arrays (numpy or drjit alike: the
functions take an ``xp`` namespace, :mod:`avubench.optics.arrays`): positions, unit directions,
whether each ray still lives, its Fresnel throughput and its optical path length.

At each surface the ray is carried to the vertex plane, then to the conic by the quadric's
closed-form root nearest the vertex, ``t = −C/(b + sign(b)·√(b² − A·C))``, then to the even
asphere by :data:`NEWTON_STEPS` Newton steps on ``sag(r²) − z``; refracted by Snell's law in
vector form, ``d′ = μ d + (cos θ_t − μ cos θ_i) N`` (``μ = n₁/n₂``, ``N`` the unit normal along
the ray); stopped where it misses the surface, falls outside the semi-diameter (the stop's
included) or is totally reflected; its throughput multiplied by the surface's Fresnel
transmittance (:mod:`avubench.optics.lens.fresnel`). ``reverse=True`` traces from the image
side out (the render's reverse rays, travelling towards ``−z``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from avubench.optics.arrays import namespace
from avubench.optics.lens.fresnel import Coating, transmittance
from avubench.optics.lens.glass import AIR
from avubench.optics.lens.prescription import Prescription

__all__ = ["NEWTON_STEPS", "Rays", "to_plane", "trace"]

#: Newton steps from the conic's root to an even asphere (quadratic convergence: 1e-15 m from a
#: start within a micrometre after four; a fixed count, so the one code runs in a drjit kernel).
NEWTON_STEPS = 6


@dataclass(frozen=True)
class Rays:
    """A bundle of rays, lens frame (metres): positions ``x, y, z``, unit directions ``dx, dy, dz``,
    ``alive`` (bool), Fresnel ``throughput`` (0–1) and optical path length ``opl`` (m) from where
    they started; arrays of one type (numpy or drjit), or floats."""

    x: Any
    y: Any
    z: Any
    dx: Any
    dy: Any
    dz: Any
    alive: Any
    throughput: Any
    opl: Any


def to_plane(rays: Rays, z_m: float, n: float = 1.0) -> Rays:
    """The rays carried to the plane ``z = z_m`` (m) in a medium of index ``n`` (their path grows by
    ``n·t``)."""
    t = (z_m - rays.z) / rays.dz
    return replace(
        rays, x=rays.x + t * rays.dx, y=rays.y + t * rays.dy, z=rays.z + t * rays.dz, opl=rays.opl + n * t
    )


def trace(
    lens: Prescription,
    rays: Rays,
    wavelength_nm: Any,
    *,
    xp: Any = None,
    reverse: bool = False,
    coating: Coating | None = None,
    clip: bool = True,
    surfaces: Sequence[int] | None = None,
    record: list[Rays] | None = None,
) -> Rays:
    """``rays`` refracted through the surfaces of ``lens`` in turn (module docstring); returned on the
    last surface they cross.

    wavelength_nm
        nm, a float or an array (one per ray) of the rays' type.
    reverse
        False: object side first (rays towards +z); True: image side first (towards −z).
    coating
        on every glass-to-air surface (:class:`~avubench.optics.lens.fresnel.Coating`); None: uncoated.
    clip
        False: no ray is stopped by a semi-diameter (for aiming rays).
    surfaces
        indices (0-based) of the surfaces to cross, in order; default all (reversed when ``reverse``).
    record
        a list that gets the bundle on each surface crossed (for drawings).
    """
    xp = xp or namespace(rays.x, rays.dx)
    n = lens.indices(wavelength_nm, xp)
    zs = lens.vertices_m
    order = list(surfaces) if surfaces is not None else list(range(len(lens.surfaces)))
    if surfaces is None and reverse:
        order.reverse()
    x, y, z, dx, dy, dz = rays.x, rays.y, rays.z, rays.dx, rays.dy, rays.dz
    alive, thr, opl = rays.alive, rays.throughput, rays.opl
    for k in order:
        s = lens.surfaces[k]
        n1, n2 = (n[k + 1], n[k]) if reverse else (n[k], n[k + 1])
        # To the vertex plane, then to the surface (t from the vertex plane, along d).
        t0 = (zs[k] - z) / dz
        x, y = x + t0 * dx, y + t0 * dy
        opl = opl + n1 * t0
        c, kc = s.curvature, s.conic
        if c != 0.0:
            A = c * (dx * dx + dy * dy + (1.0 + kc) * dz * dz)
            b = c * (x * dx + y * dy) - dz
            C = c * (x * x + y * y)
            disc = b * b - A * C
            hit = disc >= 0.0
            sq = xp.sqrt(xp.maximum(disc, 0.0))
            t = -C / (b + xp.select(b >= 0.0, sq, -sq))
        else:
            hit, t = True, 0.0 * x
        for _ in range(NEWTON_STEPS if s.aspheric else 0):
            px, py = x + t * dx, y + t * dy
            r2 = px * px + py * py
            f = s.sag(r2, xp) - t * dz
            df = 2.0 * s.sag_slope(r2, xp) * (px * dx + py * dy) - dz
            t = t - f / df
        x, y = x + t * dx, y + t * dy
        z = zs[k] + t * dz
        opl = opl + n1 * t
        r2 = x * x + y * y
        sp = s.sag_slope(r2, xp)
        nx, ny = -2.0 * x * sp, -2.0 * y * sp
        inv = 1.0 / xp.sqrt(nx * nx + ny * ny + 1.0)
        nx, ny, nz = nx * inv, ny * inv, inv
        cos_i = nx * dx + ny * dy + nz * dz
        sign = xp.select(cos_i < 0.0, -1.0, 1.0)
        nx, ny, nz, cos_i = nx * sign, ny * sign, nz * sign, cos_i * sign
        mu = n1 / n2
        kk = 1.0 - mu * mu * (1.0 - cos_i * cos_i)
        alive = alive & hit & (kk >= 0.0)
        if clip:
            alive = alive & (r2 <= s.semi_diameter_m * s.semi_diameter_m)
        cos_t = xp.sqrt(xp.maximum(kk, 0.0))
        g = cos_t - mu * cos_i
        dx, dy, dz = mu * dx + g * nx, mu * dy + g * ny, mu * dz + g * nz
        coated = coating if (s.glass == AIR) != ((lens.surfaces[k - 1].glass if k else AIR) == AIR) else None
        thr = thr * transmittance(n1, n2, cos_i, cos_t, xp, coated, wavelength_nm)
        if record is not None:
            record.append(Rays(x, y, z, dx, dy, dz, alive, thr, opl))
    return Rays(x, y, z, dx, dy, dz, alive, thr, opl)
