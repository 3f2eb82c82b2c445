"""Which spots are lit: the share of the source's beam that the mirror and the pupil send back.

The returned beam is clipped by the mirror's aperture and by the entrance pupil
(:func:`avubench.optics.vignetting.returned_fraction`, the beam's geometric overlap weighted by
its cos⁴ profile). Far enough off the design attitude none of it comes back: the spot is dark
although its analytic position is on the CCD. :func:`returned_fraction_at` gives the share for
an instrument at its gimbal readings (1 when the instrument's vignetting is off: the render
clips nothing then); :func:`lit_field` maps it over the CCD, for choosing spot positions that
are lit. Spot positions in pixels (METHOD.md §7), angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.forward import predict_spot, source_direction, spot_response
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.optics.vignetting import returned_footprint, returned_pupil
from avubench.scenes.layout import Layout, layout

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


def vignetting_shift_px(
    inst: Instrument, gimbal: GimbalAngles | None = None, n_grid: int = 201, at_ccd: bool = False
) -> tuple[float, float]:
    """How far (px, column and row) the returned beam's geometry moves the defocused spot's centroid
    off its chief ray (:func:`avubench.optics.forward.predict_spot`), at ``gimbal`` (default
    ``inst``'s readings). Pupil axes X_PO, Y_PO, m; ``k = −δ/(f·p)`` px per metre.

    ``source.reticle_plane = "focal"``: the clipping. The rays that come back re-enter the pupil
    about their mean point ``a``, and a ray through ``a`` meets the CCD, ``δ`` behind the focus,
    ``k·a`` from the chief ray; 0 without vignetting or defocus, NaN when nothing comes back. The
    rays are weighted by the beam's cos⁴ profile where they leave the pupil, or with ``at_ccd`` as
    the render weights them, by the CCD's cos⁴ view of the point where they re-enter
    (:func:`avubench.optics.vignetting.returned_footprint`'s ``ccd_point``): the two differ by a
    few per cent of the shift where the shear is large.

    ``"ccd_conjugate"``: the return is a sharp image, where every ray of the returned beam lands,
    clipped or not: ``k·h`` from the chief ray's spot, ``h`` the point where the chief ray
    (leaving the pupil's centre) re-enters the pupil (:meth:`scenes.layout.Layout.chief_return`).
    """
    cam = inst.camera
    g = inst.gimbal if gimbal is None else gimbal
    k = -cam.defocus_m / cam.focal_length_m / cam.pixel_pitch_m
    if cam.defocus_m == 0.0:
        return 0.0, 0.0
    if inst.source.reticle_plane == "ccd_conjugate":
        lay = layout(inst, g)
        _, hx, hy = lay.chief_return(lay.C_PO_O.T @ source_direction(cam, inst.reticle_m))
        return k * hx, k * hy
    if not inst.effects.vignetting:
        return 0.0, 0.0
    at = inst.replace(gimbal=g)
    ccd = None
    if at_ccd:
        x, y = cam.pixel_to_ccd_xy(*predict_spot(at.geometry, g, cam, at.reticle_m).spot_px)
        ccd = (float(x), float(y), cam.image_distance_m)
    _, ax, ay = geometric_footprint(at, n_grid, ccd)
    return k * ax, k * ay


def return_geometry(inst: Instrument, lay: Layout) -> tuple[Any, ...]:
    """The beam's and the mirror's geometry at the readings of ``lay``, as the first eleven
    arguments of :func:`avubench.optics.vignetting.returned_footprint` and
    :func:`~avubench.optics.vignetting.returned_pupil` take it: the pupil (centre, axis, X_PO,
    radius), the beam leaving it (the reticle centre's direction), the coated face (centre,
    normal, in-plane axes) and its aperture (half-size, shape). Frame O, metres."""
    C, face = lay.C_PO_O, lay.reflector
    s_O = C.T @ source_direction(inst.camera, inst.reticle_m)
    return (
        lay.pupil_O, C[2], C[0], lay.pupil_radius_m, s_O, face.centre_O, face.normal_O, face.x_O,
        face.y_O, lay.mirror_half_size_m, lay.mirror_shape,
    )  # fmt: skip


def geometric_footprint(
    inst: Instrument, n_grid: int = 1201, ccd_point: tuple[float, float, float] | None = None
) -> tuple[float, float, float]:
    """:func:`avubench.optics.vignetting.returned_footprint` at ``inst``'s readings: the returned share
    (0–1) and the mean point (m, pupil axes X_PO, Y_PO) where it re-enters the pupil (vignetting as if on).
    ``ccd_point``: weight the rays as the CCD at that point sees them (see there)."""
    geometry = return_geometry(inst, layout(inst))
    cam = inst.camera
    return returned_footprint(
        *geometry, cam.focal_length_m, inst.reticle_m, n_grid=n_grid, ccd_point=ccd_point
    )


def lit_pupil(inst: Instrument, lay: Layout, n_grid: int = 256, subsample: int = 2) -> NDArray[np.float64]:
    """The main return's lit pupil at the readings of ``lay`` (:func:`scenes.layout.layout`): the
    lit share of each cell of an ``n_grid``² grid over the pupil's square, rows along Y_PO,
    columns along X_PO, each cell ``subsample``² points (:func:`avubench.optics.vignetting.returned_pupil`),
    vignetting as if on."""
    return returned_pupil(*return_geometry(inst, lay), n_grid=n_grid, subsample=subsample)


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
