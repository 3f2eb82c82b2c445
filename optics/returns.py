"""The returned beam at an instrument's readings: its geometry, where it re-enters the pupil, and
how far that moves the spot's light off the chief ray.

Pure geometry on numpy (no scene): the placements of :mod:`avubench.optics.layout`, the overlap of
:mod:`avubench.optics.vignetting`. :func:`vignetting_shift_px` is the one prediction of the return's
shift (px, column and row, METHOD.md §7) from the known geometry: the render's ROI, the truth
record's ``return_shift_*_px``, the self-calibration's plan and the solver's correction
(:func:`avubench.pipeline.solve.predicted_return_shift_px`) all take it from here. Frame O and the
pupil axes X_PO, Y_PO, metres; angles in rad.
"""

from __future__ import annotations

from typing import Any

from avubench.optics.forward import source_direction
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.optics.layout import Layout, layout
from avubench.optics.vignetting import returned_footprint

__all__ = ["geometric_footprint", "return_geometry", "vignetting_shift_px"]


def vignetting_shift_px(
    inst: Instrument, gimbal: GimbalAngles | None = None, n_grid: int = 201
) -> tuple[float, float]:
    """How far (px, column and row) the returned beam's geometry moves the defocused spot's centroid
    off its chief ray (:func:`avubench.optics.forward.predict_spot`), at ``gimbal`` (default
    ``inst``'s readings). Pupil axes X_PO, Y_PO, m; ``k = −δ/(f·p)`` px per metre.

    ``source.reticle_plane = "focal"``: the rays that come back re-enter the pupil about their
    mean point ``a``, and a ray through ``a`` meets the CCD, ``δ`` behind the focus, ``k·a`` from
    the chief ray; 0 without defocus, NaN when nothing comes back. The rays are weighted by the
    beam's cos⁴ profile where they leave the pupil, as the render carries it
    (:func:`avubench.optics.thinlens.beam_radiance`), so that even unclipped (vignetting off) a
    sheared return's brighter part moves the centroid a little; with vignetting, the clipping
    moves it more.

    ``"ccd_conjugate"``: the return is a sharp image, where every ray of the returned beam lands,
    clipped or not: ``k·h`` from the chief ray's spot, ``h`` the point where the chief ray
    (leaving the pupil's centre) re-enters the pupil (:meth:`avubench.optics.layout.Layout.chief_return`).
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
    _, ax, ay = geometric_footprint(inst.replace(gimbal=g), n_grid, clip=inst.effects.vignetting)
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
    inst: Instrument, n_grid: int = 1201, clip: bool = True
) -> tuple[float, float, float]:
    """:func:`avubench.optics.vignetting.returned_footprint` at ``inst``'s readings: the returned share
    (0–1) and the mean point (m, pupil axes X_PO, Y_PO) where it re-enters the pupil, clipped by the
    mirror's aperture and the pupil (vignetting as if on) or, without ``clip``, not at all."""
    cam = inst.camera
    return returned_footprint(
        *return_geometry(inst, layout(inst)), cam.focal_length_m, inst.reticle_m, n_grid=n_grid, clip=clip
    )
