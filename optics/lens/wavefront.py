"""The wavefront error of a field point: OPD over the exit pupil against the reference sphere.

Lens frame and units of :mod:`avubench.optics.lens.prescription` (metres). The plane wave of the
field slopes ``t`` (:mod:`avubench.optics.lens.spot`) is traced, its optical paths counted from
the wave's plane, to the image plane (the paraxial focus plus ``defocus_m``). The reference
sphere is centred on the chief ray's image point and passes through the paraxial exit pupil's
centre on the axis; each ray's path is taken back from the image plane, along the ray, to that
sphere (image space is air). The OPD, in waves, is

    W = (OPL_chief − OPL_ray) / λ

at the sphere (the convention of Zemax and optiland: W > 0 where the ray's path is shorter), over
the normalised entrance-pupil coordinates of the rays (``p_x, p_y``: the pupil function's
samples for the diffraction of the aberrated pupil, :mod:`avubench.optics.lens.pupil`). The chief
ray is aimed at the stop's centre (``aim_chief``) or is the ray through the paraxial entrance
pupil's centre, as lens codes take it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.fresnel import Coating
from avubench.optics.lens.paraxial import ParaxialFigures, paraxial_figures
from avubench.optics.lens.prescription import Prescription
from avubench.optics.lens.spot import chief_ray_pupil, launch, pupil_grid
from avubench.optics.lens.trace import Rays, to_plane, trace

__all__ = ["Wavefront", "wavefront"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Wavefront:
    """A field point's OPD over the pupil (module docstring).

    px, py
        normalised entrance-pupil coordinates of the rays (dimensionless).
    opd_waves
        OPD in waves at ``wavelength_nm``; NaN where an aperture stops the ray.
    throughput
        each ray's Fresnel throughput (0–1; ``coating`` on every glass–air surface), 0 where stopped.
    centre_m, radius_m
        the reference sphere's centre (the chief ray's image point, lens frame) and radius, m.
    """

    lens: str
    field_tan: tuple[float, float]
    wavelength_nm: float
    px: Array
    py: Array
    opd_waves: Array
    throughput: Array
    centre_m: tuple[float, float, float]
    radius_m: float

    @property
    def rms_waves(self) -> float:
        """RMS of the OPD about its mean over the passing rays (equal weights), waves."""
        w = self.opd_waves[np.isfinite(self.opd_waves)]
        return float(np.sqrt(np.mean((w - w.mean()) ** 2)))

    @property
    def peak_to_valley_waves(self) -> float:
        """Largest minus smallest OPD over the passing rays, waves."""
        w = self.opd_waves[np.isfinite(self.opd_waves)]
        return float(w.max() - w.min())


def _to_sphere(r: Rays, centre: tuple[float, float, float], radius: float) -> Array:
    """The optical path (m) of rays on the image plane taken back along themselves (air) to the sphere,
    on the pupil's side of its centre."""
    ox, oy, oz = r.x - centre[0], r.y - centre[1], r.z - centre[2]
    b = -(ox * r.dx + oy * r.dy + oz * r.dz)  # along −d
    c = ox * ox + oy * oy + oz * oz - radius * radius
    t = -b + np.sqrt(np.maximum(b * b - c, 0.0))  # the root behind the image point
    return r.opl - t


def wavefront(
    lens: Prescription,
    field_tan: tuple[float, float],
    wavelength_nm: float,
    *,
    n_pupil: int = 64,
    defocus_m: float = 0.0,
    aim_chief: bool = True,
    pupil: tuple[Array, Array] | None = None,
    par: ParaxialFigures | None = None,
    coating: Coating | None = None,
) -> Wavefront:
    """The OPD of the plane wave along ``(t_x, t_y, 1)`` at ``wavelength_nm`` (nm), ``n_pupil`` rays across
    the entrance pupil (or the normalised ``pupil`` points given), on the image plane moved by
    ``defocus_m`` (m) (module docstring); ``coating`` on every glass–air surface for the throughput
    (None: uncoated)."""
    par = par or paraxial_figures(lens, wavelength_nm)
    z_img = lens.track_m + par.bfl_m + defocus_m
    px, py = pupil if pupil is not None else pupil_grid(n_pupil)
    px, py = np.asarray(px, dtype=float), np.asarray(py, dtype=float)
    cp = chief_ray_pupil(lens, par, field_tan, wavelength_nm) if aim_chief else (0.0, 0.0)
    start = launch(par, field_tan, [cp[0]], [cp[1]])
    chief = to_plane(trace(lens, start, wavelength_nm, xp=NUMPY, clip=False), z_img)
    centre = (float(chief.x[0]), float(chief.y[0]), float(chief.z[0]))
    xp_z = lens.track_m + par.exit_pupil_z_m
    radius = float(np.sqrt(centre[0] ** 2 + centre[1] ** 2 + (centre[2] - xp_z) ** 2))
    rays = to_plane(
        trace(lens, launch(par, field_tan, px, py), wavelength_nm, xp=NUMPY, coating=coating), z_img
    )
    ref = _to_sphere(chief, centre, radius)[0]
    opd = (ref - _to_sphere(rays, centre, radius)) / (wavelength_nm * 1e-9)
    return Wavefront(
        lens=lens.name,
        field_tan=(float(field_tan[0]), float(field_tan[1])),
        wavelength_nm=float(wavelength_nm),
        px=px,
        py=py,
        opd_waves=np.where(rays.alive, opd, np.nan),
        throughput=np.where(rays.alive, rays.throughput, 0.0),
        centre_m=centre,
        radius_m=radius,
    )
