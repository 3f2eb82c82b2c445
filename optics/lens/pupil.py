"""The pupil function of a field point: the wave over the entrance pupil, for its far field.

Lens frame and units of :mod:`avubench.optics.lens.prescription` (metres), a single pass with the
object at infinity (the field point a plane wave along ``(t_x, t_y, 1)``, :mod:`.spot`). Over the
square ``[−1, 1]²`` of normalised entrance-pupil coordinates (``p_x`` along x, ``p_y`` along y:
columns and rows), ``N`` cells a side and ``s × s`` rays a cell, each ray inside the unit circle is
traced (:func:`avubench.optics.lens.wavefront.wavefront`): stopped by any aperture it is dark, else
it carries the amplitude ``√T`` (``T`` its Fresnel throughput; a uniform beam over the pupil) and
its OPD (waves, against the reference sphere about the chief ray's image, W > 0 where the path is
shorter: Zemax's and optiland's sign). A cell holds the mean of ``√T · exp(−2πi·OPD)`` over its rays
and ``Σ T / s²`` of the flux: the far field's ``P = a·exp(2πiW)`` with the phase ``W = −OPD``, as
optiland's pupil ``A·exp(−2πi·OPD)`` under the same transform (tests: optiland's PSF, and coma's
shift on the side of the traced spot's centroid).

With :func:`avubench.scenes.farfield.pupil_far_field`, its far field is the PSF on the image plane
about the chief ray's image, in units of ``λ F_w`` (the far field's ``λ z_i / D``): ``F_w`` the
working F-number, ``1/(2 NA)`` with ``NA²`` the mean of ``sin²`` of the angles between the chief ray
and the four marginal rays ``p = (0, ±1), (±1, 0)`` that pass (as Zemax and optiland scale their
FFT PSF; the entrance pupil's grid mapped onto the image space's directions by one scale, the
pupil's own distortion off the axis left out: the far field's centroid is 3–17 % off the traced
spot's at the shipped designs' mid-field and corner, docs/LENS.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.fresnel import Coating
from avubench.optics.lens.paraxial import ParaxialFigures, paraxial_figures
from avubench.optics.lens.prescription import Prescription
from avubench.optics.lens.spot import chief_ray_pupil, launch
from avubench.optics.lens.trace import trace
from avubench.optics.lens.wavefront import wavefront

__all__ = [
    "DIFFRACTION_REACH",
    "PupilFunction",
    "cell_field",
    "pupil_function",
    "transverse_aberration_units",
    "working_f_number",
]

#: The far field's reach beyond the largest transverse aberration, units of ``λ F_w``.
DIFFRACTION_REACH = 16.0
#: The finest pupil grid, cells a side (:func:`pupil_function` doubles ``n_grid`` up to it).
MAX_GRID = 1024


@dataclass(frozen=True)
class PupilFunction:
    """A field point's pupil function on the entrance pupil's square (module docstring).

    field
        ``N × N`` complex: each cell's mean of ``√T · exp(−2πi·OPD)``; rows along the lens
        frame's y, columns along its x (the image plane's axes).
    flux
        ``Σ`` over the cells of their mean ``T`` (cells; the full circle without loss: ``π N²/4``).
    unit_m
        ``λ F_w``, m: the far field's unit on the image plane.
    reach_units
        the largest transverse aberration over the passing rays plus :data:`DIFFRACTION_REACH`,
        units of ``λ F_w``: the table's half-width that holds the PSF.
    centre_m
        the chief ray's image point (the reference sphere's centre, the far field's origin), lens frame, m.
    subsample
        rays a cell along each axis (a cell's value their mean).
    """

    lens: str
    field_tan: tuple[float, float]
    wavelength_nm: float
    field: NDArray[np.complex128]
    flux: float
    unit_m: float
    reach_units: float
    centre_m: tuple[float, float, float]
    subsample: int


def working_f_number(
    lens: Prescription,
    par: ParaxialFigures,
    field_tan: tuple[float, float],
    wavelength_nm: float,
    chief_pupil: tuple[float, float] = (0.0, 0.0),
) -> float:
    """``1/(2 NA)`` of the image-space cone about the chief ray through ``chief_pupil`` (normalised
    entrance-pupil coordinates) at field slopes ``t`` (module docstring); image space in air."""
    px = np.array([chief_pupil[0], 0.0, 0.0, 1.0, -1.0])
    py = np.array([chief_pupil[1], 1.0, -1.0, 0.0, 0.0])
    r = trace(lens, launch(par, field_tan, px, py), wavelength_nm, xp=NUMPY)
    cos = np.clip(r.dx[1:] * r.dx[0] + r.dy[1:] * r.dy[0] + r.dz[1:] * r.dz[0], -1.0, 1.0)
    na2 = 1.0 - cos * cos
    na2 = na2[r.alive[1:]] if r.alive[1:].any() else na2
    return 1.0 / (2.0 * math.sqrt(float(np.mean(na2))))


def pupil_function(
    lens: Prescription,
    field_tan: tuple[float, float],
    wavelength_nm: float,
    *,
    n_grid: int = 128,
    subsample: int = 2,
    defocus_m: float = 0.0,
    aim_chief: bool = True,
    fresnel: bool = True,
    coating: Coating | None = None,
    par: ParaxialFigures | None = None,
) -> PupilFunction:
    """The pupil function of the plane wave along ``(t_x, t_y, 1)`` at ``wavelength_nm`` (nm) on the
    paraxial image plane moved by ``defocus_m`` (m): ``n_grid`` cells across the entrance pupil,
    ``subsample²`` rays a cell (module docstring). ``aim_chief``: the chief ray through the stop's
    centre (else through the paraxial entrance pupil's, as optiland takes it); ``fresnel``: the
    amplitude carries the rays' Fresnel throughput (``coating`` on every glass–air surface), else 1
    where they pass (optiland's scalar PSF). ``n_grid`` is doubled (up to :data:`MAX_GRID`) until the
    wave's phase turns by at most a quarter wave across a cell and the grid's replicas of the spot
    (``N`` units of ``λ F_w`` off it) clear the far field's table."""
    par = par or paraxial_figures(lens, wavelength_nm)
    n = n_grid
    while True:
        cells = _cells(
            lens, field_tan, wavelength_nm, n, subsample, defocus_m, aim_chief, fresnel, coating, par
        )
        field, flux, aberration, centre = cells
        # The wave's phase turns by at most a quarter wave across a cell (aberration / N waves), and
        # the grid's replicas of the spot (N units off it) clear the table: N ≥ 2·aberration + reach.
        if n >= max(4.0 * aberration, 2.0 * aberration + DIFFRACTION_REACH):
            break
        if n >= MAX_GRID:
            raise ValueError(
                f"{lens.name}: the wavefront at field slopes {field_tan} throws light {aberration:.0f} "
                f"units of λF off the chief ray: more than a {MAX_GRID}-cell pupil grid samples"
            )
        n *= 2
    cp = chief_ray_pupil(lens, par, field_tan, wavelength_nm) if aim_chief else (0.0, 0.0)
    return PupilFunction(
        lens=lens.name,
        field_tan=(float(field_tan[0]), float(field_tan[1])),
        wavelength_nm=float(wavelength_nm),
        field=field,
        flux=flux,
        unit_m=wavelength_nm * 1e-9 * working_f_number(lens, par, field_tan, wavelength_nm, cp),
        reach_units=aberration + DIFFRACTION_REACH,
        centre_m=centre,
        subsample=subsample,
    )


def _cells(
    lens: Prescription,
    field_tan: tuple[float, float],
    wavelength_nm: float,
    n_grid: int,
    subsample: int,
    defocus_m: float,
    aim_chief: bool,
    fresnel: bool,
    coating: Coating | None,
    par: ParaxialFigures,
) -> tuple[NDArray[np.complex128], float, float, tuple[float, float, float]]:
    """``(field, flux, largest transverse aberration in units of λ F_w, the chief ray's image)`` on an
    ``n_grid``-cell grid (:func:`pupil_function`)."""
    m = n_grid * subsample
    u = (np.arange(m) + 0.5) / m * 2.0 - 1.0
    gx, gy = np.meshgrid(u, u)
    inside = gx * gx + gy * gy <= 1.0
    w = wavefront(lens, field_tan, wavelength_nm, pupil=(gx[inside], gy[inside]), defocus_m=defocus_m,
                  aim_chief=aim_chief, par=par, coating=coating)  # fmt: skip
    opd = np.full((m, m), np.nan)
    opd[inside] = w.opd_waves
    if not np.isfinite(opd).any():
        raise ValueError(f"{lens.name}: no ray passes at field slopes {field_tan}: the pupil is dark")
    t = np.zeros((m, m))
    t[inside] = w.throughput if fresnel else np.isfinite(w.opd_waves).astype(float)
    lit = np.isfinite(opd)
    opd = np.nan_to_num(opd)
    slope = transverse_aberration_units(opd, lit)
    return cell_field(t, opd, n_grid, subsample), float(t.sum()) / subsample**2, slope, w.centre_m


def transverse_aberration_units(opd_waves: NDArray[np.float64], lit: NDArray[np.bool_]) -> float:
    """The largest transverse aberration of an ``m × m`` grid of rays over a pupil's square, in
    units of its far field (``λ F_w``, ``λ/D`` in angle): the OPD's slope (waves) between lit
    neighbours (``lit``), times the ``m`` steps across the square."""
    m = opd_waves.shape[0]
    sx = np.where(lit[:, 1:] & lit[:, :-1], np.diff(opd_waves, axis=1), 0.0)
    sy = np.where(lit[1:] & lit[:-1], np.diff(opd_waves, axis=0), 0.0)
    return float(np.hypot(sx[:-1], sy[:, :-1]).max()) * m


def cell_field(
    power: NDArray[np.float64], opd_waves: NDArray[np.float64], n_grid: int, subsample: int
) -> NDArray[np.complex128]:
    """The pupil function ``√power · exp(−2πi·OPD)`` of an ``m × m`` grid of rays (``m = n_grid ·
    subsample``; ``power`` 0 where a ray is stopped, ``opd_waves`` there any finite number), as the
    mean over each cell's ``subsample²`` rays: ``n_grid × n_grid`` complex."""
    amplitude = np.sqrt(power) * np.exp(-2j * np.pi * opd_waves)
    return amplitude.reshape(n_grid, subsample, n_grid, subsample).mean(axis=(1, 3))
