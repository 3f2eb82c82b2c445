"""The mirror КЭ as Mitsuba shapes: a coated flat, or a wedged glass plate with a coated back.

The reflecting face is a Mitsuba ``disk`` (clear aperture of diameter ``mirror.diameter_mm``)
or ``rectangle`` (a square of that side), placed from :mod:`scenes.layout`; its normal looks
back at the ПО. Coatings are Mitsuba ``conductor`` BSDFs:

- first surface: the coating's ``n + ik`` at the source wavelength against air
  (:mod:`scenes.materials`), or, in a spectral variant, Mitsuba's own spectral table;
- second surface: the coating against the glass, ``(n + ik) / n_glass``, behind a
  ``dielectric`` front face whose Fresnel reflection is the ghost;
- ``effects.reflectance = false``: a perfect mirror (``material = "none"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from avubench.optics.instrument import Instrument
from avubench.scenes.layout import Layout, MirrorFace
from avubench.scenes.materials import conductor_ior

__all__ = ["REFLECTOR_ID", "mirror_shapes"]

#: Mitsuba id of the reflecting (coated) face.
REFLECTOR_ID = "ke_reflector"
#: Mitsuba id of the glass front face of a second-surface mirror.
FRONT_ID = "ke_front"


def _to_world(mi: Any, face: MirrorFace, half: float) -> Any:
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = face.x_O * half, face.y_O * half, face.normal_O, face.centre_O
    return mi.ScalarTransform4f(M.tolist())


def _coating(inst: Instrument, spectral: bool, outside_ior: float) -> dict[str, Any]:
    if not inst.effects.reflectance:
        return {"type": "conductor", "material": "none"}
    material = inst.mirror.material
    if spectral and outside_ior == 1.0:
        return {"type": "conductor", "material": material}
    n, k = conductor_ior(material, inst.source.wavelength_nm)
    return {"type": "conductor", "eta": n / outside_ior, "k": k / outside_ior}


def mirror_shapes(mi: Any, inst: Instrument, lay: Layout, spectral: bool = False) -> dict[str, Any]:
    """Scene-dict entries of the КЭ (Mitsuba module ``mi`` with its variant set)."""
    kind = "disk" if lay.mirror_shape == "disk" else "rectangle"
    second = lay.front is not None
    shapes = {
        REFLECTOR_ID: {
            "type": kind,
            "to_world": _to_world(mi, lay.reflector, lay.mirror_half_size_m),
            "bsdf": _coating(inst, spectral, lay.glass_ior if second else 1.0),
        }
    }
    if second:
        shapes[FRONT_ID] = {
            "type": kind,
            "to_world": _to_world(mi, lay.front, lay.mirror_half_size_m),
            "bsdf": {"type": "dielectric", "int_ior": lay.glass_ior, "ext_ior": 1.0},
        }
    return shapes
