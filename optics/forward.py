"""The analytic autocollimation model: bench state → returned spot, and back (METHOD.md §7).

Vectors are in the actual ПО frame unless said otherwise; CCD points in the PZS frame,
metres; pixel positions ``(x_px, y_px)`` = (column, row), integer at pixel centres.

Forward: the built-in source at the reticle point ``r = (r_x, r_y)`` (plane conjugate to the
CCD) emits the collimated beam ``s = normalize(−r_x, −r_y, f)``; the mirror of unit normal
``n`` returns it, and its image is seen from ``u = 2 (n·s) n − s``; the objective images it at
the CCD point ``−f·(u_x/u_z, u_y/u_z)``. Inverse: ``n = normalize(u + s)``.

Angles, vectors and pixel positions may be floats and numpy arrays, or drjit arrays for
autodiff (:mod:`optics.arrays`; the camera then without lens distortion).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.optics.arrays import NUMPY, namespace
from avubench.optics.camera import Camera
from avubench.optics.chain import pzs_angles
from avubench.optics.geometry import Geometry, GimbalAngles
from avubench.optics.rotations import Matrix
from avubench.optics.units import ARCSEC

__all__ = [
    "SpotPrediction",
    "normal_from_return",
    "normal_from_spot",
    "predict_spot",
    "reflect",
    "source_direction",
    "spot_response",
]


def source_direction(camera: Camera, reticle_m: tuple[float, float]) -> Matrix:
    """Unit direction of the collimated beam leaving the ПО, actual ПО frame.

    ``reticle_m`` is the reticle point ``(r_x, r_y)`` in metres, in the plane conjugate to the
    CCD (PZS axes), which lies in the focal plane whatever the CCD's defocus. The beam leaves
    along ``normalize(−r_x, −r_y, f)`` (METHOD.md §7), through the same objective, so lens
    distortion, when set, bends it as it bends the return.
    """
    focal = camera.at_focus()
    x, y = focal.ccd_to_pixel_xy(*reticle_m)
    return focal.pixel_to_direction(namespace(x, y).vector(x, y))


def reflect(n: Matrix, s: Matrix) -> Matrix:
    """Apparent direction ``u = 2 (n·s) n − s`` of the source's image in a mirror of unit normal ``n``."""
    xp = namespace(n, s)
    if xp is NUMPY:
        n, s = np.asarray(n, dtype=float), np.asarray(s, dtype=float)
    return 2.0 * xp.dot(n, s) * n - s


def normal_from_return(u: Matrix, s: Matrix) -> Matrix:
    """Unit mirror normal ``n = normalize(u + s)`` from the returned and emitted directions."""
    xp = namespace(u, s)
    if xp is NUMPY:
        u, s = np.asarray(u, dtype=float), np.asarray(s, dtype=float)
    return xp.normalize(u + s)


@dataclass(frozen=True)
class SpotPrediction:
    """The analytic autocollimation spot.

    n_PO, s_PO, u_PO
        mirror normal, emitted and returned directions, unit vectors, actual ПО frame.
    spot_px
        spot pixel position ``(x_px, y_px)`` (column, row).
    phi_pzs, psi_pzs
        the angles of the normal, rad (METHOD.md §4).
    """

    n_PO: Matrix
    s_PO: Matrix
    u_PO: Matrix
    spot_px: tuple[float, float]
    phi_pzs: float
    psi_pzs: float


def predict_spot(
    geom: Geometry,
    gimbal: GimbalAngles,
    camera: Camera,
    reticle_m: tuple[float, float],
    normal_O: Matrix | None = None,
) -> SpotPrediction:
    """Where the returned image of the source lands, for the true geometry and gimbal angles (rad).

    The normal is ``n_PO = C_FAK · C_NOM · C_TGS · n_O`` (METHOD.md §6), with ``n_O`` the
    passport normal unless ``normal_O`` (a unit vector in frame O, either sign) is given, as for
    a ghost off another face. ``reticle_m`` is the reticle point in metres (PZS axes).
    """
    if normal_O is None:
        n = geom.mirror_normal_PO(gimbal)
    else:
        n = geom.C_PO_O(gimbal) @ np.asarray(normal_O, dtype=float)
        n = n if n[2] >= 0 else -n
    xp = namespace(n)
    s = source_direction(camera, reticle_m)
    u = reflect(n, s)
    xy = camera.direction_to_pixel(u)
    phi, psi = pzs_angles(n)
    return SpotPrediction(n, s, u, (xp.scalar(xy[0]), xp.scalar(xy[1])), phi, psi)


def spot_response(
    geom: Geometry,
    base: GimbalAngles,
    camera: Camera,
    reticle_m: tuple[float, float],
    d: tuple[float, float] = (0.0, 0.0),
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The analytic spot (px) at readings ``base`` offset by ``d = (Δφ, Δψ)`` (rad), and its response
    to φ and ψ there, px/rad: forward differences of one arcsecond (numpy)."""

    def spot(d_phi: float, d_psi: float) -> NDArray[np.float64]:
        return np.array(predict_spot(geom, base.offset(d_phi, d_psi, 0.0), camera, reticle_m).spot_px)

    s = spot(d[0], d[1])
    J = np.column_stack([(spot(d[0] + ARCSEC, d[1]) - s) / ARCSEC, (spot(d[0], d[1] + ARCSEC) - s) / ARCSEC])
    return s, J


def normal_from_spot(camera: Camera, spot_px: tuple[float, float], reticle_m: tuple[float, float]) -> Matrix:
    """Unit mirror normal in the actual ПО frame from a measured spot pixel position (column, row)."""
    u = camera.pixel_to_direction(namespace(*spot_px).vector(*spot_px))
    return normal_from_return(u, source_direction(camera, reticle_m))
