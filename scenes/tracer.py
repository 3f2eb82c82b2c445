"""The light-path loop: reverse rays from the ПО, through the mirror КЭ, to the source at infinity.

A small path tracer written on Mitsuba's scene API (``ray_intersect`` and the shapes' BSDFs,
the pattern of Mitsuba's "scripting a renderer" guide). Every surface of the scene is
specular (conductor coatings, the dielectric front face), so each bounce samples its BSDF:
Fresnel reflection and refraction, with the coating's reflectance, carry the throughput. A
ray that leaves the scene sees the source's radiance (:meth:`scenes.source.CollimatedSource.radiance`).

Surface-figure error bends the reflecting face's shading normal by the sag's slope
(:class:`scenes.layout.Figure`) before its BSDF is sampled.

All vectors here are drjit arrays in frame O unless named ``_PO``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from avubench.scenes.layout import Layout
from avubench.scenes.source import CollimatedSource

__all__ = ["trace"]


def _matrix(mi: Any, dr: Any, M: np.ndarray) -> Any:
    """A 3×3 matrix as drjit opaque values: a new frame's numbers reuse the compiled kernels."""
    M = np.asarray(M, dtype=float)
    return mi.Matrix3f(*(dr.opaque(mi.Float, float(v)) for v in M.ravel()))


def trace(
    mi: Any,
    dr: Any,
    scene: Any,
    lay: Layout,
    source: CollimatedSource,
    o_PO: Any,
    d_PO: Any,
    sampler: Any,
    max_bounces: int,
    wavelength_nm: float | None = None,
) -> Any:
    """Radiance (W m⁻² sr⁻¹, a drjit Float) seen along each reverse ray leaving the lens.

    ``o_PO``, ``d_PO``: origins on the lens and unit directions, actual ПО frame (metres).
    ``wavelength_nm`` fixes the wavelength of every ray in a spectral variant.
    """
    C = _matrix(mi, dr, lay.C_PO_O)  # O → ПО
    CT = _matrix(mi, dr, lay.C_PO_O.T)  # ПО → O
    pupil = mi.Point3f(*(float(v) for v in lay.pupil_O))
    ray = mi.Ray3f(pupil + CT @ o_PO, CT @ d_PO)
    if wavelength_nm is not None and mi.is_spectral:
        ray.wavelengths = type(ray.wavelengths)(wavelength_nm)
    throughput = mi.Spectrum(1.0)
    radiance = mi.Float(0.0)
    active = mi.Bool(True)
    ctx = mi.BSDFContext()
    scalar = not dr.is_jit_v(mi.Float)
    for _ in range(max_bounces + 1):
        si = scene.ray_intersect(ray, active)
        escaped = dr.select(si.is_valid(), False, active)  # active and not hit (scalar-safe)
        L = source.radiance(dr, C @ (mi.Vector3f(ray.o) - mi.Vector3f(pupil)), C @ ray.d)
        radiance += dr.select(escaped, throughput[0] * L, 0.0)
        active &= si.is_valid()
        if scalar and not active:  # a scalar miss has no BSDF to sample
            break
        if lay.figure is not None:
            face = lay.reflector
            rel = mi.Vector3f(si.p) - mi.Vector3f(*(float(v) for v in face.centre_O))
            ex, ey = mi.Vector3f(*map(float, face.x_O)), mi.Vector3f(*map(float, face.y_O))
            nf = mi.Vector3f(*map(float, face.normal_O))
            # The coated face is the hit in its plane (the glass front lies millimetres away).
            on = active & (dr.abs(dr.dot(rel, nf)) < 1e-5)
            gx, gy = lay.figure.slope(dr.dot(rel, ex), dr.dot(rel, ey))
            n = dr.normalize(nf - gx * ex - gy * ey)
            si.sh_frame = mi.Frame3f(dr.select(on, n, si.sh_frame.n))
            si.wi = si.to_local(-ray.d)
        bsdf = si.bsdf(ray)
        bs, weight = bsdf.sample(ctx, si, sampler.next_1d(active), sampler.next_2d(active), active)
        throughput *= weight
        active &= dr.any(throughput != 0.0)
        ray = si.spawn_ray(si.to_world(bs.wo))
    return radiance
