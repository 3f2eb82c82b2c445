"""Image → spot → centroid → normal → α/γ: the whole pipeline on one frame.

1. counts: DN to photo-electrons with the sensor's gain and offset when the detector digitised
   it (the ``adc`` model on), else the pixel values as they are. A ``uint8``/``uint16`` frame
   stays in DN (:class:`avubench.pipeline.frame.Frame`): its background comes from a histogram,
   its threshold is one per column in DN, and only the candidates' blocks and the cutout are
   converted, each to the float64 counts the whole frame would have given. Any other frame is
   converted whole; its non-finite pixels are masked (set to the background) and flagged;
2. background (:mod:`pipeline.background`): the frame's level and noise, and each column's
   offset above it (frame-transfer smear), which every pixel read is taken less;
3. candidates and the choice of the spot (:mod:`pipeline.detect`), near the expected spot
   when one is known;
4. flags: ``pixel_overflow`` (a finite pixel beyond ±``MAX_ABS_PIXEL`` counts of
   :mod:`pipeline.images`, whose sums would overflow: the frame is not measured), ``no_spot``,
   ``saturated`` (a pixel of the spot at the ADC's top or the full well),
   ``truncated`` (the spot's cutout meets the frame's edge), ``nonfinite_masked``,
   ``cutout_capped`` (the candidate was larger than any spot, so its cutout was cut to
   ``2·max_half_px + 1`` pixels about it: a sign that the detection threshold failed);
5. with a master flat (:mod:`pipeline.flat`), the cutout's signal divided by each pixel's gain;
   the centroid (:mod:`pipeline.centroids`);
6. with an instrument: the mirror normal in the ПО frame, φ_PZS, ψ_PZS and α, γ by both
   solvers (:func:`avubench.pipeline.solve.solve_spot`), at the gimbal readings given (those of
   the frame's truth record when it has one); a centroid off the CCD (a plug-in's) is flagged
   ``centroid_off_ccd`` and not solved.

The instrument (:class:`avubench.optics.instrument.Instrument`) is optional: without it the
pixel values are taken as counts and nothing is solved.

Positions are pixel positions (METHOD.md §7); angles in the reports in arcseconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.forward import predict_spot
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument, SensorSpec
from avubench.optics.units import DEG
from avubench.pipeline.background import Background, estimate_background
from avubench.pipeline.centroids import Centroid, Cutout, centroid
from avubench.pipeline.detect import Candidate, choose_spot, find_candidates
from avubench.pipeline.flat import check_flat, flat_fielded
from avubench.pipeline.frame import DnScale, Frame, integer_dn
from avubench.pipeline.images import MAX_ABS_PIXEL
from avubench.pipeline.plugins import Plugin
from avubench.pipeline.solve import SpotSolution, UnpredictableShiftError, solve_spot

__all__ = ["Measurement", "dn_scale", "known_spot", "measure", "to_counts"]


@dataclass(frozen=True)
class Measurement:
    """What the pipeline found in a frame (see the module docstring)."""

    flags: tuple[str, ...]
    background_counts: float
    noise_counts: float
    candidates: int
    spot: Candidate | None
    centroid: Centroid | None
    notes: tuple[str, ...] = ()
    solution: SpotSolution | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    #: Seconds the centroid method's own call took (NaN: it was not called); not in :meth:`to_dict`.
    method_s: float = field(default=math.nan, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "flags": list(self.flags),
            "notes": list(self.notes),
            "background_counts": self.background_counts,
            "noise_counts": self.noise_counts,
            "candidates": self.candidates,
            "spot": asdict(self.spot) if self.spot else None,
            "centroid": asdict(self.centroid) if self.centroid else None,
            "solution": self.solution.to_dict() if self.solution else None,
            **self.extra,
        }


def dn_scale(sensor: SensorSpec | None) -> DnScale:
    """DN → counts: electrons ``(dn − offset)·gain`` with the ``adc`` model on, else DN as they are."""
    if sensor is not None and sensor.on("adc"):
        return DnScale(sensor.offset_dn, sensor.gain_e_per_dn)
    return DnScale()  # DN = electrons, rounded and clipped to 16 bits (scenes.detector)


def to_counts(
    dn: NDArray[np.floating], sensor: SensorSpec | None
) -> tuple[NDArray[np.float64], float, float]:
    """``(counts, read_noise_counts, saturation_counts)``: DN → photo-electrons when the sensor says how."""
    counts = dn_scale(sensor).counts(dn)
    if sensor is None:
        return counts, 0.0, math.inf
    return counts, sensor.read_noise_counts, sensor.saturation_e


def _overflows(counts: NDArray[np.float64]) -> bool:
    """Whether a finite pixel of ``counts`` lies beyond ±:data:`MAX_ABS_PIXEL`."""
    finite = counts[np.isfinite(counts)]
    return bool(finite.size) and float(np.abs(finite).max()) > MAX_ABS_PIXEL


def _frame(
    dn: NDArray, sensor: SensorSpec | None, flags: list[str]
) -> tuple[Frame, Background, float, float] | None:
    """The frame to read, its background, the read noise and the saturation (counts); ``None``
    (flagged ``pixel_overflow``) for a frame whose pixels are too large to be summed.

    A DN frame (``uint8``/``uint16``) is read in DN; any other is converted to float64 counts,
    its non-finite pixels set to the background level and flagged ``nonfinite_masked``.
    """
    a = np.asarray(dn)
    read, saturation = (0.0, math.inf) if sensor is None else (sensor.read_noise_counts, sensor.saturation_e)
    if integer_dn(a):
        scale = dn_scale(sensor)
        bg = estimate_background(a, scale=scale)
        return Frame(a, scale, smear_level=bg.level), bg, read, saturation
    with np.errstate(over="ignore"):  # a DN overflowing in the gain is caught just below
        counts, _, _ = to_counts(a, sensor)
    if _overflows(counts) or (np.isinf(counts).any() and not np.isinf(a).any()):
        flags.append("pixel_overflow")
        return None
    bad = ~np.isfinite(counts)
    bg = estimate_background(counts)
    if bad.any():
        counts = np.where(bad, bg.level, counts)
        flags.append("nonfinite_masked")
    return Frame(counts, smear_level=bg.level), bg, read, saturation


def measure(
    dn: NDArray[np.floating],
    inst: Instrument | None = None,
    method: str | Plugin = "mle",
    expected_px: tuple[float, float] | None = None,
    gimbal: GimbalAngles | None = None,
    k_sigma: float = 5.0,
    solve: bool = True,
    max_half_px: int = 64,
    correct_return_shift: bool = False,
    flat: NDArray[np.floating] | None = None,
) -> Measurement:
    """Run the pipeline on a frame ``dn[row, col]`` (module docstring).

    With ``solve = False`` the instrument only converts DN to counts: no α, γ are solved. With
    ``correct_return_shift`` the return shift the known geometry predicts is taken off the centroid
    before solving (:func:`avubench.pipeline.solve.solve_spot`); where none can be predicted (nothing
    comes back at these readings) the frame is flagged ``return_shift_unpredictable`` and not solved.
    ``method`` is a built-in centroid's name or a :class:`~avubench.pipeline.plugins.Plugin`, which
    is handed the whole frame in DN and the detected candidate's position. ``flat``: the master flat
    (each pixel's relative gain, ``flat[row, col]``, the frame's shape; :mod:`pipeline.flat`), which
    divides the spot's signal before a built-in centroid; a plug-in gets the frame as it came.
    """
    flags: list[str] = []
    if flat is not None:
        flat = check_flat(flat, np.shape(dn))
    read_in = _frame(dn, inst.sensor if inst is not None else None, flags)
    if read_in is None:
        return Measurement(tuple(flags), math.nan, math.nan, 0, None, None)
    frame, bg, read, saturation = read_in
    if bg.sigma == 0.0 and read == 0.0 and frame.max_counts() == bg.level:
        flags.append("no_spot")
        return Measurement(tuple(flags), bg.level, 0.0, 0, None, None)
    # The threshold's noise: the frame's own, but never below the read noise the bench knows.
    cands = find_candidates(frame, replace(bg, sigma=max(bg.sigma, read)), k_sigma)
    spot, notes = choose_spot(cands, expected_px)
    if spot is None:
        return Measurement((*flags, "no_spot"), bg.level, bg.sigma, len(cands), None, None, tuple(notes))
    h, w = frame.shape
    half = max(4, math.ceil(1.5 * max(spot.width, spot.height))) + 2
    if half > max_half_px:
        half = max_half_px
        flags.append("cutout_capped")
    x0, y0 = max(0, round(spot.x) - half), max(0, round(spot.y) - half)
    x1, y1 = min(w, round(spot.x) + half + 1), min(h, round(spot.y) + half + 1)
    if spot.x0 == 0 or spot.y0 == 0 or spot.x0 + spot.width == w or spot.y0 + spot.height == h:
        flags.append("truncated")
    block = frame.block(y0, y1, x0, x1)
    if np.any(block >= saturation):
        flags.append("saturated")
    noise = max(read, math.sqrt(max(bg.sigma**2 - max(bg.level, 0.0), 0.0))) if inst is not None else bg.sigma
    if isinstance(method, Plugin):
        whole = np.asarray(dn, dtype=np.float64)
        t0 = time.perf_counter()
        c, failure = method.measure(whole, (spot.x, spot.y))
        method_s = time.perf_counter() - t0
        notes = [*notes, f"method_failed: {failure}"] if failure else notes
    else:
        if flat is not None:
            block = flat_fielded(block, bg.level, flat, y0, x0)
        cutout = Cutout(block, x0, y0, bg.level, noise)
        t0 = time.perf_counter()
        c = centroid(cutout, method)
        method_s = time.perf_counter() - t0
    flags.extend(c.flags)
    solution = None
    if solve and inst is not None and math.isfinite(c.x):
        if not inst.camera.in_frame((c.x, c.y)):
            flags.append("centroid_off_ccd")
        else:
            try:
                solution = solve_spot(
                    inst, (c.x, c.y), gimbal=gimbal, correct_return_shift=correct_return_shift
                )
            except UnpredictableShiftError:
                flags.append("return_shift_unpredictable")
    unique = tuple(dict.fromkeys(flags))
    return Measurement(
        unique, bg.level, bg.sigma, len(cands), spot, c, tuple(notes), solution, method_s=method_s
    )


def known_spot(inst: Instrument, gimbal: GimbalAngles | None = None) -> tuple[float, float]:
    """Where the instrument expects its spot from what it knows, px: the nominal mounting (α, γ,
    β_f taken as 0), the passport, the bore errors and the gimbal readings (default its own). The
    detection's expected position in a launch: never the truth."""
    known = replace(inst.geometry, alpha=0.0, gamma=0.0, beta_f=0.0)
    g = inst.gimbal if gimbal is None else gimbal
    return predict_spot(known, g, inst.camera, inst.reticle_m).spot_px


def gimbal_of_truth(truth: dict[str, Any]) -> GimbalAngles | None:
    """The gimbal readings (rad) of a truth record, if it has them."""
    try:
        return GimbalAngles(
            truth["gimbal_phi_deg"] * DEG, truth["gimbal_psi_deg"] * DEG, truth["gimbal_theta_deg"] * DEG
        )
    except (KeyError, TypeError):
        return None
