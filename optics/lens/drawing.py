"""A drawing of a prescription: the lens's profile in the meridional plane with a few real rays.

Lens frame (:mod:`avubench.optics.lens.prescription`), drawn in millimetres: ``z`` across,
``y`` up. Each surface is its sag curve over its semi-diameter; an element's two surfaces are
joined at their edges (the larger semi-diameter's flat); the stop is drawn as two bars. The rays
are meridional fans of ``n_rays`` over the entrance pupil at each field slope, traced to the
paraxial image plane; those an aperture stops end where they are stopped. Returns a matplotlib
figure (the caller saves it: the optics layer writes no files).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from avubench.optics.arrays import NUMPY
from avubench.optics.lens.glass import AIR
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import Prescription
from avubench.optics.lens.spot import launch
from avubench.optics.lens.trace import Rays, to_plane, trace

__all__ = ["draw_lens"]


def draw_lens(
    lens: Prescription,
    wavelength_nm: float,
    field_slopes: Sequence[float] = (0.0,),
    n_rays: int = 7,
) -> Any:
    """The figure of ``lens`` with meridional ray fans at the field slopes ``t_y`` (dimensionless:
    ``tan`` of the field angle) at ``wavelength_nm`` (nm) (module docstring)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4))
    ax = fig.add_subplot()
    zs = lens.vertices_m
    edges = []
    for k, s in enumerate(lens.surfaces):
        y = np.linspace(-s.semi_diameter_m, s.semi_diameter_m, 101)
        z = zs[k] + s.sag(y * y, NUMPY)
        edges.append((z[0], z[-1]))
        if s.stop and s.curvature == 0.0:
            top = 1.3 * s.semi_diameter_m
            for sgn in (1, -1):
                ax.plot([zs[k] * 1e3] * 2, [sgn * s.semi_diameter_m * 1e3, sgn * top * 1e3], "k", lw=2)
        else:
            ax.plot(z * 1e3, y * 1e3, "k", lw=1)
    for k in range(1, len(lens.surfaces)):
        if lens.surfaces[k - 1].glass != AIR:  # an element's rim between surfaces k − 1 and k
            a, b = lens.surfaces[k - 1], lens.surfaces[k]
            h = max(a.semi_diameter_m, b.semi_diameter_m)
            for sgn, i in ((1, 1), (-1, 0)):
                za = zs[k - 1] + a.sag(h * h, NUMPY) if h > a.semi_diameter_m else edges[k - 1][i]
                zb = zs[k] + b.sag(h * h, NUMPY) if h > b.semi_diameter_m else edges[k][i]
                ax.plot([za * 1e3, zb * 1e3], [sgn * h * 1e3] * 2, "k", lw=1)
    par = paraxial_figures(lens, wavelength_nm)
    z_img = lens.track_m + par.bfl_m
    py = np.linspace(-1.0, 1.0, n_rays)
    for j, t in enumerate(field_slopes):
        start = launch(par, (0.0, float(t)), np.zeros(n_rays), py)
        start = to_plane(start, min(-0.1 * par.efl_m, zs[0] - 0.05 * par.efl_m))
        path: list[Rays] = [start]
        end = trace(lens, start, wavelength_nm, xp=NUMPY, record=path)
        path.append(to_plane(end, z_img))
        z = np.array([r.z for r in path])
        y = np.array([r.y for r in path])
        alive = np.array([r.alive for r in path])
        colour = f"C{j}"
        for i in range(n_rays):
            last = len(path) if alive[-1, i] else int(np.argmin(alive[:, i])) + 1
            ax.plot(z[:last, i] * 1e3, y[:last, i] * 1e3, colour, lw=0.6)
    ax.axhline(0.0, color="0.6", lw=0.5, ls="--")
    ax.axvline(z_img * 1e3, color="0.4", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("z, mm (optical axis; light travels to the right)")
    ax.set_ylabel("y, mm")
    ax.set_title(
        f"{lens.name}\nEFL {par.efl_m * 1e3:.3f} mm, f/{par.f_number:.3f}, BFL {par.bfl_m * 1e3:.3f} mm "
        f"at {wavelength_nm:g} nm",
        fontsize=9,
    )
    fig.tight_layout()
    return fig
