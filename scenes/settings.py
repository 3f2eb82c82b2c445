"""How a frame is rendered: the ``[render]`` settings as a typed object (no Mitsuba imported here)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["RenderSettings"]


@dataclass(frozen=True)
class RenderSettings:
    """Samples, sampler, region and seed of a render.

    Its defaults, units and ranges are declared once, in the bench's ``[render]`` section
    (``avubench.bench.sections.Render``, whose ``settings()`` builds this object); this class
    holds no second copy of them.

    spp
        samples per CCD pixel asked for (``orthogonal`` rounds up to a prime²).
    sampler
        Mitsuba's sampler plugin name.
    full
        trace every pixel (``True``) or only the region about the predicted spots.
    roi_margin_px
        margin of that region beyond the spots' geometric extent, pixels.
    seed
        the frame's sampler seed.
    max_bounces
        longest light path, in surface interactions.
    spectral
        use a spectral variant, monochromatic at the source's wavelength.
    trace
        ``"footprint"``: trace only what the spots can light and the bounces the scene needs,
        diffraction per sample; ``"roi"``: the region-of-interest path (every ROI pixel, ``max_bounces``,
        the fine image convolved with a truncated Airy kernel).
    diffraction_draws
        fewest draws of the Airy pattern in a frame on the footprint path (a sharp spot's second
        moments scatter as ``1/√draws``; its centroid does not move: the draws are symmetrised).
    clipped_pupil_min_px
        where vignetting clips the return, the draws come from the lit pupil's own far field
        (:mod:`avubench.scenes.farfield`) when the share of the pupil lost times the diffraction
        unit ``λ z_i / (D p)`` exceeds this, px (0: wherever anything is lost); else from the
        full pupil's Airy pattern.
    """

    spp: int
    sampler: str
    full: bool
    roi_margin_px: int
    seed: int
    max_bounces: int
    spectral: bool
    trace: str
    diffraction_draws: int
    clipped_pupil_min_px: float
