"""The thin lens's radiometry (:mod:`optics.thinlens`) against étendue computed from its rays' own
directions, and the power it brings to the CCD against the source's, in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avubench.optics.camera import Camera
from avubench.optics.reticle import Reticle
from avubench.optics.spot_image import spot_image
from avubench.optics.thinlens import beam_radiance, irradiance_weight, object_slope, obliquity4
from avubench.optics.units import ARCSEC

F, ZI, R = 0.05, 0.05 + 200e-6, 0.0125  # focal length, lens-to-CCD distance, pupil radius (m)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _solid_angle(d: np.ndarray) -> float:
    """Solid angle (sr) of the spherical quadrilateral of unit vectors ``d[0 … 3]``, in order: two
    triangles by Van Oosterom and Strackee's formula."""

    def tri(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
        num = abs(float(np.dot(a, np.cross(b, c))))
        return 2.0 * math.atan2(num, 1.0 + np.dot(a, b) + np.dot(b, c) + np.dot(c, a))

    return tri(d[0], d[1], d[2]) + tri(d[0], d[2], d[3])


def _square(centre: tuple[float, float], h: float) -> np.ndarray:
    """The corners (m) of a square of side ``h`` about ``centre``, in order."""
    return np.array(centre) + h / 2.0 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])


@pytest.mark.parametrize(
    ("P", "a"), [((1.4e-3, -0.9e-3), (9e-3, -6e-3)), ((-2.5e-3, 0.3e-3), (-3e-3, 11e-3))]
)
def test_the_ccd_weight_is_the_object_side_etendue_of_the_pencil(P, a):
    # The rays from a 10 µm CCD patch about P through lens point a, leaving the lens along their
    # object-side directions: their étendue per lens area, cos θ · Ω, is what one lens sample's
    # weight brings to the patch per unit radiance, weight/(πR²) · patch area.
    h = 10e-6
    corners = _square(P, h)
    tx, ty = object_slope(corners[:, 0], corners[:, 1], a[0], a[1], F, ZI)
    dirs = _unit(np.stack([tx, ty, np.ones(4)], axis=1))
    t = object_slope(P[0], P[1], a[0], a[1], F, ZI)
    cos = obliquity4(*t) ** 0.25
    etendue = cos * _solid_angle(dirs)
    assert irradiance_weight(*t, ZI, R) / (math.pi * R * R) * h * h == pytest.approx(etendue, rel=1e-6)
    # The image-side cos⁴ about P, the weight of a lens that kept radiance, is not it.
    image_side = ZI * ZI / ((a[0] - P[0]) ** 2 + (a[1] - P[1]) ** 2 + ZI * ZI) ** 2
    assert abs(image_side * h * h / etendue - 1.0) > 1e-3


@pytest.mark.parametrize("zr", [F, F - 200e-6])
def test_the_beams_radiance_carries_the_reticles_power_into_object_space(zr):
    # A 10 µm reticle patch about q, zr behind the lens, seen from lens point a: the power it sends
    # through da (its étendue there, cos θ_u · Ω towards the patch) fills in object space the
    # étendue of the same rays' object-side directions; the radiance is their ratio.
    q, a, h = (20e-6, -35e-6), (7e-3, 8e-3), 10e-6
    corners = _square(q, h)
    behind = _unit(np.stack([a[0] - corners[:, 0], a[1] - corners[:, 1], np.full(4, zr)], axis=1))
    # The slope behind the lens is (a − q)/zr; the lens turns it into (a − q)/zr − a/f.
    ahead = _unit(np.stack([behind[:, 0] / behind[:, 2] - a[0] / F, behind[:, 1] / behind[:, 2] - a[1] / F,
                            np.ones(4)], axis=1))  # fmt: skip
    u = ((a[0] - q[0]) / zr, (a[1] - q[1]) / zr)
    t = (u[0] - a[0] / F, u[1] - a[1] / F)
    g_reticle = obliquity4(*u) ** 0.25 * _solid_angle(behind)
    g_object = obliquity4(*t) ** 0.25 * _solid_angle(ahead)
    assert beam_radiance(a[0], a[1], *t, F) == pytest.approx(g_reticle / g_object, rel=1e-6)


def _profile_power(h: tuple[float, float], n: int = 200) -> float:
    """``∫ cos⁴θ(a − h) da / f²`` over the pupil ``|a| ≤ R`` (sr), by Gauss–Legendre in radius and
    the trapezoid in azimuth: the share of a unit-radiance reticle patch's beam whose rays, leaving
    the lens plane at ``a − h``, re-enter the pupil at ``a``."""
    x, w = np.polynomial.legendre.leggauss(n)
    r, wr = (x + 1.0) * R / 2.0, w * R / 2.0
    phi = np.arange(4 * n) * (2.0 * np.pi / (4 * n))
    ax = r[:, None] * np.cos(phi)[None, :] - h[0]
    ay = r[:, None] * np.sin(phi)[None, :] - h[1]
    g = F**4 / (ax * ax + ay * ay + F * F) ** 2 / F**2
    return float(((g * r[:, None]).sum(axis=1) * wr).sum() * (2.0 * np.pi / (4 * n)))


@pytest.mark.parametrize("tilt_arcsec", [0.0, 3000.0])
def test_the_ccd_receives_the_power_of_the_beam_that_comes_back(tilt_arcsec):
    # In focus, nothing clipped: a Gaussian reticle spot of peak radiance L, its area 2πσ², sends
    # L·2πσ²·πR²/(R² + f²) through the pupil (∫ cos⁴θ da / f², in closed form). The mirror 0.25 m
    # away, tilted by ε, shears the return by h = −0.25 m · tan 2ε: the pupil collects the rays that
    # left the lens plane at a − h, where the beam is dimmer. The analytic image of the return (the
    # spot 112 px off axis at 3000″) holds that power, by an independent quadrature of the profile.
    cam = Camera(F, 13e-6, 1024, 1024)
    sigma, L, D = 10e-6, 1.0, 0.25
    ret = Reticle(F, (0.0, 0.0), shape="gaussian", sigma_m=sigma)
    e = tilt_arcsec * ARCSEC
    n = np.array([0.0, math.sin(e), math.cos(e)])
    u = 2.0 * n[2] * n - np.array([0.0, 0.0, 1.0])  # the return's apparent direction
    spot = (
        cam.c_px[0] - F * u[0] / u[2] / cam.pixel_pitch_m,
        cam.c_px[1] - F * u[1] / u[2] / cam.pixel_pitch_m,
    )
    roi = (round(spot[0]) - 7, round(spot[1]) - 7, 15, 15)
    power = float(spot_image(cam, R, n, np.array([0.0, 0.0, D]), ret, L, roi).sum()) * cam.pixel_pitch_m**2
    source = L * 2 * math.pi * sigma**2
    assert _profile_power((0.0, 0.0)) == pytest.approx(math.pi * R * R / (R * R + F * F), rel=1e-10)
    assert power == pytest.approx(source * _profile_power((-D * u[0] / u[2], -D * u[1] / u[2])), rel=1e-5)
