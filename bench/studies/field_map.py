"""``avubench field-map``: where the bench's objective puts a distant point's light over the CCD.

:func:`field_map_report` traces, for an ``n × n`` grid of CCD points, the field whose paraxial image
is each point through the bench's prescription (``camera.objective``;
:func:`avubench.optics.lens.field_map.field_map`, at ``source.wavelength_nm``, the CCD at the back
focal distance plus ``camera.defocus_um``) and returns a :class:`FieldMapReport`: per point the
real chief ray's image off the paraxial image (distortion) and the centre of the light off the
chief ray (coma, astigmatism, vignetting: a beam of uniform radiance over the entrance pupil,
Fresnel-weighted), in px (columns along ``+X_PZS``, rows along ``+Y_PZS``, METHOD.md §7) and as the
α, γ the method would make of such a shift of its spot: ``J · shift`` with ``J`` the exact
solver's ``∂(α, γ)/∂(spot x, y)`` (arcsec per px) at the bench's design attitude (the spot near the
axis; the field points only say where the shift is read, not where the platform points).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.output.result import Result
from avubench.bench.output.table import Column, Table

__all__ = ["FieldMapReport", "field_map_report", "spot_jacobian_arcsec_per_px"]

#: The per-point table's columns (name, unit).
COLUMNS = (
    ("x", "px"), ("y", "px"),
    ("chief − paraxial x", "px"), ("chief − paraxial y", "px"),
    ("light − chief x", "px"), ("light − chief y", "px"),
    ("vignetted", ""),
    ("light − chief: α", "arcsec"), ("light − chief: γ", "arcsec"),
    ("chief − paraxial: α", "arcsec"), ("chief − paraxial: γ", "arcsec"),
)  # fmt: skip


def spot_jacobian_arcsec_per_px(bench: Any) -> np.ndarray:
    """``∂(α, γ)/∂(spot x_px, y_px)`` (arcsec per px; rows α, γ) of the exact solver at the bench's
    design attitude, by central differences of ±1 px about the predicted spot."""
    from avubench.optics.forward import normal_from_spot, predict_spot
    from avubench.optics.solvers import solve_exact
    from avubench.optics.units import ARCSEC

    geom, gimbal, cam = bench.geometry(), bench.design_gimbal(), bench.camera_model()
    ret = bench.reticle_m()
    x0, y0 = predict_spot(geom, gimbal, cam, ret).spot_px
    J = np.empty((2, 2))
    for k, (dx, dy) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        ends = []
        for s in (1.0, -1.0):
            sol = solve_exact(geom, gimbal, normal_from_spot(cam, (x0 + s * dx, y0 + s * dy), ret))
            ends.append(np.array([sol.alpha, sol.gamma]))
        J[:, k] = (ends[0] - ends[1]) / 2.0 / ARCSEC
    return J


@dataclass(frozen=True)
class FieldMapReport(Result):
    """The map (:class:`avubench.optics.lens.field_map.FieldMap`) of the bench's objective, and ``J``
    (:func:`spot_jacobian_arcsec_per_px`, arcsec per px, rows α, γ)."""

    bench_origin: str
    map: Any
    jacobian_arcsec_per_px: tuple[tuple[float, float], tuple[float, float]]

    def _angles(self, dx: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        J = np.asarray(self.jacobian_arcsec_per_px)
        return J[0, 0] * dx + J[0, 1] * dy, J[1, 0] * dx + J[1, 1] * dy

    def rows(self) -> list[tuple[float, ...]]:
        """One row per field point (:data:`COLUMNS`)."""
        m = self.map
        la, lg = self._angles(m.light_dx_px, m.light_dy_px)
        ca, cg = self._angles(m.chief_dx_px, m.chief_dy_px)
        cols = (m.x_px, m.y_px, m.chief_dx_px, m.chief_dy_px, m.light_dx_px, m.light_dy_px, m.vignetted,
                la, lg, ca, cg)  # fmt: skip
        return [tuple(float(c.flat[i]) for c in cols) for i in range(m.x_px.size)]

    def tables(self) -> list[Table]:
        """The per-point table, from the axis in px (the CCD's principal point)."""
        m = self.map
        title = (f"field map: {m.lens} at {m.wavelength_nm:g} nm, the CCD {m.defocus_m * 1e6:g} µm behind "
                 "the back focal plane")  # fmt: skip
        return [Table.of(title, tuple(Column(n, u) for n, u in COLUMNS), self.rows())]

    def to_json(self) -> dict[str, Any]:
        """``field_map.json``: the bench, the lens, the Jacobian and the per-point rows (their units)."""
        m = self.map
        return {
            "bench": self.bench_origin,
            "lens": m.lens,
            "wavelength_nm": m.wavelength_nm,
            "defocus_um": m.defocus_m * 1e6,
            "pixel_pitch_um": m.pixel_pitch_m * 1e6,
            "jacobian_arcsec_per_px": [list(r) for r in self.jacobian_arcsec_per_px],
            "columns": [{"name": n, "unit": u} for n, u in COLUMNS],
            "rows": [list(r) for r in self.rows()],
        }

    def figure(self) -> Any:
        """Two quiver panels over the CCD: chief − paraxial, light − chief (arrows scaled to be seen)."""
        from matplotlib.figure import Figure

        m = self.map
        fig = Figure(figsize=(10, 4.6))
        for ax, (u, v, what) in zip(
            fig.subplots(1, 2),
            ((m.chief_dx_px, m.chief_dy_px, "chief ray − paraxial image"),
             (m.light_dx_px, m.light_dy_px, "centre of light − chief ray")),
            strict=True,
        ):  # fmt: skip
            big = float(np.max(np.hypot(u, v))) or 1.0
            spacing = float(np.ptp(m.x_px) or 1.0) / max(1, m.x_px.shape[1] - 1)  # px between points
            q = ax.quiver(m.x_px, m.y_px, u, v, angles="xy", scale_units="xy", scale=big / (0.4 * spacing))
            ax.quiverkey(q, 0.8, 1.04, big, f"{big:.3g} px", labelpos="E")
            ax.set_title(what, loc="left", fontsize=10)
            ax.set_xlabel("x from the axis, px")
            ax.set_ylabel("y from the axis, px")
            ax.invert_yaxis()  # rows grow downwards, as the image shows them
            ax.set_aspect("equal")
        fig.suptitle(f"{m.lens}, {m.wavelength_nm:g} nm", fontsize=10)
        return fig

    def files(self) -> dict[str, Any]:
        """``field_map.json``, ``field_map.png`` (the quivers) and ``field_map.html``."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.report import data_uri, figure_png, html_table, img_html, page_html

        png = figure_png(self.figure())
        parts = [f"<h1>field map: {self.map.lens}</h1>", *(html_table(t) for t in self.tables()),
                 img_html("shifts over the CCD", data_uri(png))]  # fmt: skip
        return {
            "field_map.json": json_text(self.to_json()) + "\n",
            "field_map.png": png,
            "field_map.html": page_html(f"avubench field-map {self.map.lens}", parts),
        }


def field_map_report(bench: Any, n: int = 5, n_pupil: int = 32) -> FieldMapReport:
    """The field map of ``bench``'s objective over its CCD, ``n × n`` points, ``n_pupil`` rays across
    the pupil (module docstring); :class:`ValueError` in one line for the thin lens (it has none)."""
    from avubench.optics.lens.field_map import field_map

    inst = bench.instrument()
    if inst.objective is None:
        raise ValueError(
            'field-map: the bench\'s camera.objective is "thin": name a lens (avubench lens list)'
        )
    cam = inst.camera
    p = cam.pixel_pitch_m
    fm = field_map(
        inst.objective, inst.source.wavelength_nm, pixel_pitch_m=p, half_width_m=(cam.width_px - 1) / 2.0 * p,
        half_height_m=(cam.height_px - 1) / 2.0 * p, n=n, defocus_m=cam.defocus_m, n_pupil=n_pupil,
    )  # fmt: skip
    J = spot_jacobian_arcsec_per_px(bench)
    return FieldMapReport(
        bench.origin, fm, ((float(J[0, 0]), float(J[0, 1])), (float(J[1, 0]), float(J[1, 1])))
    )
