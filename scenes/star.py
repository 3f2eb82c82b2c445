"""A star simulator (a collimator of the legacy stand) seen directly by the ПО.

The collimator presents a star at infinity: a uniformly lit disk of angular radius ``radius``
about the unit direction ``s_PO`` (actual ПО frame, pointing at the star), of irradiance
``E`` at the ПО's pupil, so radiance ``E / (π radius²)``. A reverse ray leaving the lens along
``d`` sees it when ``d`` lies within the disk. There is no mirror: the scene is empty, and the
ПО's frame stands in for the world (the platform sits on the stand's mounting seats).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.optics.instrument import Instrument
from avubench.optics.units import ARCSEC
from avubench.scenes.ccd import ROI
from avubench.scenes.layout import layout
from avubench.scenes.objective import lens_reach_px
from avubench.scenes.render import RenderedFrame, auto_roi, trace_image
from avubench.scenes.settings import RenderSettings
from avubench.scenes.variant import import_mitsuba

__all__ = ["StarSource", "render_star"]


@dataclass(frozen=True)
class StarSource:
    """A star of angular radius ``radius_rad`` towards unit ``s_PO``, irradiance W m⁻² at the pupil."""

    s_PO: tuple[float, float, float]
    radius_rad: float
    irradiance_W_m2: float

    def radiance(self, xp: Any, o_PO: Any, d_PO: Any) -> Any:
        """Radiance (W m⁻² sr⁻¹) seen by reverse rays leaving along unit ``d_PO``."""
        s = self.s_PO
        cos = d_PO.x * s[0] + d_PO.y * s[1] + d_PO.z * s[2]
        # |d × s| = sin of the angle: float32 resolves it where 1 − cos would round to 0.
        cx = d_PO.y * s[2] - d_PO.z * s[1]
        cy = d_PO.z * s[0] - d_PO.x * s[2]
        cz = d_PO.x * s[1] - d_PO.y * s[0]
        inside = (cx * cx + cy * cy + cz * cz <= math.sin(self.radius_rad) ** 2) & (cos > 0.0)
        L = self.irradiance_W_m2 / (math.pi * self.radius_rad**2)
        return xp.select(inside, L, 0.0)


def render_star(
    inst: Instrument,
    settings: RenderSettings,
    s_PO: np.ndarray,
    irradiance_W_m2: float,
    radius_arcsec: float,
    seed: int,
) -> RenderedFrame:
    """The CCD irradiance of one star towards unit ``s_PO`` (actual ПО frame)."""
    mi = import_mitsuba(None, spectral=settings.spectral)
    import drjit as dr

    s = np.asarray(s_PO, dtype=float) / np.linalg.norm(s_PO)
    lay = dataclasses.replace(layout(inst), C_PO_O=np.eye(3), figure=None)
    source = StarSource(tuple(float(v) for v in s), radius_arcsec * ARCSEC, irradiance_W_m2)
    cam = inst.camera
    spot = tuple(float(v) for v in cam.direction_to_pixel(s))
    radius_px = radius_arcsec * ARCSEC * cam.image_distance_m / cam.pixel_pitch_m
    if inst.objective is None:  # the thin lens: the defocused pupil's blur about the pinhole image
        blur_px = lay.pupil_radius_m * abs(cam.defocus_m) / cam.focal_length_m / cam.pixel_pitch_m
    else:  # the prescription: how far its traced light lands from that image (distortion, aberrations)
        blur_px = lens_reach_px(inst, {"main": spot})
    roi: ROI = auto_roi(cam, settings, {"main": spot}, radius_px + blur_px + 1.0)
    scene = mi.load_dict({"type": "scene"})
    frame, spp, roi = trace_image(mi, dr, inst, settings, scene, lay, source, roi, settings.spp, seed)
    return RenderedFrame(frame, roi, spp, seed, mi.variant(), 0.0, {"main": spot})
