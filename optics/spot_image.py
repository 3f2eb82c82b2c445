"""The analytic spot's pixel-integrated image: the reference that renders are compared with.

The geometric irradiance of the returned source image on the CCD, for a flat mirror of unit
normal ``n_PO`` through the point ``mirror_PO`` (actual ПО frame, metres from the lens centre)
behind an ideal thin lens (:mod:`optics.thinlens`), with no clipping by the mirror or the pupil:

``E(P) = L ∫_pupil profile(r) · beam(a′, t′) · weight(t) da / (π R²)``,

where the reverse ray from CCD point ``P`` through lens point ``a`` leaves along the slope ``t``
of :func:`optics.thinlens.object_slope`, reflects off the mirror, crosses the lens plane at
``a′`` along the slope ``t′`` of the light that left there, and meets the reticle at ``r(t′)``
(:class:`optics.reticle.Reticle`); ``weight`` is :func:`optics.thinlens.irradiance_weight` and
``beam`` the beam's profile, :func:`optics.thinlens.beam_radiance` (the render's own two
functions). Each pixel's value is the mean of ``E`` over its area, by Gauss–Legendre
quadrature in the pixel and on the pupil (uniform in area, radius ``R√u``, and in angle):
accurate to far below the render's noise for a smooth profile (``gaussian``), and to about
``1/n_sub²`` at the edges of a sharp one.

Because it carries the same pixel integration as a render, a centroid measured on both in the
same window carries the same S-curve bias, and the difference is the render's own error.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from avubench.optics.arrays import NUMPY
from avubench.optics.camera import Camera
from avubench.optics.reticle import Reticle
from avubench.optics.thinlens import beam_radiance, irradiance_weight, object_slope

__all__ = ["spot_image"]


def spot_image(
    camera: Camera,
    pupil_radius_m: float,
    n_PO: NDArray[np.float64],
    mirror_PO: NDArray[np.float64],
    reticle: Reticle,
    peak_radiance: float,
    roi: tuple[int, int, int, int],
    n_sub: int = 6,
    n_radial: int = 8,
    n_azimuth: int = 24,
) -> NDArray[np.float64]:
    """Pixel-integrated irradiance (W m⁻²) over ``roi = (x0, y0, width, height)``, ``img[row, col]``.

    ``peak_radiance`` is the reticle's peak radiance, W m⁻² sr⁻¹; ``n_PO`` a unit vector (either
    sign) and ``mirror_PO`` a point of the mirror's plane (m): actual ПО frame, lens centre at the
    origin.
    """
    x0, y0, w, h = roi
    n = np.asarray(n_PO, dtype=float)
    n = n / np.linalg.norm(n)
    c_n = float(np.dot(np.asarray(mirror_PO, dtype=float), n))  # the mirror plane: x·n = c_n
    g, gw = np.polynomial.legendre.leggauss(n_sub)
    sub, sub_w = (g / 2.0), gw / 2.0  # offsets in a pixel, from its centre, and their weights
    u, uw = np.polynomial.legendre.leggauss(n_radial)
    rad = pupil_radius_m * np.sqrt((u + 1.0) / 2.0)
    phi = (np.arange(n_azimuth) + 0.5) * (2 * np.pi / n_azimuth)
    ax = (rad[:, None] * np.cos(phi)[None, :]).ravel()
    ay = (rad[:, None] * np.sin(phi)[None, :]).ravel()
    aw = np.repeat(uw / 2.0, n_azimuth) / n_azimuth  # weights of a uniform average over the pupil
    zi, f = camera.image_distance_m, camera.focal_length_m
    image = np.zeros((h, w))
    cols = x0 + np.arange(w)
    for j, row in enumerate(y0 + np.arange(h)):
        # All sub-positions of this pixel row × all lens points, at once.
        xs = (cols[:, None] + sub[None, :]).ravel()  # (w·n_sub,)
        wx = np.tile(sub_w, w)
        for sy, swy in zip(sub, sub_w, strict=True):
            px, py = camera.pixel_to_ccd_xy(xs[:, None], row + sy)
            tx, ty = object_slope(px, py, ax[None, :], ay[None, :], f, zi)
            norm = np.sqrt(tx * tx + ty * ty + 1.0)
            dx, dy, dz = tx / norm, ty / norm, 1.0 / norm
            dot = dx * n[0] + dy * n[1] + dz * n[2]
            # Reflected reverse ray d' = d − 2(d·n)n; the light travels along s = −d'.
            sx, sy_, sz = -(dx - 2 * dot * n[0]), -(dy - 2 * dot * n[1]), -(dz - 2 * dot * n[2])
            szp = np.maximum(sz, 1e-30)
            rx, ry = reticle.point_of(sx, sy_, szp)
            # Where the light left the lens plane: a + h·d to the mirror, then back along s to z = 0.
            h = (c_n - (ax[None, :] * n[0] + ay[None, :] * n[1])) / dot
            mz = h * dz
            bx, by = ax[None, :] + h * dx - mz * sx / szp, ay[None, :] + h * dy - mz * sy_ / szp
            beam = beam_radiance(bx, by, sx / szp, sy_ / szp, f)
            val = np.where(sz > 0, reticle.profile(NUMPY, rx, ry) * beam, 0.0)
            val = val * irradiance_weight(tx, ty, zi, pupil_radius_m)
            per_x = (val * aw[None, :]).sum(axis=1) * wx * swy
            image[j] += per_x.reshape(w, n_sub).sum(axis=1)
    return image * peak_radiance
