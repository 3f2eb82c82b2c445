"""The ideal thin lens between the CCD and the object space (METHOD.md §7, extended to a finite pupil).

Actual ПО frame, metres: the lens is the entrance-pupil disk (radius R) in the plane ``z = 0``;
the CCD is the plane ``z = −z_i`` with ``z_i = f + δ`` (defocus δ). A CCD point ``P`` and a
lens point ``a`` define the image-side ray ``P → a``; the lens turns its slope
``(a − P)/z_i`` into the object-side slope ``(a − P)/z_i − a/f``: every plane is imaged
exactly as Gaussian optics says, and with δ = 0 all rays from ``P`` leave parallel, along
``(−P, f)``, the camera model of :mod:`optics.camera`.

Radiometry: the irradiance at ``P`` from radiance ``L`` arriving through the lens is
``∫ L · cos²θ / |a − P|² da`` with ``cos θ = z_i / |a − P|``; for lens points drawn uniformly
on the pupil, each carries the weight ``π R² · z_i² / |a − P|⁴``.

A reticle ``z_r`` behind the lens (its plane ``z = −z_r``) sends from its point ``q`` through
lens point ``a`` the object-side slope ``(a − q)/z_r − a/f``: the reticle point of a ray
leaving ``a`` with slope ``t`` is ``q = a·(1 − z_r/f) − z_r·t``. In autocollimation the lens,
the flat mirror (the beam's path ``d`` to it and back) and the lens again image the plane
``z_r`` onto the CCD when ``z_r`` is :func:`conjugate_reticle_distance`.

The functions are plain arithmetic: they take numpy arrays or drjit arrays alike.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["conjugate_reticle_distance", "irradiance_weight", "object_slope"]


def object_slope(px: Any, py: Any, ax: Any, ay: Any, f: float, zi: float) -> tuple[Any, Any]:
    """Object-side slope ``(d_x/d_z, d_y/d_z)`` of the ray from CCD point ``P`` through lens point ``a``."""
    return (ax - px) / zi - ax / f, (ay - py) / zi - ay / f


def irradiance_weight(px: Any, py: Any, ax: Any, ay: Any, zi: float, pupil_radius_m: float) -> Any:
    """``π R² z_i² / |a − P|⁴``: a uniform lens sample's weight in the irradiance at ``P`` (dimensionless)."""
    ex, ey = ax - px, ay - py
    r2 = ex * ex + ey * ey + zi * zi
    return (math.pi * pupil_radius_m**2) * zi * zi / (r2 * r2)


def conjugate_reticle_distance(f: float, zi: float, path_m: float) -> float:
    """Distance (m) behind the lens of the reticle plane that the lens, a flat mirror and the lens
    again image onto the CCD at ``zi``; ``path_m``: the beam's path lens → mirror → lens (m).

    Unfolded, Gaussian optics, vergences in m⁻¹: the light converging onto the CCD diverged
    before the lens, on the way back, with ``V = δ/(f·z_i)`` (δ = z_i − f), had ``V/(1 − V·d)``
    as it left the lens, so the reticle lies at ``1/(1/f + V/(1 − V·d))``: about ``f − δ``
    (the focal plane mirrored), exactly ``f`` at δ = 0.
    """
    v = (zi - f) / (f * zi)
    return 1.0 / (1.0 / f + v / (1.0 - v * path_m))
