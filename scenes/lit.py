"""Which spots are lit: the share of the source's beam that the mirror and the pupil send back.

The returned beam is clipped by the mirror's aperture and by the entrance pupil
(:func:`avubench.optics.vignetting.returned_fraction`, the beam's geometric overlap weighted by
its cos⁴ profile). Far enough off the design attitude none of it comes back: the spot is dark
although its analytic position is on the CCD. :func:`returned_fraction_at` gives the share for
an instrument at its gimbal readings (1 when the instrument's vignetting is off: the render
clips nothing then); :func:`lit_field` maps it over the CCD, for choosing spot positions that
are lit. Spot positions in pixels (METHOD.md §7), angles in rad. The return's geometry, its
footprint in the pupil and its shift off the chief ray (:func:`vignetting_shift_px`) are pure
geometry, in :mod:`avubench.optics.returns`, and named here too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.optics.forward import spot_response
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.optics.returns import geometric_footprint, return_geometry, vignetting_shift_px
from avubench.optics.vignetting import returned_pupil
from avubench.scenes.layout import Layout

__all__ = [
    "LitField",
    "geometric_footprint",
    "geometric_fraction",
    "lit_field",
    "lit_pupil",
    "return_geometry",
    "returned_fraction_at",
    "vignetting_shift_px",
]


def geometric_fraction(inst: Instrument, n_grid: int = 1201) -> float:
    """Share (0–1) of the beam's power that returns into the pupil at ``inst``'s readings, by the
    beam's geometric overlap on an ``n_grid``² grid over the pupil (vignetting as if on)."""
    return geometric_footprint(inst, n_grid)[0]


def lit_pupil(
    inst: Instrument, lay: Layout, n_grid: int = 256, subsample: int = 2, profile: bool = False
) -> NDArray[np.float64]:
    """The main return's lit pupil at the readings of ``lay`` (:func:`scenes.layout.layout`): the
    lit share of each cell of an ``n_grid``² grid over the pupil's square, rows along Y_PO,
    columns along X_PO, each cell ``subsample``² points (:func:`avubench.optics.vignetting.returned_pupil`),
    vignetting as if on. With ``profile``, each point weighted by the beam's cos⁴ profile where
    it left the pupil: the returned beam's irradiance over the pupil, relative to its peak."""
    f = inst.camera.focal_length_m if profile else None
    return returned_pupil(
        *return_geometry(inst, lay),
        n_grid=n_grid,
        subsample=subsample,
        focal_length_m=f,
        reticle_m=inst.reticle_m,
    )


def returned_fraction_at(inst: Instrument, gimbal: GimbalAngles | None = None, n_grid: int = 201) -> float:
    """The share of the beam the render lets back at ``gimbal`` (default ``inst``'s readings):
    :func:`geometric_fraction` with vignetting on, 1 without it. ``n_grid = 201``: to about 0.3 %."""
    if not inst.effects.vignetting:
        return 1.0
    return geometric_fraction(inst if gimbal is None else inst.replace(gimbal=gimbal), n_grid)


@dataclass(frozen=True)
class LitField:
    """The returned share on a grid of spot positions: ``fraction[j, i]`` at ``(xs[i], ys[j])`` px."""

    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    fraction: NDArray[np.float64]

    def at(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        """The share at spot positions ``(x, y)`` px, bilinear between the grid's points."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        fi = np.clip(np.interp(x, self.xs, np.arange(len(self.xs))), 0, len(self.xs) - 1)
        fj = np.clip(np.interp(y, self.ys, np.arange(len(self.ys))), 0, len(self.ys) - 1)
        i0 = np.minimum(fi.astype(int), len(self.xs) - 2)
        j0 = np.minimum(fj.astype(int), len(self.ys) - 2)
        u, v = fi - i0, fj - j0
        f = self.fraction
        return (
            f[j0, i0] * (1 - u) * (1 - v)
            + f[j0, i0 + 1] * u * (1 - v)
            + f[j0 + 1, i0] * (1 - u) * v
            + f[j0 + 1, i0 + 1] * u * v
        )


def lit_field(
    inst: Instrument, window: tuple[float, float, float, float], n: int = 25, n_grid: int = 41
) -> LitField:
    """:func:`returned_fraction_at` on an ``n`` × ``n`` grid of spot positions over ``window``
    (``x0, y0, x1, y1`` px). Each position is reached by turning φ, ψ off ``inst``'s readings along
    the spot's linear response there; the field is smooth, so the grid maps it to a few pixels."""
    g0 = inst.gimbal
    s0, J = spot_response(inst.geometry, g0, inst.camera, inst.reticle_m)
    xs = np.linspace(window[0], window[2], n)
    ys = np.linspace(window[1], window[3], n)
    frac = np.zeros((n, n))
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            d = np.linalg.solve(J, np.array([x, y]) - s0)
            frac[j, i] = returned_fraction_at(inst, g0.offset(d[0], d[1], 0.0), n_grid)
    return LitField(xs, ys, frac)
