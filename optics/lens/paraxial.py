"""Paraxial figures of a prescription by the y-nu ray trace: focal lengths, f-number, pupils.

Lens frame and units of :mod:`avubench.optics.lens.prescription` (metres; ``z`` along the axis,
light towards ``+z``, first vertex at 0). A paraxial ray is its height ``y`` (m) and its reduced
slope ``n·u`` at each surface: refraction ``n′u′ = n·u − y·c·(n′ − n)``, transfer
``y ← y + t·u′``. Everything is linear in the ray, so two rays give the system: the axial ray
from infinity (``y = 1, u = 0``) and a ray through the first vertex (``y = 0, u = 1``).

- EFL ``= −y₁/u′_k`` of the axial ray (image space air), BFL ``= −y_k/u′_k`` (from the last vertex);
  FFL: the front focal point's distance ahead of the first vertex.
- Entrance pupil: the stop's paraxial image in object space: the chief ray (the combination of
  the two rays that crosses the stop's centre) crosses the axis at its position; its diameter
  is the stop's, times ``y₁/y_stop`` of the axial ray. Exit pupil: where the chief ray crosses
  the axis in image space, its diameter twice the axial ray's height there (scaled likewise).
- f-number: EFL / entrance-pupil diameter (object at infinity).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from avubench.optics.lens.prescription import Prescription

__all__ = ["PARAXIAL_COLUMNS", "ParaxialFigures", "paraxial_figures", "paraxial_trace"]

#: The columns of :meth:`ParaxialFigures.rows`.
PARAXIAL_COLUMNS = (("quantity", ""), ("value", ""), ("unit", ""))


def paraxial_trace(
    lens: Prescription, y: float, nu: float, wavelength_nm: float
) -> tuple[list[float], list[float]]:
    """Heights ``y`` (m) at each surface and reduced slopes ``n·u`` after each (rad), for the paraxial ray
    of height ``y`` (m) and reduced slope ``nu`` at the first vertex (object space, air)."""
    n = lens.indices(wavelength_nm)
    ys, nus = [], []
    for k, s in enumerate(lens.surfaces):
        nu = nu - y * s.curvature * (n[k + 1] - n[k])
        ys.append(y)
        nus.append(nu)
        y = y + s.thickness_m * nu / n[k + 1]
    return ys, nus


@dataclass(frozen=True)
class ParaxialFigures:
    """A lens's paraxial figures at ``wavelength_nm`` (module docstring). Lengths in metres; pupil
    positions along ``z``: the entrance pupil's from the first vertex, the exit pupil's from the last
    (negative: ahead of it)."""

    lens: str
    wavelength_nm: float
    efl_m: float
    bfl_m: float
    ffl_m: float
    f_number: float
    entrance_pupil_z_m: float
    entrance_pupil_diameter_m: float
    exit_pupil_z_m: float
    exit_pupil_diameter_m: float
    track_m: float

    def rows(self) -> tuple[tuple[str, float, str], ...]:
        """``(quantity, value, unit)`` rows (:data:`PARAXIAL_COLUMNS`), lengths in mm."""
        mm = 1e3
        return (
            ("wavelength", self.wavelength_nm, "nm"),
            ("effective focal length (EFL)", self.efl_m * mm, "mm"),
            ("back focal length (BFL, last vertex to focus)", self.bfl_m * mm, "mm"),
            ("front focal length (FFL, focus to first vertex)", self.ffl_m * mm, "mm"),
            ("f-number", self.f_number, ""),
            ("entrance pupil position (from the first vertex)", self.entrance_pupil_z_m * mm, "mm"),
            ("entrance pupil diameter", self.entrance_pupil_diameter_m * mm, "mm"),
            ("exit pupil position (from the last vertex)", self.exit_pupil_z_m * mm, "mm"),
            ("exit pupil diameter", self.exit_pupil_diameter_m * mm, "mm"),
            ("track (first to last vertex)", self.track_m * mm, "mm"),
        )

    def as_dict(self) -> dict[str, Any]:
        """The figures by field name (metres, nm)."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def paraxial_figures(lens: Prescription, wavelength_nm: float) -> ParaxialFigures:
    """The paraxial figures of ``lens`` at ``wavelength_nm`` (nm) (module docstring)."""
    ya, nua = paraxial_trace(lens, 1.0, 0.0, wavelength_nm)  # axial ray, from infinity
    yb, nub = paraxial_trace(lens, 0.0, 1.0, wavelength_nm)  # through the first vertex
    if nua[-1] == 0.0:
        raise ValueError(f"lens {lens.name}: afocal (no paraxial focus)")
    efl = -1.0 / nua[-1]
    bfl = -ya[-1] / nua[-1]
    # Front focus: the ray a + β·b leaves parallel (u′ = 0) for β = −u′_a/u′_b; of height 1 and
    # slope β at the first vertex, it crossed the axis at z = −1/β: FFL = 1/β ahead of the vertex.
    beta = -nua[-1] / nub[-1]
    ffl = 1.0 / beta
    st = lens.stop_index
    # Chief ray: α·a + b, zero height at the stop (α = −y_b/y_a there); in object space its height
    # at z = 0 is α and its slope 1, so it crosses the axis at z = −α.
    alpha = -yb[st] / ya[st]
    ep_z = -alpha
    scale = lens.surfaces[st].semi_diameter_m / abs(ya[st])  # axial ray scaled to the stop's edge
    epd = 2.0 * scale  # its object-space height: 1·scale
    yc, uc = alpha * ya[-1] + yb[-1], alpha * nua[-1] + nub[-1]
    xp_z = -yc / uc
    xpd = 2.0 * scale * abs(ya[-1] + nua[-1] * xp_z)
    return ParaxialFigures(
        lens=lens.name,
        wavelength_nm=float(wavelength_nm),
        efl_m=efl,
        bfl_m=bfl,
        ffl_m=ffl,
        f_number=efl / epd,
        entrance_pupil_z_m=ep_z,
        entrance_pupil_diameter_m=epd,
        exit_pupil_z_m=xp_z,
        exit_pupil_diameter_m=xpd,
        track_m=lens.track_m,
    )
