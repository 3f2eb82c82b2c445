"""What ``avubench lens show LENS`` prints and draws: the prescription, its paraxial figures, a drawing.

:func:`describe` returns a :class:`LensSummary`; its :meth:`~LensSummary.tables` are
``(title, columns, rows)`` triples (columns as ``(name, unit)``), which the bench turns into its
``Table`` objects, and :meth:`~LensSummary.figure` the drawing (saved by the caller). Lengths in
the tables in mm (the lens file's unit), the wavelength in nm.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from avubench.optics.lens.drawing import draw_lens
from avubench.optics.lens.paraxial import PARAXIAL_COLUMNS, ParaxialFigures, paraxial_figures
from avubench.optics.lens.prescription import PRESCRIPTION_COLUMNS, Prescription, load_lens

__all__ = ["LensSummary", "describe"]


@dataclass(frozen=True)
class LensSummary:
    """A lens and its paraxial figures at ``paraxial.wavelength_nm``."""

    lens: Prescription
    paraxial: ParaxialFigures

    def tables(self) -> tuple[tuple[str, tuple[tuple[str, str], ...], tuple[tuple[Any, ...], ...]], ...]:
        """``(title, columns, rows)``: the prescription (one row per surface), then the paraxial figures."""
        w = self.paraxial.wavelength_nm
        return (
            (f"{self.lens.name}: prescription", PRESCRIPTION_COLUMNS, self.lens.rows()),
            (f"{self.lens.name}: paraxial figures at {w:g} nm", PARAXIAL_COLUMNS, self.paraxial.rows()),
        )

    def figure(self, field_slopes: tuple[float, ...] | None = None) -> Any:
        """The drawing (:func:`~avubench.optics.lens.drawing.draw_lens`), by default with the axis and
        half and all of a 20 % slope field fans (about 11°)."""
        slopes = field_slopes if field_slopes is not None else (0.0, 0.1, 0.2)
        return draw_lens(self.lens, self.paraxial.wavelength_nm, slopes)


def describe(lens: str | Path | Prescription, wavelength_nm: float) -> LensSummary:
    """The summary of ``lens`` (a file, a shipped name or a prescription) at ``wavelength_nm`` (nm)."""
    p = lens if isinstance(lens, Prescription) else load_lens(lens)
    return LensSummary(p, paraxial_figures(p, wavelength_nm))
