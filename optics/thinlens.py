"""The ideal thin lens between the CCD and the object space (METHOD.md §7, extended to a finite pupil).

Actual ПО frame, metres: the lens is the entrance-pupil disk (radius R) in the plane ``z = 0``;
the CCD is the plane ``z = −z_i`` with ``z_i = f + δ`` (defocus δ). A CCD point ``P`` and a
lens point ``a`` define the image-side ray ``P → a``; the lens turns its slope
``(a − P)/z_i`` into the object-side slope ``(a − P)/z_i − a/f``: every plane is imaged
exactly as Gaussian optics says, and with δ = 0 all rays from ``P`` leave parallel, along
``(−P, f)``, the camera model of :mod:`optics.camera`.

Radiometry: the lens keeps the étendue's lens point and shifts its slopes, so it does not keep
radiance. Name a ray by its lens point ``a`` and its slope ``t = (d_x, d_y)/d_z``; the pencil
through ``da`` with slopes in ``d²t`` has the étendue ``dG = da · cos θ · dω = cos⁴θ · da · d²t``
(``dω = cos³θ d²t``, ``cos θ = 1/√(1 + |t|²)``: :func:`obliquity4`). The lens maps the image-side
slope ``u`` onto ``t = u − a/f`` at the same ``a``, so ``d²t = d²u`` and the two sides' étendues
differ by ``cos⁴θ_u / cos⁴θ_t``: not 1 off axis. Power is what the lens keeps; radiance follows it.

- *The CCD side* (:func:`irradiance_weight`). The rays reaching the CCD patch ``dA_P`` through
  ``da`` have ``u = (a − P)/z_i``, so ``d²t = dA_P / z_i²`` and they carry
  ``dΦ = L · cos⁴θ_t · da · dA_P / z_i²`` of an object-side radiance ``L``. The irradiance at
  ``P`` is ``∫ L cos⁴θ_t da / z_i²``, and for lens points drawn uniformly on the pupil each
  carries the weight ``π R² cos⁴θ_t / z_i²``: ``∫ E dA_P`` is then the object-side beam's power
  through the pupil, exactly. (The image-side ``π R² z_i² / |a − P|⁴ = π R² cos⁴θ_u / z_i²``,
  the irradiance of a radiance-keeping lens, is not: it weights each ray about the CCD point,
  not as its beam carries it, and off axis lets through more or less than the beam's power.)
- *The source side* (:func:`beam_radiance`). A reticle point ``q`` of radiance ``L_r`` at
  ``z_r`` behind the lens sends through ``da`` the power ``L_r · cos⁴θ_u · da · dA_q / z_r²``
  with ``u = (a − q)/z_r``: the beam's own profile across the pupil, ``cos⁴`` about ``q``
  (11 % from centre to edge at f/2; the profile of :mod:`optics.vignetting`). In object space
  that power fills ``cos⁴θ_t · da · dA_q / z_r²``, so the beam's radiance there is
  ``L_r · cos⁴θ_u / cos⁴θ_t``, ``u = t + a/f``.

A flat mirror keeps étendue and radiance, so a reverse sample ``P → a → mirror → a′ → q``
weighted ``π R² cos⁴θ_t / z_i²`` (slope ``t`` at ``a``) and lit by ``L_r · cos⁴θ_u / cos⁴θ_t′``
(slopes ``u``, ``t′`` at ``a′``) brings to the CCD exactly the power that left the reticle
through the pupil and came back inside it, weighted as the beam leaves the pupil.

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

__all__ = ["beam_radiance", "conjugate_reticle_distance", "irradiance_weight", "object_slope", "obliquity4"]


def object_slope(px: Any, py: Any, ax: Any, ay: Any, f: float, zi: float) -> tuple[Any, Any]:
    """Object-side slope ``(d_x/d_z, d_y/d_z)`` of the ray from CCD point ``P`` through lens point ``a``."""
    return (ax - px) / zi - ax / f, (ay - py) / zi - ay / f


def obliquity4(tx: Any, ty: Any) -> Any:
    """``cos⁴θ = 1 / (1 + t_x² + t_y²)²`` of a ray of slope ``(t_x, t_y)`` (dimensionless)."""
    s = 1.0 + tx * tx + ty * ty
    return 1.0 / (s * s)


def irradiance_weight(tx: Any, ty: Any, zi: float, pupil_radius_m: float) -> Any:
    """``π R² cos⁴θ_t / z_i²`` (sr): a uniform lens sample's weight in the irradiance at its CCD
    point, ``t`` the object-side slope of its ray (:func:`object_slope`), ``z_i`` the lens-to-CCD
    distance (m), ``R`` the pupil radius (m). The mean of ``weight · L`` over the pupil's samples
    is the irradiance, W m⁻², for an object-side radiance ``L`` (see the module docstring)."""
    return (math.pi * pupil_radius_m**2 / (zi * zi)) * obliquity4(tx, ty)


def beam_radiance(ax: Any, ay: Any, tx: Any, ty: Any, f: float) -> Any:
    """The source's beam's object-side radiance relative to its reticle point's (dimensionless):
    ``cos⁴θ_u / cos⁴θ_t`` for the ray leaving lens point ``a`` (m, lens plane) with object-side
    slope ``t``, whose slope behind the lens is ``u = t + a/f`` (``f`` in m). The beam's profile
    across the pupil, ``cos⁴θ_u``, carried into object space (see the module docstring)."""
    ux, uy = tx + ax / f, ty + ay / f
    r = (1.0 + tx * tx + ty * ty) / (1.0 + ux * ux + uy * uy)  # as a ratio: no float32 overflow
    return r * r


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
