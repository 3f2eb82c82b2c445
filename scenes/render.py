"""Render one frame: the CCD irradiance of the returned source image, with Mitsuba 3.

:func:`render_frame` builds the scene of a bench state in frame O (:mod:`scenes.layout`,
:mod:`scenes.mirror`), traces ``spp`` reverse rays per pixel from the CCD through the thin
lens (:mod:`scenes.ccd`) to the source at infinity (:mod:`scenes.source`,
:mod:`scenes.tracer`), and bins them per pixel: a box filter, each pixel the mean irradiance
over its own area, in W m⁻². Pixel positions follow METHOD.md §7. Where the instrument names a
prescription (``inst.objective``), both passes go through every surface of it instead
(:mod:`scenes.objective`: :class:`~avubench.scenes.objective.LensCCD` and
:class:`~avubench.scenes.objective.LensReticle`), and the ROI is widened by its blur; with
diffraction on (:func:`double_pass_drawn`), the thin lens of its EFL and pupil traces the scene
and each sample is drawn from the double pass's aberrated far field (:mod:`scenes.double_pass`).

By default only a region of interest around the analytic spot (and the ghost, when there is
one) is traced; outside it the returned beam cannot land, and the frame holds zeros. With
``full`` every pixel is traced. The sampler is one of Mitsuba's (``render.sampler``), told
how many samples of each pixel a wavefront holds, and seeded per frame. The default,
``orthogonal``, stratifies every pair of the four dimensions a sample spends (position in
the pixel, point on the lens): with the CCD defocused, whether a ray sees the source depends
on both.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.camera import Camera
from avubench.optics.forward import predict_spot, source_direction
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.optics.spectrum import Spectrum
from avubench.scenes.ccd import ROI, ThinLensCCD
from avubench.scenes.detector import intra_pixel_response
from avubench.scenes.diffraction import (
    airy_deviations,
    airy_kernel,
    airy_radius_px,
    airy_scale_px,
    bin_pixels,
    diffract,
)
from avubench.scenes.double_pass import double_pass_draws, thin_lens_stand_in
from avubench.scenes.farfield import FarField, far_field, lost_share
from avubench.scenes.layout import Layout, layout
from avubench.scenes.lit import lit_pupil, vignetting_shift_px
from avubench.scenes.materials import conductor_ior, normal_reflectance
from avubench.scenes.memory import check_memory
from avubench.scenes.mirror import mirror_shapes
from avubench.scenes.objective import LensCCD, LensReticle, lens_blur_px, objective_of
from avubench.scenes.settings import RenderSettings
from avubench.scenes.source import CollimatedSource, HousingGlow
from avubench.scenes.tracer import trace
from avubench.scenes.variant import import_mitsuba

__all__ = [
    "IRRADIANCE_UNIT",
    "RenderedFrame",
    "auto_roi",
    "light_centre_px",
    "path_wavelengths",
    "predicted_spots",
    "render_frame",
    "render_memory_bytes",
    "reticle_source",
    "trace_image",
]

#: Physical unit of the rendered image.
IRRADIANCE_UNIT = "W/m^2"
#: Traced samples: ``(x_px, y_px, L · weight, wavelength_nm)`` arrays (the wavelengths empty where the
#: trace drew none: one line, or a thin lens, whose lit samples draw theirs afterwards).
Samples = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
#: The stream of a frame's seed the paths' wavelengths are drawn from (:func:`path_wavelengths`).
_SPECTRUM_STREAM = 0x5EC7
#: Samples per drjit launch, to bound memory on full frames.
_BATCH_SAMPLES = 1 << 22

# The memory a render takes (render_memory_bytes), measured with /usr/bin/time -v on
# `avubench render` (docs/RENDER.md) and rounded up: the process with Mitsuba and LLVM loaded; per
# CCD pixel, the frame, its deposit, the detector models and the files (64 B measured); per lit
# sample kept, its position and value and its diffraction draws; one drjit wavefront of
# _BATCH_SAMPLES and its numpy copies; per fine pixel of the region-of-interest path, its image and FFT.
_PROCESS_BYTES = 300 << 20
_FRAME_BYTES_PER_PX = 80
_LIT_SAMPLE_BYTES = 100
_WAVEFRONT_BYTES = 48 * _BATCH_SAMPLES
_ROI_FINE_PX_BYTES = 48


@dataclass(frozen=True)
class RenderedFrame:
    """A rendered frame.

    irradiance
        ``(height, width)`` float32 CCD irradiance, W m⁻², ``img[row, col]``.
    roi
        the pixels that were traced (the whole frame with ``full``).
    timings
        seconds spent building the scene (``scene_s``) and tracing and binning (``trace_s``).
    spots
        analytic spot positions ``(x_px, y_px)`` by name: ``"main"``, and ``"ghost"``,
        ``"ghost2"`` for a second-surface mirror.
    diffraction_pupil
        whose far field the diffraction drew from: ``"full"`` (the full pupil's Airy pattern, also
        the region-of-interest path's kernel), ``"lit"`` (the clipped pupil's own, :mod:`scenes.farfield`),
        ``"double_pass"`` (a prescription's aberrated double pass, :func:`double_pass_drawn`),
        ``"none"`` (diffraction off).
    lit_pupil_lost_share
        the share of the pupil's area that vignetting clips off the main return, to about 10⁻³
        (:func:`clipped_far_field`); 0 where that is not asked: without vignetting or
        diffraction, or on the region-of-interest path.
    truth
        the frame's truth record (JSON-ready, :func:`avubench.bench.truth.truth_record`) where the
        bench layer rendered it (:func:`avubench.render`); empty from :func:`render_frame`.
    """

    irradiance: np.ndarray
    roi: ROI
    spp: int
    seed: int
    variant: str
    seconds: float
    spots: dict[str, tuple[float, float]] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    diffraction_pupil: str = "none"
    lit_pupil_lost_share: float = 0.0
    truth: dict[str, Any] = field(default_factory=dict)

    def metadata(self) -> dict[str, Any]:
        """How the frame was rendered, as JSON-ready fields (no timing: files stay byte-identical)."""
        return {
            "irradiance_unit": IRRADIANCE_UNIT,
            "roi_x0_px": self.roi.x0,
            "roi_y0_px": self.roi.y0,
            "roi_width_px": self.roi.width,
            "roi_height_px": self.roi.height,
            "spp": self.spp,
            "seed": self.seed,
            "mitsuba_variant": self.variant,
            "diffraction_pupil": self.diffraction_pupil,
            "lit_pupil_lost_share": self.lit_pupil_lost_share,
            **{f"{k}_spot_x_px": v[0] for k, v in self.spots.items()},
            **{f"{k}_spot_y_px": v[1] for k, v in self.spots.items()},
        }


def light_centre_px(irradiance: NDArray[np.floating]) -> tuple[float, float]:
    """The centre of the frame's light, ``(x_px, y_px)`` (column, row; METHOD.md §7): the centroid of
    the irradiance ``img[row, col]`` over the whole frame, summed in float64 (every return, and any
    stray light, counts); NaN where the frame is dark. What an unbiased centroid of the noise-free
    frame finds, beside the chief ray's spot (:func:`predicted_spots`)."""
    img = np.asarray(irradiance, dtype=np.float64)
    total = float(img.sum())
    if not total > 0.0:
        return math.nan, math.nan
    h, w = img.shape
    x = float(img.sum(axis=0) @ np.arange(w, dtype=np.float64)) / total
    y = float(img.sum(axis=1) @ np.arange(h, dtype=np.float64)) / total
    return x, y


def predicted_spots(inst: Instrument, lay: Layout, gimbal: GimbalAngles) -> dict[str, tuple[float, float]]:
    """Analytic spot positions (column, row) of every return (:meth:`Layout.return_normals_O`)."""
    geom, cam, ret = inst.geometry, inst.camera, inst.reticle_m
    spots = {"main": predict_spot(geom, gimbal, cam, ret).spot_px}
    if lay.front is not None:
        s_O = lay.C_PO_O.T @ source_direction(cam, ret)
        for name, n_O in lay.return_normals_O(s_O).items():
            if name != "main":
                spots[name] = predict_spot(geom, gimbal, cam, ret, normal_O=n_O).spot_px
    return spots


def spot_radius_px(
    inst: Instrument,
    lay: Layout,
    source: CollimatedSource,
    spots: dict[str, tuple[float, float]] | None = None,
) -> float:
    """Radius (px) of a circle about each analytic spot that holds all of its light.

    The reticle's image (scaled by ``(f + δ)/f``), plus the defocus blur ``R·|δ|/f``, plus the
    figure error's blur over the beam. Without ``spots`` (the ROI's bound) plus one pixel for
    the image's projective distortion. With them (the footprint's, tight), stretched by
    ``1/cos³θ`` of the farthest spot's field angle θ instead, plus a quarter pixel: the CCD is
    parallel to the pupil, so the blur is the pupil's image, unstretched, and the reticle's
    image stretches by ``1/cos²θ`` radially, ``1/cosθ`` across.
    """
    cam = inst.camera
    f, zi, p = cam.focal_length_m, cam.image_distance_m, cam.pixel_pitch_m
    r = source.reticle.half_extent_m * zi / f + lay.pupil_radius_m * abs(cam.defocus_m) / f
    if lay.figure is not None:
        fig = lay.figure
        slope = 2.0 * (abs(fig.power_m) + abs(fig.astig_m)) * lay.pupil_radius_m / fig.radius_m**2
        r += 2.0 * slope * zi
    if spots is None:
        return r / p + 1.0
    cx, cy = cam.c_px
    tan = max(math.hypot(x - cx, y - cy) for x, y in spots.values()) * p / zi
    return r / p * (1.0 + tan * tan) ** 1.5 + 0.25


def auto_roi(
    camera: Camera, settings: RenderSettings, spots: dict[str, tuple[float, float]], radius_px: float
) -> ROI:
    """The pixel block that holds every spot's light plus ``settings.roi_margin_px``, within the frame."""
    c = camera
    reach = radius_px + settings.roi_margin_px
    xs = [v[0] for v in spots.values()]
    ys = [v[1] for v in spots.values()]
    x0 = max(0, math.floor(min(xs) - reach))
    y0 = max(0, math.floor(min(ys) - reach))
    x1 = min(c.width_px - 1, math.ceil(max(xs) + reach))
    y1 = min(c.height_px - 1, math.ceil(max(ys) + reach))
    if x1 < x0 or y1 < y0:
        raise ValueError(
            f"the spot at ({xs[0]:.1f}, {ys[0]:.1f}) px is off the {c.width_px}×{c.height_px} CCD; "
            'render the full frame (render.roi = "full") to see an empty one'
        )
    return ROI(x0, y0, x1 - x0 + 1, y1 - y0 + 1)


def housing_glow(inst: Instrument, lay: Layout) -> HousingGlow:
    """The housing face lit by the returned beam (:class:`scenes.source.HousingGlow`), ПО frame."""
    C = lay.C_PO_O
    face = lay.reflector
    n = C @ face.normal_O
    s = source_direction(inst.camera, inst.reticle_m)
    v = s - 2.0 * np.dot(s, n) * n
    R = lay.pupil_radius_m
    coating = 1.0
    if inst.effects.reflectance:
        coating = normal_reflectance(*conductor_ior(inst.mirror.material, inst.source.wavelength_nm))

    def vec(a: np.ndarray) -> tuple[float, float, float]:
        return (float(a[0]), float(a[1]), float(a[2]))

    return HousingGlow(
        outer_radius_m=inst.housing.diameter_m / 2.0,
        pupil_radius_m=R,
        reflectance=inst.housing.reflectance,
        beam_irradiance_W_m2=inst.source.power_W / (math.pi * R * R) * coating,
        s_PO=vec(s),
        v_PO=vec(v),
        mirror_centre_PO=vec(C @ (face.centre_O - lay.pupil_O)),
        mirror_normal_PO=vec(n),
        mirror_x_PO=vec(C @ face.x_O),
        mirror_y_PO=vec(C @ face.y_O),
        mirror_half_size_m=lay.mirror_half_size_m,
        mirror_disk=lay.mirror_shape == "disk",
    )


def _next_prime(n: int) -> int:
    def prime(k: int) -> bool:
        return k >= 2 and all(k % d for d in range(2, math.isqrt(k) + 1))

    while not prime(n):
        n += 1
    return n


def sampler_spp(sampler: str, spp: int) -> int:
    """The sample count a sampler will use for a request of ``spp``.

    ``orthogonal`` (Mitsuba's orthogonal-array sampler, stratified in every pair of
    dimensions) needs the square of a prime: the next one up is taken.
    """
    if sampler == "orthogonal":
        return _next_prime(math.isqrt(spp - 1) + 1) ** 2
    return spp


def _sub_seed(seed: int, part: int) -> int:
    """A 32-bit sampler seed for one part (a wavefront, a pixel) of the frame of seed ``seed``."""
    return int(np.random.SeedSequence([seed, part]).generate_state(1)[0])


@dataclass(frozen=True)
class RasterCorners:
    """The lower corners (fine px) of every fine pixel of ``roi`` split ``k × k``, rows first, made
    a batch at a time (:meth:`take`) rather than held: a full frame's fine pixels would take
    16 bytes each (268 MB on the default 1024² CCD at k = 4). The same corners, in the same
    order, as :func:`footprint_corners` gives without spots."""

    roi: ROI
    k: int

    def __len__(self) -> int:
        return self.roi.size * self.k * self.k

    def take(self, first: int, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Corners ``first … first + n − 1``: ``(col − ½, row − ½)``."""
        i = np.arange(first, first + n, dtype=np.int64)
        w = self.roi.width * self.k
        return (i % w + self.roi.x0 * self.k) - 0.5, (i // w + self.roi.y0 * self.k) - 0.5


#: Corners to trace: arrays ``(cx, cy)`` or a :class:`RasterCorners`.
Corners = tuple[np.ndarray, np.ndarray] | RasterCorners


def _count(corners: Corners) -> int:
    return len(corners) if isinstance(corners, RasterCorners) else len(corners[0])


def _take(corners: Corners, first: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(corners, RasterCorners):
        return corners.take(first, n)
    return corners[0][first : first + n], corners[1][first : first + n]


def path_wavelengths(spectrum: Spectrum, seed: int, part: int, n: int) -> np.ndarray:
    """``n`` wavelengths (nm) drawn from ``spectrum`` (its inverse CDF) for the paths of one part (a
    wavefront, or the lit samples: ``part`` −1) of the frame of seed ``seed``: the same seed, the
    same wavelengths."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, _SPECTRUM_STREAM, part + 1]))
    return spectrum.sample(rng.random(n))


def _reduce(
    x: np.ndarray, y: np.ndarray, L: np.ndarray, spp: int, per_pixel: bool, wl: np.ndarray | None = None
) -> Samples:
    """One batch's samples as they are kept: the lit ones (``L ≠ 0``) with their wavelengths ``wl``
    (nm, where drawn), or with ``per_pixel`` each pixel's sum over its ``spp`` samples (``x``, ``y``
    then empty). Kept a batch at a time, a full frame holds its lit samples only, not all of them
    (24 bytes each)."""
    none = np.zeros(0)
    if per_pixel:
        return none, none, L.reshape(-1, spp).sum(axis=1), none
    lit = L != 0.0
    return x[lit], y[lit], L[lit], none if wl is None else wl[lit]


def _at_wavelengths(ccd: Any, source: Any, wl: Any) -> tuple[Any, Any]:
    """The prescription's CCD and reticle tracing their rays at ``wl`` (nm, one per ray;
    :attr:`~avubench.optics.lens.objective.Objective.trace_nm`)."""
    return tuple(  # type: ignore[return-value]
        dataclasses.replace(part, objective=dataclasses.replace(part.objective, trace_nm=wl))
        for part in (ccd, source)
    )


def _trace_wavefronts(
    mi: Any,
    dr: Any,
    scene: Any,
    lay: Layout,
    source: Any,
    ccd: ThinLensCCD | LensCCD,
    sampler: Any,
    corners: Corners,
    spp: int,
    seed: int,
    bounces: int,
    wl: float | None,
    per_pixel: bool,
    spectrum: Spectrum | None = None,
) -> Samples:
    """``(x_px, y_px, L · weight, wavelength_nm)`` of the lit samples among ``spp`` samples of each
    pixel of ``corners`` (:data:`Corners`, lower corners ``(col − ½, row − ½)``), traced in drjit
    wavefronts of ≤ 2²² samples, in order (:func:`_reduce`; with ``per_pixel``, each pixel's sum
    instead). ``spectrum`` (a prescription's only): each sample traced at its own wavelength, drawn
    per wavefront (:func:`path_wavelengths`)."""
    total = _count(corners)
    if total == 0:  # no pixel of the frame can be lit
        return np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0)
    parts = []
    per_batch = max(1, _BATCH_SAMPLES // spp)
    for batch, first in enumerate(range(0, total, per_batch)):
        n_pix = min(per_batch, total - first)
        sampler.set_samples_per_wavefront(spp)
        sampler.seed(_sub_seed(seed, batch), n_pix * spp)
        nm = None if spectrum is None else path_wavelengths(spectrum, seed, batch, n_pix * spp)
        ccd_b, source_b = (ccd, source) if nm is None else _at_wavelengths(ccd, source, mi.Float(nm))
        x, y, o, d, weight = ccd_b.rays_at(mi, dr, sampler, *_take(corners, first, n_pix), spp)
        L = trace(mi, dr, scene, lay, source_b, o, d, sampler, bounces, wl) * weight
        dr.eval(x, y, L)  # one kernel for the three (read one by one, each would be its own)
        parts.append(_reduce(*(np.asarray(a, dtype=np.float64) for a in (x, y, L)), spp, per_pixel, nm))
        del x, y, o, d, weight, L
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))


def _trace_scalar(
    mi: Any,
    dr: Any,
    scene: Any,
    lay: Layout,
    source: Any,
    ccd: ThinLensCCD | LensCCD,
    sampler: Any,
    corners: Corners,
    spp: int,
    seed: int,
    bounces: int,
    wl: float | None,
    per_pixel: bool,
    spectrum: Spectrum | None = None,
) -> Samples:
    """The same samples, one at a time: the ``scalar_*`` fallback (slow, but the same physics; with
    ``spectrum``, each pixel's samples' wavelengths drawn as its part)."""
    out = np.zeros((3, _count(corners) * spp))
    nm = np.zeros(0) if spectrum is None else np.zeros(_count(corners) * spp)
    # Python floats: numpy scalars would make numpy booleans, which drjit's scalar select refuses.
    for i, (x0, y0) in enumerate(zip(*(c.tolist() for c in _take(corners, 0, _count(corners))), strict=True)):
        sampler.seed(_sub_seed(seed, i))
        pixel_nm = None if spectrum is None else path_wavelengths(spectrum, seed, i, spp)
        for j in range(spp):
            pos = sampler.next_2d()
            x, y = x0 + pos.x, y0 + pos.y
            ccd_s, source_s = (ccd, source)
            if pixel_nm is not None:
                ccd_s, source_s = _at_wavelengths(ccd, source, float(pixel_nm[j]))
                nm[i * spp + j] = pixel_nm[j]
            o, d, weight = ccd_s.ray_through(mi, dr, x, y, sampler.next_2d())
            L = float(trace(mi, dr, scene, lay, source_s, o, d, sampler, bounces, wl)) * float(weight)
            out[:, i * spp + j] = (x, y, L)
            sampler.advance()
    return _reduce(out[0], out[1], out[2], spp, per_pixel, None if spectrum is None else nm)


def footprint_corners(
    roi: ROI, spots: dict[str, tuple[float, float]] | None, radius_px: float | None, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Lower corners (fine px) of the fine pixels of ``roi`` (split ``k × k``) that the
    geometric spots can light: those whose centre lies within ``radius_px`` (CCD px) plus a
    fine pixel's half-diagonal of a spot; all of ``roi`` when ``spots`` is None."""
    cols, rows = np.meshgrid(
        np.arange(roi.x0 * k, (roi.x0 + roi.width) * k), np.arange(roi.y0 * k, (roi.y0 + roi.height) * k)
    )
    cols, rows = cols.ravel(), rows.ravel()
    if spots is not None and radius_px is not None:
        reach = radius_px * k + math.sqrt(0.5)
        keep = np.zeros(cols.shape, dtype=bool)
        for x, y in spots.values():
            fx, fy = k * x + (k - 1) / 2.0, k * y + (k - 1) / 2.0
            keep |= (cols - fx) ** 2 + (rows - fy) ** 2 <= reach * reach
        cols, rows = cols[keep], rows[keep]
    return cols - 0.5, rows - 0.5


def _deposit(shape: tuple[int, int], x: np.ndarray, y: np.ndarray, value: np.ndarray) -> np.ndarray:
    """Sum of ``value`` over the pixels (``img[row, col]``) that the positions ``(x, y)`` px fall in.

    Pixel ``col`` spans ``col − ½ ≤ x < col + ½``; positions off the frame are clipped into a
    one-pixel border, which is dropped (no masks: one pass less over the samples).
    """
    h, w = shape
    ix = x + 1.5
    iy = y + 1.5
    np.clip(ix, 0.0, w + 1.0, out=ix)
    np.clip(iy, 0.0, h + 1.0, out=iy)
    np.floor(ix, out=ix)
    np.floor(iy, out=iy)
    iy *= w + 2
    iy += ix  # an exact integer in float64: one conversion
    flat = iy.astype(np.int64)
    border = np.bincount(flat, weights=value, minlength=(h + 2) * (w + 2)).reshape(h + 2, w + 2)
    return border[1:-1, 1:-1]


def grow_roi(roi: ROI, camera: Camera, px: float) -> ROI:
    """``roi`` grown by ``px`` pixels on every side, within the frame."""
    g = math.ceil(px)
    x0, y0 = max(0, roi.x0 - g), max(0, roi.y0 - g)
    x1 = min(camera.width_px, roi.x0 + roi.width + g)
    y1 = min(camera.height_px, roi.y0 + roi.height + g)
    return ROI(x0, y0, x1 - x0, y1 - y0)


#: Share of the Airy pattern's flux that the reported ROI holds (the rest is still deposited).
DIFFRACTION_ROI_FRACTION = 0.999


def trace_image(
    mi: Any,
    dr: Any,
    inst: Instrument,
    settings: RenderSettings,
    scene: Any,
    lay: Layout,
    source: Any,
    roi: ROI,
    spp: int,
    seed: int,
    spots: dict[str, tuple[float, float]] | None = None,
    radius_px: float | None = None,
    pupil: FarField | None = None,
    offset_px: tuple[float, float] = (0.0, 0.0),
) -> tuple[np.ndarray, int, ROI]:
    """The CCD irradiance (W m⁻², full frame) of ``scene`` lit by ``source``.

    Traces ``spp`` samples per CCD pixel of ``roi``, on pixels split k × k
    (``inst.sensor.supersample``) when diffraction is on. ``settings.trace``:

    - ``"footprint"`` (default): only the fine pixels within ``radius_px`` of a spot of
      ``spots`` (every pixel of ``roi`` without them), and only the bounces the scene needs (one
      for a first-surface mirror); each sample lands where it was traced, or, with diffraction,
      moved by a draw from the Airy pattern (:func:`scenes.diffraction.airy_deviations`, taken
      four times, turned by quarter turns, so that the draws move no centroid; a sample takes
      several draws where few samples are lit, ``settings.diffraction_draws`` in all at least);
      or, given ``pupil`` (the clipped pupil's far field, :func:`clipped_far_field`), by a draw
      from that, taken twice, ``±(dx, dy)`` (the pattern is point-symmetric), or once where the
      pattern is not (an aberrated pupil's, :func:`scenes.farfield.pupil_far_field`); every
      sample first moved by ``offset_px`` (px; the double pass's, :func:`render_frame`).
    - ``"roi"``: the region-of-interest path, every fine pixel of ``roi``, ``settings.max_bounces``, the
      fine image convolved with the Airy kernel and binned back.

    Returns the frame, the samples per CCD pixel actually taken, and the ROI that holds the
    light (grown by the radius holding :data:`DIFFRACTION_ROI_FRACTION` of the Airy flux).
    """
    r = settings
    diffraction = inst.sensor.on("diffraction")
    k = inst.sensor.supersample if diffraction else 1
    whole_roi = r.trace == "roi"
    cam = inst.camera
    if k > 1:  # k × k finer pixels over the same area: fine pixel j = k·i … k·i + k − 1
        cam = cam.split_pixels(k)
    sampler = mi.load_dict(
        {"type": r.sampler, "sample_count": sampler_spp(r.sampler, max(1, spp // (k * k)))}
    )
    n = sampler.sample_count()
    if inst.objective is None:
        ccd: ThinLensCCD | LensCCD = ThinLensCCD(cam, lay.pupil_radius_m)
    else:
        ccd = LensCCD.of(cam, objective_of(inst))
    traced = None if whole_roi else spots
    corners = RasterCorners(roi, k) if traced is None else footprint_corners(roi, traced, radius_px, k)
    bounces = r.max_bounces if whole_roi or lay.front is not None else min(r.max_bounces, 1)
    spectrum = inst.source.spectrum
    args = (
        mi,
        dr,
        scene,
        lay,
        source,
        ccd,
        sampler,
        corners,
        n,
        seed,
        bounces,
        inst.source.wavelength_nm,
        whole_roi,
        None if spectrum is None or inst.objective is None else spectrum,
    )
    x, y, value, nm = _trace_wavefronts(*args) if dr.is_jit_v(mi.Float) else _trace_scalar(*args)
    shape = (inst.camera.height_px, inst.camera.width_px)
    D, zi = 2 * lay.pupil_radius_m, inst.camera.image_distance_m
    scale = airy_scale_px(inst.camera.pixel_pitch_m, inst.source.wavelength_m, D, zi)
    if whole_roi:
        fine = ROI(roi.x0 * k, roi.y0 * k, roi.width * k, roi.height * k)
        # Samples are pixel-major, n to a pixel: summing them in numpy, in a fixed order,
        # keeps frames bit-identical (threaded atomic adds would not).
        image = (value / n).reshape(fine.height, fine.width)
        if k > 1:
            kernel = _airy_kernel_over(spectrum, cam.pixel_pitch_m, inst.source.wavelength_m, D, zi)
            image = bin_pixels(diffract(image, kernel), k)
        frame = np.zeros(shape, dtype=np.float32)
        frame[roi.slices()] = image
        return frame, n * k * k, roi
    value = value / (n * k * k)  # the lit samples only (_reduce)
    if k > 1:  # fine pixel positions → CCD pixel positions
        x, y = (x - (k - 1) / 2.0) / k, (y - (k - 1) / 2.0) / k
    if offset_px != (0.0, 0.0):
        x, y = x + offset_px[0], y + offset_px[1]
    if diffraction:
        # A sharp point source lights few samples: each takes m draws, so that the pattern
        # is drawn at least settings.diffraction_draws times (each draw used `copies` times).
        copies = 4 if pupil is None else (2 if pupil.point_symmetric else 1)
        m = max(1, -(-settings.diffraction_draws // (copies * max(1, len(value)))))
        rng = np.random.default_rng(np.random.SeedSequence([seed, 0xD1FF]))
        if pupil is None:
            draws = airy_deviations(rng, m * len(value), scale)
            reach = airy_radius_px(DIFFRACTION_ROI_FRACTION, scale)
        else:
            draws = pupil.deviations(rng, m * len(value))
            reach = pupil.radius_px(DIFFRACTION_ROI_FRACTION) + math.hypot(*offset_px)
        dx, dy = (d.reshape(m, len(value)) for d in draws)
        if spectrum is not None:
            # Each lit sample's far field at its own wavelength: the pattern scaled by λ/λ₀.
            if len(nm) != len(value):  # the thin lens traced at one wavelength: draw them now
                nm = path_wavelengths(spectrum, seed, -1, len(value))
            ratio = nm / inst.source.wavelength_nm
            dx, dy = dx * ratio, dy * ratio
            reach *= spectrum.range_nm[1] / inst.source.wavelength_nm
        # Copy t of draw j of sample i at [t, j, i]: (dx, dy) turned by t quarter turns (the
        # Airy pattern), or by t half turns (a clipped pupil's point-symmetric one); an aberrated
        # pupil's pattern (not symmetric: coma moves its light) is drawn once, as it comes.
        if pupil is None:
            turns = ((dx, dy), (-dy, dx), (-dx, -dy), (dy, -dx))
        else:
            turns = ((dx, dy), (-dx, -dy)) if pupil.point_symmetric else ((dx, dy),)
        turned = np.empty((2, copies, m, len(value)))
        for t, (ex, ey) in enumerate(turns):
            np.add(x, ex, out=turned[0, t])
            np.add(y, ey, out=turned[1, t])
        x, y = turned[0].ravel(), turned[1].ravel()
        value = np.broadcast_to(value / (copies * m), (copies, m, len(value))).ravel()
        roi = grow_roi(roi, inst.camera, reach)
    if inst.sensor.on("intra_pixel"):
        value = value * intra_pixel_response(x, y, inst.sensor.intra_pixel_edge_loss)
    return _deposit(shape, x, y, value).astype(np.float32), n * k * k, roi


def _airy_kernel_over(
    spectrum: Spectrum | None, fine_pitch_m: float, wavelength_m: float, pupil_m: float, image_m: float
) -> np.ndarray:
    """The Airy kernel (:func:`~avubench.scenes.diffraction.airy_kernel`, sum 1) at ``wavelength_m``
    (m), or with ``spectrum`` its power-weighted mean over :data:`_KERNEL_BANDS` of its bands (each
    at its own wavelength, centred on the largest); pitch, pupil and image distance in metres."""
    if spectrum is None:
        return airy_kernel(fine_pitch_m, wavelength_m, pupil_m, image_m)
    nm, w = spectrum.bands(_KERNEL_BANDS)
    kernels = [airy_kernel(fine_pitch_m, v * 1e-9, pupil_m, image_m) for v in nm]
    half = max(len(kk) for kk in kernels) // 2
    out = np.zeros((2 * half + 1, 2 * half + 1))
    for kk, g in zip(kernels, w, strict=True):
        h = len(kk) // 2
        out[half - h : half + h + 1, half - h : half + h + 1] += g * kk
    return out / out.sum()


#: Bands of the spectrum whose Airy kernels the region-of-interest path averages.
_KERNEL_BANDS = 8


#: Cells across the pupil of the grid whose far field is drawn, each 2 × 2 points
#: (:func:`scenes.lit.lit_pupil`): the full circle's encircled energy to 3·10⁻⁴.
_PUPIL_GRID = 128
#: That grid's resolution of the clipped share: below it, nothing counts as clipped.
_LOST_FLOOR = 1e-3


def clipped_far_field(
    inst: Instrument, settings: RenderSettings, lay: Layout
) -> tuple[FarField | None, float]:
    """``(far field, lost share)``: the share of the pupil that vignetting clips off the main
    return at the readings of ``lay``, and the lit pupil's far field
    (:func:`scenes.farfield.far_field`, the returned beam's profile across it included) where
    diffraction should draw from it rather than from the full pupil's Airy pattern, else None.

    Only with diffraction and vignetting on, on the footprint path. The far field is drawn where
    the share lost (above 10⁻³, the grid's resolution) times the diffraction unit
    ``λ z_i / (D p)`` (px) exceeds ``settings.clipped_pupil_min_px``; with a spectrum, at its longest
    wavelength (the far field is the design wavelength's, each sample's draw scaled by λ/λ₀).
    """
    if not (inst.sensor.on("diffraction") and inst.effects.vignetting and settings.trace == "footprint"):
        return None, 0.0
    cam = inst.camera
    # λ z_i / (D p): the Airy draws' scale (px per unit of v = π D r / (λ z_i)) times π.
    D = 2.0 * lay.pupil_radius_m
    unit_px = math.pi * airy_scale_px(cam.pixel_pitch_m, inst.source.wavelength_m, D, cam.image_distance_m)
    mask = lit_pupil(inst, lay, _PUPIL_GRID, subsample=2)
    lost = max(0.0, lost_share(mask))
    spectrum = inst.source.spectrum
    longest = 1.0 if spectrum is None else spectrum.range_nm[1] / inst.source.wavelength_nm
    # Nothing back (a dark spot): nothing to diffract.
    if not mask.any() or lost < _LOST_FLOOR or lost * unit_px * longest <= settings.clipped_pupil_min_px:
        return None, lost
    return far_field(mask, unit_px, lit_pupil(inst, lay, _PUPIL_GRID, subsample=2, profile=True)), lost


def double_pass_drawn(inst: Instrument, settings: RenderSettings) -> bool:
    """Whether the render of ``inst`` draws a prescription's aberrated double pass
    (:mod:`scenes.double_pass`) rather than tracing its light through every surface: with a
    prescription (``inst.objective``), diffraction on, on the footprint path, the reticle in the
    rear focal plane (a conjugate reticle keeps the full trace), and one wavelength: the table is
    one wavelength's, so with a spectrum (``inst.source.spectrum``) every path is traced through
    the lens at its own wavelength instead (its colour on both passes)."""
    return (
        inst.objective is not None
        and inst.sensor.on("diffraction")
        and settings.trace == "footprint"
        and inst.source.reticle_plane != "ccd_conjugate"
        and inst.source.spectrum is None
    )


def reticle_source(inst: Instrument, lay: Layout) -> CollimatedSource | LensReticle:
    """The reticle as the render sees it: at infinity behind the thin lens
    (:class:`~avubench.scenes.source.CollimatedSource`), or behind the prescription, traced through it
    (:class:`~avubench.scenes.objective.LensReticle`)."""
    return CollimatedSource.of(inst, lay) if inst.objective is None else LensReticle.of(inst, lay)


def render_memory_bytes(
    inst: Instrument,
    settings: RenderSettings,
    gimbal: GimbalAngles | None = None,
    *,
    spp: int | None = None,
    full: bool | None = None,
) -> int:
    """An upper estimate of the peak memory (bytes) of rendering one frame and running its
    detector models, before anything is allocated.

    The frame's own arrays cost per CCD pixel, whatever is traced. Of the samples traced (every
    pixel with ``full``, else the ROI about the spots), only the lit ones are kept (a wavefront at
    a time, :func:`_reduce`), and only the spots' footprints are lit, unless the housing glows
    (stray light), which lights every traced pixel. ``spp`` and ``full`` default to ``settings``.
    """
    full = settings.full if full is None else full
    spp = settings.spp if spp is None else spp
    g = inst.gimbal if gimbal is None else gimbal
    cam = inst.camera
    px = cam.width_px * cam.height_px
    k = inst.sensor.supersample if inst.sensor.on("diffraction") else 1
    n = sampler_spp(settings.sampler, max(1, spp // (k * k))) * k * k  # per CCD pixel
    lay = layout(inst, g)
    radius = spot_radius_px(inst, lay, CollimatedSource.of(inst, lay))
    predicted = predicted_spots(inst, lay, g)
    if inst.objective is not None:  # the prescription's spot, wider than the thin lens's
        radius += lens_blur_px(inst, predicted)
    spots = len(predicted)
    traced_px = px if full else min(px, spots * math.ceil(2 * (radius + settings.roi_margin_px) + 1) ** 2)
    glow = inst.effects.stray_light and inst.effects.vignetting
    lit_px = traced_px if glow else min(traced_px, spots * math.pi * (radius + 1.0) ** 2)
    need = _PROCESS_BYTES + _FRAME_BYTES_PER_PX * px
    need += _LIT_SAMPLE_BYTES * max(lit_px * n, settings.diffraction_draws if k > 1 else 0)
    need += _WAVEFRONT_BYTES if traced_px * n > _BATCH_SAMPLES else 4 * 12 * traced_px * n
    if settings.trace == "roi":
        need += _ROI_FINE_PX_BYTES * traced_px * k * k
    return int(need)


def render_frame(
    inst: Instrument,
    settings: RenderSettings,
    gimbal: GimbalAngles | None = None,
    *,
    seed: int | None = None,
    spp: int | None = None,
    full: bool | None = None,
    variant: str | None = None,
    max_memory: int | None = None,
) -> RenderedFrame:
    """Render the CCD irradiance of ``inst`` at gimbal readings ``gimbal`` (rad; default the instrument's).

    ``seed``, ``spp`` and ``full`` default to ``settings``. A frame estimated to need more than
    ``max_memory`` bytes (:func:`render_memory_bytes`; default a share of the machine's,
    :mod:`scenes.memory`) is refused before anything is traced
    (:class:`~avubench.scenes.memory.MemoryLimitError`).
    """
    t0 = time.perf_counter()
    r = settings
    seed = r.seed if seed is None else seed
    spp = r.spp if spp is None else spp
    full = r.full if full is None else full
    g = inst.gimbal if gimbal is None else gimbal
    c = inst.camera
    what = f"rendering a {c.width_px}×{c.height_px} px frame{' (--full)' if full else ''}"
    check_memory(render_memory_bytes(inst, r, g, spp=spp, full=full), what, max_memory)
    mi = import_mitsuba(variant, spectral=r.spectral)
    import drjit as dr

    # A prescription with diffraction on: the Mitsuba scene traced by the thin lens of the same EFL
    # and pupil (the reticle's aberration-free image, the mirror's figure, wedge and ghosts), each
    # sample moved onto the double pass's centre of light and drawn from its far field.
    double, given = double_pass_drawn(inst, r), inst
    if double:
        inst = thin_lens_stand_in(inst)
    lay = layout(inst, g)
    source = reticle_source(inst, lay)
    if inst.effects.stray_light and inst.effects.vignetting and inst.objective is None:
        source = dataclasses.replace(source, housing=housing_glow(inst, lay))
    spots = predicted_spots(inst, lay, g)
    radius = spot_radius_px(inst, lay, source)
    # The prescription's blur and distortion about the thin lens's image, on both passes.
    blur = 0.0 if inst.objective is None else lens_blur_px(inst, spots)
    radius += blur
    # Where the light lands: a conjugate reticle's sharp return lies k·h off the chief ray.
    centres = spots
    if inst.source.reticle_plane == "ccd_conjugate":
        dx, dy = vignetting_shift_px(inst, g)
        centres = {name: (x + dx, y + dy) for name, (x, y) in spots.items()}
    roi = ROI(0, 0, c.width_px, c.height_px) if full else auto_roi(c, r, centres, radius)
    scene = mi.load_dict({"type": "scene", **mirror_shapes(mi, inst, lay, spectral=mi.is_spectral)})
    t_scene = time.perf_counter() - t0
    # Irradiance is linear in the source's radiance: trace a unit source and scale the image,
    # so that a frame's power (flicker, sweeps) changes no constant of the compiled kernels.
    peak = source.peak_radiance_W_m2_sr
    unit = dataclasses.replace(source, peak_radiance_W_m2_sr=1.0)
    if unit.housing is not None:
        unit = dataclasses.replace(
            unit,
            housing=dataclasses.replace(
                unit.housing, beam_irradiance_W_m2=unit.housing.beam_irradiance_W_m2 / peak
            ),
        )
    # The housing's glow lands far from the spots: with stray light, or a full frame, every
    # pixel of the ROI is traced.
    reach = None if full or unit.housing is not None else centres
    tight = spot_radius_px(inst, lay, source, centres) + blur
    pupil, lost = clipped_far_field(inst, r, lay)
    offset, power = (0.0, 0.0), 1.0
    if double:  # the double pass's shape, its traced centre of light and power (scenes.double_pass)
        drawn_pass = double_pass_draws(given, g)
        pupil, offset, power = drawn_pass.far_field, drawn_pass.offset_px, drawn_pass.power_scale
    args = (mi, dr, inst, r, scene, lay, unit, roi, spp, seed, reach, tight, pupil, offset)
    frame, spp, roi = trace_image(*args)
    frame *= np.float32(peak * inst.source.return_transmission * power)
    total = time.perf_counter() - t0
    timings = {"scene_s": t_scene, "trace_s": total - t_scene}
    drawn = "none" if not inst.sensor.on("diffraction") else ("full" if pupil is None else "lit")
    drawn = "double_pass" if double else drawn
    # The spots the frame reports are the instrument's (the stand-in's CCD is at focus).
    named = predicted_spots(given, layout(given, g), g) if double else spots
    return RenderedFrame(frame, roi, spp, seed, mi.variant(), total, named, timings, drawn, round(lost, 6))
