"""``avubench lens show``: a lens prescription, its paraxial figures and its drawing, as a result.

:func:`lens_report` reads a lens (a ``.toml`` prescription, a Zemax ``.zmx`` file, or a shipped name:
:func:`avubench.optics.lens.prescription.shipped_lenses`) and returns a :class:`LensReport`: its
tables (the surfaces, then EFL, BFL, FFL, f-number, entrance and exit pupils at the wavelength),
its JSON, and its files (``lens.json``, ``lens.png``, the drawing with meridional ray fans, and
``lens.html``). Lengths in mm as the lens file has them, the wavelength in nm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from avubench.bench.output.result import Result
from avubench.bench.output.table import Column, Table

__all__ = ["LensReport", "lens_report"]


@dataclass(frozen=True)
class LensReport(Result):
    """A lens's summary (:class:`avubench.optics.lens.summary.LensSummary`) and where it came from."""

    kind = "lens"  # the command's name, as its folder's marker says

    source: str
    summary: Any

    def tables(self) -> list[Table]:
        """The prescription, one row per surface, then the paraxial figures."""
        return [
            Table.of(title, tuple(Column(n, u) for n, u in columns), rows)
            for title, columns, rows in self.summary.tables()
        ]

    def to_json(self) -> dict[str, Any]:
        """``lens.json``: the name, the source, the surfaces and the paraxial figures (mm, nm)."""
        lens, par = self.summary.lens, self.summary.paraxial
        surfaces = [  # the lens file's keys and units (optics.lens.prescription)
            {"radius_mm": s.radius_m * 1e3, "thickness_mm": s.thickness_m * 1e3, "glass": s.glass,
             "semi_diameter_mm": s.semi_diameter_m * 1e3, "conic": s.conic,
             "aspheric": [a * 1e-3 ** (2 * j + 3) for j, a in enumerate(s.aspheric)], "stop": s.stop}
            for s in lens.surfaces
        ]  # fmt: skip
        return {
            "name": lens.name,
            "source": self.source,
            "surfaces": surfaces,
            "paraxial": {q: v for q, v, _ in par.rows()},
            "paraxial_units": {q: u for q, _, u in par.rows()},
        }

    def files(self) -> dict[str, Any]:
        """``lens.json``, ``lens.png`` (the drawing) and ``lens.html`` (the tables and the drawing)."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.report import data_uri, figure_png, html_table, img_html, page_html

        png = figure_png(self.summary.figure())
        parts = [f"<h1>{self.summary.lens.name}</h1>", *(html_table(t) for t in self.tables())]
        parts.append(
            img_html("the lens with meridional ray fans (axis, 10 % and 20 % field slopes)", data_uri(png))
        )
        return {
            "lens.json": json_text(self.to_json()) + "\n",
            "lens.png": png,
            "lens.html": page_html(f"avubench lens {self.summary.lens.name}", parts),
        }


def lens_report(lens: str, wavelength_nm: float) -> LensReport:
    """The report of ``lens`` (a file or a shipped name) at ``wavelength_nm`` (nm); a bad lens raises
    :class:`ValueError` in one line."""
    from avubench.optics.lens.summary import describe

    return LensReport(str(lens), describe(lens, wavelength_nm))
