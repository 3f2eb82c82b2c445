"""A real objective: lens prescriptions, their glasses, paraxial figures and real ray tracing.

- :mod:`.prescription`: the lens TOML format, :class:`Prescription`, shipped lenses;
- :mod:`.zemax`: the ``.zmx`` importer;
- :mod:`.glass`: Sellmeier indices from the shipped catalogue;
- :mod:`.paraxial`: EFL, BFL, f-number, pupils (y-nu trace);
- :mod:`.trace`, :mod:`.fresnel`: real rays through every surface, numpy or drjit alike;
- :mod:`.spot`: chief ray, spot diagram, distortion at a field point;
- :mod:`.wavefront`: OPD over the exit pupil against the reference sphere;
- :mod:`.drawing`: the lens's profile with a few rays (a matplotlib figure).
"""

from avubench.optics.lens.paraxial import ParaxialFigures, paraxial_figures
from avubench.optics.lens.prescription import Prescription, Surface, load_lens, parse_lens, shipped_lenses
from avubench.optics.lens.spot import Spot, spot
from avubench.optics.lens.trace import Rays, trace
from avubench.optics.lens.wavefront import Wavefront, wavefront
from avubench.optics.lens.zemax import read_zmx

__all__ = [
    "ParaxialFigures",
    "Prescription",
    "Rays",
    "Spot",
    "Surface",
    "Wavefront",
    "load_lens",
    "paraxial_figures",
    "parse_lens",
    "read_zmx",
    "shipped_lenses",
    "spot",
    "trace",
    "wavefront",
]
