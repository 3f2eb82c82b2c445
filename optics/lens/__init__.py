"""A real objective: lens prescriptions, their glasses, paraxial figures and real ray tracing.

- :mod:`.prescription`: the lens TOML format, :class:`Prescription`, shipped lenses;
- :mod:`.zemax`: the ``.zmx`` importer;
- :mod:`.glass`: Sellmeier indices from the shipped catalogue;
- :mod:`.paraxial`: EFL, BFL, f-number, pupils (y-nu trace);
- :mod:`.trace`, :mod:`.fresnel`: real rays through every surface, numpy or drjit alike;
- :mod:`.spot`: chief ray, spot diagram, distortion at a field point;
- :mod:`.wavefront`: OPD over the exit pupil against the reference sphere;
- :mod:`.pupil`: the pupil function of a field point, for its far field (the aberrated PSF);
- :mod:`.drawing`: the lens's profile with a few rays (a matplotlib figure).
"""

import importlib
from typing import Any

#: Where each public name lives: imported when first asked for (PEP 562), so that loading a bench
#: (which needs :mod:`.prescription` alone) does not import the tracer, the spots and the importer.
#: The functions ``trace``, ``spot`` and ``wavefront`` share their modules' names: take them from
#: their modules (``from avubench.optics.lens.trace import trace``).
_HOMES = {
    "ParaxialFigures": "paraxial", "paraxial_figures": "paraxial",
    "Prescription": "prescription", "Surface": "prescription", "load_lens": "prescription",
    "parse_lens": "prescription", "shipped_lenses": "prescription",
    "Spot": "spot", "Rays": "trace", "Wavefront": "wavefront", "read_zmx": "zemax",
    "PupilFunction": "pupil", "pupil_function": "pupil",
}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ParaxialFigures",
    "Prescription",
    "PupilFunction",
    "Rays",
    "Spot",
    "Surface",
    "Wavefront",
    "load_lens",
    "paraxial_figures",
    "parse_lens",
    "pupil_function",
    "read_zmx",
    "shipped_lenses",
]
