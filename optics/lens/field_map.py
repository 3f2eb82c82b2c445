"""Across the CCD: where a real objective puts the light of a distant point, against its chief ray
and its paraxial image.

For a grid of CCD points (``n`` × ``n`` over the sensor's half-widths, pixels from the axis, lens
frame of :mod:`avubench.optics.lens.prescription`: the image of slopes ``t`` lies near ``+EFL·t``),
the field slopes whose paraxial image is that point are traced (:func:`~avubench.optics.lens.spot.spot`)
onto the paraxial image plane moved by ``defocus_m``. Per point, in px (``pixel_pitch_m``):

- ``chief − paraxial``: the real chief ray's image off the paraxial image (distortion, and lateral
  colour between wavelengths);
- ``light − chief``: the centre of the light (the rays' image points weighted by their Fresnel
  throughput: a beam of uniform radiance over the entrance pupil) off the chief ray's image, what
  coma, vignetting and defocus add.

Converting these to α, γ is the bench's (``field-map``), by the camera model's plate scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.optics.lens.fresnel import Coating
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import Prescription
from avubench.optics.lens.spot import spot

__all__ = ["FIELD_MAP_COLUMNS", "FieldMap", "field_map"]

Array = NDArray[np.float64]

#: The columns of :meth:`FieldMap.rows`.
FIELD_MAP_COLUMNS = (
    ("x", "px"),
    ("y", "px"),
    ("chief − paraxial x", "px"),
    ("chief − paraxial y", "px"),
    ("light − chief x", "px"),
    ("light − chief y", "px"),
    ("vignetted", ""),
)


@dataclass(frozen=True)
class FieldMap:
    """The map (module docstring): arrays of shape ``(n, n)``, rows along ``y``, columns along ``x``."""

    lens: str
    wavelength_nm: float
    defocus_m: float
    pixel_pitch_m: float
    x_px: Array
    y_px: Array
    chief_dx_px: Array
    chief_dy_px: Array
    light_dx_px: Array
    light_dy_px: Array
    vignetted: Array

    def rows(self) -> tuple[tuple[float, ...], ...]:
        """One row per field point (:data:`FIELD_MAP_COLUMNS`)."""
        cols = (self.x_px, self.y_px, self.chief_dx_px, self.chief_dy_px, self.light_dx_px, self.light_dy_px,
                self.vignetted)  # fmt: skip
        return tuple(tuple(float(c.flat[i]) for c in cols) for i in range(self.x_px.size))


def field_map(
    lens: Prescription,
    wavelength_nm: float,
    *,
    pixel_pitch_m: float,
    half_width_m: float,
    half_height_m: float,
    n: int = 5,
    defocus_m: float = 0.0,
    n_pupil: int = 32,
    coating: Coating | None = None,
) -> FieldMap:
    """The field map of ``lens`` at ``wavelength_nm`` (nm) over a CCD of half-sizes ``half_width_m``,
    ``half_height_m`` (m) and pitch ``pixel_pitch_m`` (m), ``n`` × ``n`` points (module docstring)."""
    if n < 1:
        raise ValueError(f"field_map: n must be ≥ 1, got {n}")
    par = paraxial_figures(lens, wavelength_nm)
    u = np.linspace(-1.0, 1.0, n) if n > 1 else np.zeros(1)
    X, Y = np.meshgrid(u * half_width_m, u * half_height_m)
    out = {k: np.zeros(X.shape) for k in ("cx", "cy", "lx", "ly", "v")}
    for idx in np.ndindex(X.shape):
        t = (X[idx] / par.efl_m, Y[idx] / par.efl_m)
        s = spot(lens, t, wavelength_nm, n_pupil=n_pupil, defocus_m=defocus_m, coating=coating, par=par)
        light = s.centre_of_light_m
        out["cx"][idx] = (s.chief_m[0] - s.paraxial_m[0]) / pixel_pitch_m
        out["cy"][idx] = (s.chief_m[1] - s.paraxial_m[1]) / pixel_pitch_m
        out["lx"][idx] = (light[0] - s.chief_m[0]) / pixel_pitch_m
        out["ly"][idx] = (light[1] - s.chief_m[1]) / pixel_pitch_m
        out["v"][idx] = s.vignetted
    return FieldMap(
        lens=lens.name,
        wavelength_nm=float(wavelength_nm),
        defocus_m=float(defocus_m),
        pixel_pitch_m=float(pixel_pitch_m),
        x_px=X / pixel_pitch_m,
        y_px=Y / pixel_pitch_m,
        chief_dx_px=out["cx"],
        chief_dy_px=out["cy"],
        light_dx_px=out["lx"],
        light_dy_px=out["ly"],
        vignetted=out["v"],
    )
