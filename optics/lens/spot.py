"""What a prescription makes of a distant point: its real chief ray, its spot diagram, its distortion.

Lens frame and units of :mod:`avubench.optics.lens.prescription` (metres). A field point is a
plane wave from infinity travelling along ``(t_x, t_y, 1)`` (``t``: the object-space slopes,
dimensionless; the image is real and inverted, at about ``+EFL·t``, METHOD.md §7's
``−f·u_xy/u_z`` for the object direction ``u = −(t_x, t_y, 1)``). Rays are launched on the wave's
plane through the paraxial entrance pupil's centre and cross the entrance-pupil plane at the
normalised pupil coordinates ``(p_x, p_y)`` (units of its radius), as lens-design codes launch
them; the stop and every semi-diameter then clip the bundle. The image plane is ``z = z_last +
BFL + defocus``.

- real chief ray: the ray through the stop's centre, found by Newton's method on the pupil
  coordinates (unclipped trace to the stop);
- spot: the surviving rays' image points, their centroid and RMS radius about it (rays of equal
  weight, as a spot diagram draws them);
- distortion: ``(r_chief − r_paraxial)/r_paraxial`` with ``r_paraxial = EFL·|t|``;
- polychromatic spot: the spots at several wavelengths on the design wavelength's image plane, the
  rays launched through its entrance pupil (the glass indices each wavelength's), and their
  centroids' mean weighted by each wavelength's share of the power (:func:`polychromatic_spot`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.fresnel import Coating
from avubench.optics.lens.paraxial import ParaxialFigures, paraxial_figures
from avubench.optics.lens.prescription import Prescription
from avubench.optics.lens.trace import Rays, to_plane, trace

__all__ = [
    "PolychromaticSpot",
    "Spot",
    "chief_ray_pupil",
    "launch",
    "polychromatic_spot",
    "pupil_grid",
    "spot",
]

Array = NDArray[np.float64]


def launch(par: ParaxialFigures, field_tan: tuple[float, float], px: Any, py: Any) -> Rays:
    """Rays of the plane wave along ``(t_x, t_y, 1)`` through normalised entrance-pupil points ``(px, py)``
    (numpy arrays), started on the wave's plane through the pupil's centre (their paths counted from it)."""
    tx, ty = field_tan
    norm = math.sqrt(tx * tx + ty * ty + 1.0)
    dx, dy, dz = tx / norm, ty / norm, 1.0 / norm
    R = 0.5 * par.entrance_pupil_diameter_m
    px, py = np.asarray(px, dtype=float), np.asarray(py, dtype=float)
    x, y, z = px * R, py * R, np.full(px.shape, par.entrance_pupil_z_m)
    back = x * dx + y * dy  # the pupil point's distance ahead of the wave's plane through (0, 0, z_EP)
    ones = np.ones(px.shape)
    return Rays(
        x - back * dx, y - back * dy, z - back * dz, dx * ones, dy * ones, dz * ones,
        np.ones(px.shape, dtype=bool), ones, np.zeros(px.shape),
    )  # fmt: skip


def pupil_grid(n: int) -> tuple[Array, Array]:
    """Normalised pupil coordinates of an ``n`` × ``n`` square grid's points inside the unit circle
    (cell centres, ``n`` across the diameter)."""
    u = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    gx, gy = np.meshgrid(u, u)
    inside = gx * gx + gy * gy <= 1.0
    return gx[inside], gy[inside]


def chief_ray_pupil(
    lens: Prescription, par: ParaxialFigures, field_tan: tuple[float, float], wavelength_nm: float
) -> tuple[float, float]:
    """Normalised entrance-pupil coordinates of the real chief ray (through the stop's centre)."""
    st = list(range(lens.stop_index + 1))
    p = np.zeros(2)
    h = 1e-6
    for _ in range(20):
        pts = np.array([p, p + (h, 0.0), p + (0.0, h)])
        r = trace(lens, launch(par, field_tan, pts[:, 0], pts[:, 1]), wavelength_nm, xp=NUMPY, clip=False,
                  surfaces=st)  # fmt: skip
        f = np.array([r.x[0], r.y[0]])
        J = np.array([[r.x[1] - r.x[0], r.x[2] - r.x[0]], [r.y[1] - r.y[0], r.y[2] - r.y[0]]]) / h
        step = np.linalg.solve(J, f)
        p = p - step
        if np.max(np.abs(step)) < 1e-14:
            break
    return float(p[0]), float(p[1])


@dataclass(frozen=True)
class Spot:
    """A field point's image (module docstring): lens frame, metres.

    x_m, y_m
        image points of the rays that pass (every clip applied).
    launched
        rays launched over the entrance pupil.
    chief_m, paraxial_m
        the real chief ray's image point, and the paraxial image ``EFL·t``.
    throughput
        the passing rays' Fresnel throughput (0–1).
    """

    lens: str
    field_tan: tuple[float, float]
    wavelength_nm: float
    image_z_m: float
    x_m: Array
    y_m: Array
    throughput: Array
    launched: int
    chief_m: tuple[float, float]
    paraxial_m: tuple[float, float]

    @property
    def centroid_m(self) -> tuple[float, float]:
        """Mean image point of the passing rays, m."""
        return float(np.mean(self.x_m)), float(np.mean(self.y_m))

    @property
    def centre_of_light_m(self) -> tuple[float, float]:
        """Mean image point of the passing rays weighted by their Fresnel throughput, m: where the light's
        centre lies for a beam of uniform radiance over the entrance pupil."""
        w = self.throughput / np.sum(self.throughput)
        return float(w @ self.x_m), float(w @ self.y_m)

    @property
    def rms_radius_m(self) -> float:
        """RMS distance of the passing rays' image points from their centroid, m."""
        cx, cy = self.centroid_m
        return float(np.sqrt(np.mean((self.x_m - cx) ** 2 + (self.y_m - cy) ** 2)))

    @property
    def distortion(self) -> float:
        """``(r_chief − r_paraxial)/r_paraxial`` (dimensionless; NaN on the axis)."""
        rp = math.hypot(*self.paraxial_m)
        return math.hypot(*self.chief_m) / rp - 1.0 if rp > 0.0 else float("nan")

    @property
    def vignetted(self) -> float:
        """The share (0–1) of the launched rays that some aperture stops."""
        return 1.0 - len(self.x_m) / self.launched


def spot(
    lens: Prescription,
    field_tan: tuple[float, float],
    wavelength_nm: float,
    *,
    n_pupil: int = 64,
    defocus_m: float = 0.0,
    coating: Coating | None = None,
    par: ParaxialFigures | None = None,
) -> Spot:
    """The spot of the plane wave along ``(t_x, t_y, 1)`` at ``wavelength_nm`` (nm) on the paraxial image
    plane moved by ``defocus_m`` (m, along +z): ``n_pupil`` rays across the entrance pupil."""
    par = par or paraxial_figures(lens, wavelength_nm)
    z_img = lens.track_m + par.bfl_m + defocus_m
    px, py = pupil_grid(n_pupil)
    r = to_plane(trace(lens, launch(par, field_tan, px, py), wavelength_nm, xp=NUMPY, coating=coating), z_img)
    cp = chief_ray_pupil(lens, par, field_tan, wavelength_nm)
    c = to_plane(trace(lens, launch(par, field_tan, [cp[0]], [cp[1]]), wavelength_nm, xp=NUMPY, clip=False),
                 z_img)  # fmt: skip
    ok = r.alive
    return Spot(
        lens=lens.name,
        field_tan=(float(field_tan[0]), float(field_tan[1])),
        wavelength_nm=float(wavelength_nm),
        image_z_m=z_img,
        x_m=r.x[ok],
        y_m=r.y[ok],
        throughput=r.throughput[ok],
        launched=len(px),
        chief_m=(float(c.x[0]), float(c.y[0])),
        paraxial_m=(par.efl_m * field_tan[0], par.efl_m * field_tan[1]),
    )


@dataclass(frozen=True)
class PolychromaticSpot:
    """A field point's spots at several wavelengths (nm) on one image plane, lens frame, metres:
    ``spots[i]`` at ``spots[i].wavelength_nm`` with the share ``weights[i]`` of the power (sum 1)."""

    spots: tuple[Spot, ...]
    weights: tuple[float, ...]

    @property
    def centroid_m(self) -> tuple[float, float]:
        """The power-weighted mean of the spots' centroids, m (each spot's rays of equal weight)."""
        c = np.array([s.centroid_m for s in self.spots])
        w = np.asarray(self.weights)
        return float(w @ c[:, 0]), float(w @ c[:, 1])

    @property
    def lateral_colour_m(self) -> tuple[float, float]:
        """The longest wavelength's centroid minus the shortest's, m (lateral colour)."""
        by = sorted(self.spots, key=lambda s: s.wavelength_nm)
        (x0, y0), (x1, y1) = by[0].centroid_m, by[-1].centroid_m
        return x1 - x0, y1 - y0


def polychromatic_spot(
    lens: Prescription,
    field_tan: tuple[float, float],
    wavelengths_nm: Any,
    weights: Any,
    design_nm: float,
    *,
    n_pupil: int = 64,
    defocus_m: float = 0.0,
    coating: Coating | None = None,
) -> PolychromaticSpot:
    """The spots of the plane wave along ``(t_x, t_y, 1)`` at ``wavelengths_nm`` (nm), weighted by
    ``weights`` (normalised here), on the image plane of ``design_nm`` (nm: its back focal distance
    plus ``defocus_m``) and launched through its paraxial entrance pupil; the glasses' indices are
    each wavelength's (:meth:`~avubench.optics.spectrum.Spectrum.bands` gives wavelengths and weights)."""
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 1 or len(w) != len(wavelengths_nm) or not len(w) or np.any(w < 0.0) or w.sum() <= 0.0:
        raise ValueError(
            f"polychromatic_spot: weights {weights!r} must be ≥ 0, one per wavelength, not all 0"
        )
    par = paraxial_figures(lens, design_nm)
    spots = tuple(
        spot(lens, field_tan, float(nm), n_pupil=n_pupil, defocus_m=defocus_m, coating=coating, par=par)
        for nm in wavelengths_nm
    )
    return PolychromaticSpot(spots, tuple(float(v) for v in w / w.sum()))
