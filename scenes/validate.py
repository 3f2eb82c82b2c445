"""Renders against their analytic references: the checks behind the render's tests and figures.

``tests/scenes`` asserts on these; ``benchmarks/render_validation.py`` prints them.

- :func:`position_error`: the distance between the render's centre of mass and that of the
  analytic spot's pixel-integrated image (:func:`optics.spot_image.spot_image`), in the same
  window, so both carry the same S-curve bias and the difference is the render's own error.
- :func:`geometric_fraction` (:mod:`avubench.scenes.lit`): the share of the beam's power that the
  mirror and the pupil let back, to hold a render's flux against.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.instrument import Instrument
from avubench.optics.spot_image import spot_image
from avubench.optics.units import ARCSEC, UM
from avubench.scenes.layout import layout
from avubench.scenes.lit import geometric_fraction  # the beam's overlap, which renders are held to
from avubench.scenes.render import RenderedFrame, render_frame
from avubench.scenes.settings import RenderSettings
from avubench.scenes.source import CollimatedSource

__all__ = ["POSITION_GRID", "centroid", "geometric_fraction", "position_error", "position_grid"]


#: The position check's grid: gimbal offsets (φ, ψ) in arcsec, and CCD defocus in µm.
POSITION_GRID = {
    "offsets_arcsec": (-1600.0, -800.0, 0.0, 800.0, 1600.0),
    "defocus_um": (-30.0, 0.0, 30.0),
}


def centroid(img: NDArray[Any], x0: int = 0, y0: int = 0) -> tuple[float, float, float]:
    """Centre of mass ``(x_px, y_px)`` of ``img`` whose ``[0, 0]`` is pixel ``(x0, y0)``, and its sum."""
    img = np.asarray(img, dtype=np.float64)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    total = float(img.sum())
    return float((img * cols).sum() / total + x0), float((img * rows).sum() / total + y0), total


def position_error(inst: Instrument, settings: RenderSettings, n_sub: int = 6) -> tuple[float, RenderedFrame]:
    """``(error_px, frame)``: the render's centroid against the analytic spot image's, same window.

    The instrument should have vignetting off (the analytic image has no clipping) and a
    first-surface mirror without figure error. ``n_sub``: quadrature points per pixel side of
    the reference (6 for a Gaussian reticle, 32 for a sharp pinhole).
    """
    frame = render_frame(inst, settings)
    roi = frame.roi
    lay, src = layout(inst), CollimatedSource.of(inst)
    ref = spot_image(
        inst.camera,
        lay.pupil_radius_m,
        lay.C_PO_O @ lay.passport_normal_O,
        lay.C_PO_O @ (lay.reflector.centre_O - lay.pupil_O),
        src.reticle,
        src.peak_radiance_W_m2_sr,
        (roi.x0, roi.y0, roi.width, roi.height),
        n_sub=n_sub,
    )
    got = centroid(frame.irradiance[roi.slices()], roi.x0, roi.y0)
    want = centroid(ref, roi.x0, roi.y0)
    return float(np.hypot(got[0] - want[0], got[1] - want[1])), frame


def position_grid(inst: Instrument, settings: RenderSettings) -> dict[str, Any]:
    """:func:`position_error` over :data:`POSITION_GRID`, with a Gaussian reticle and no vignetting.

    Each case is ``inst`` with its CCD defocused by the grid's δ and read at the design attitude
    plus the grid's (φ, ψ) offsets.
    """
    rows = []
    offs = POSITION_GRID["offsets_arcsec"]
    base = inst.replace(
        source=dataclasses.replace(
            inst.source, reticle=dataclasses.replace(inst.source.reticle, shape="gaussian")
        ),
        effects=dataclasses.replace(inst.effects, vignetting=False),
    )
    for defocus, (d_phi, d_psi) in itertools.product(
        POSITION_GRID["defocus_um"], itertools.product(offs, repeat=2)
    ):
        case = base.replace(
            camera=dataclasses.replace(base.camera, defocus_m=defocus * UM),
            gimbal=base.design_gimbal.offset(d_phi * ARCSEC, d_psi * ARCSEC, 0.0),
        )
        err, frame = position_error(case, settings)
        rows.append({"defocus_um": defocus, "spot_px": frame.spots["main"], "error_px": err})
    errors = np.array([r["error_px"] for r in rows])
    return {"cases": rows, "max_px": float(errors.max()), "rms_px": float(np.sqrt(np.mean(errors**2)))}
