"""The bench file: TOML holding every instrument and geometry parameter, validated at the boundary.

A bench is the shipped ``default.toml`` overlaid by the user's file, then by
``--set section.key=value`` overrides, in that order. Every key carries its unit in its
name (``focal_length_mm``); every value is checked for type and range, and a bad one raises
:class:`BenchError` with a one-line message naming the key and what is allowed.
The resolved bench converts to the internal SI objects of :mod:`optics` (radians, metres).
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_type_hints

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from avubench.optics.camera import Camera
from avubench.optics.geometry import Geometry, GimbalAngles, design_attitude
from avubench.optics.instrument import (
    SENSOR_MODELS,
    Housing,
    Instrument,
    MirrorSpec,
    OpticalEffects,
    SensorSpec,
    SourceSpec,
)
from avubench.optics.reticle import Reticle
from avubench.optics.units import ARCSEC, DEG, MM, NM, NW, UM
from avubench.scenes.settings import RenderSettings

__all__ = [
    "DEFAULT_BENCH",
    "BenchConfig",
    "BenchError",
    "bench_from_toml",
    "format_override",
    "load_bench",
    "parse_override",
]

DEFAULT_BENCH = Path(__file__).with_name("default.toml")


class BenchError(ValueError):
    """A bench file, key or value that cannot be used; its message is one line."""


@dataclass(frozen=True)
class Spec:
    """What a key allows: its unit, meaning, range (open or closed ends) or choices."""

    unit: str
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()

    def allowed(self) -> str:
        """The allowed values, in words."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.unit == "bool":
            return "true or false"
        if self.unit == "text":
            return "any text"
        lo = "" if self.lo is None else f"{self.lo:g} {'<' if self.lo_open else '≤'} "
        hi = "" if self.hi is None else f" {'<' if self.hi_open else '≤'} {self.hi:g}"
        unit = f" {self.unit}" if self.unit not in ("", "1") else ""
        return f"{lo}value{hi}{unit}"


def _p(unit: str, doc: str, lo: float | None = None, hi: float | None = None, **kw: Any) -> Any:
    return field(metadata={"spec": Spec(unit, doc, lo, hi, **kw)})


ANGLE_DEG = {"lo": -360.0, "hi": 360.0}
SMALL_ARCSEC = {"lo": -36000.0, "hi": 36000.0}  # ±10°: the small deviations of this method


@dataclass(frozen=True)
class Mounting:
    """The ПО on the ГСП: nominal mounting (C_NOM) and the actual deviation (C_FAK, truth)."""

    nominal_A_deg: float = _p("deg", "nominal mounting angle A", **ANGLE_DEG)
    nominal_h_deg: float = _p("deg", "nominal mounting angle h", -90.0, 90.0)
    nominal_beta_deg: float = _p("deg", "nominal mounting angle β", **ANGLE_DEG)
    alpha_arcsec: float = _p("arcsec", "actual deviation α (truth)", **SMALL_ARCSEC)
    gamma_arcsec: float = _p("arcsec", "actual deviation γ (truth)", **SMALL_ARCSEC)
    beta_f_arcsec: float = _p("arcsec", "actual roll deviation β_f (truth)", **SMALL_ARCSEC)


@dataclass(frozen=True)
class Mirror:
    """The mirror КЭ on the outer gimbal axis."""

    ke_A_arcsec: float = _p("arcsec", "passport angle A_KE of the mirror normal", **SMALL_ARCSEC)
    ke_h_arcsec: float = _p("arcsec", "passport angle h_KE of the mirror normal", **SMALL_ARCSEC)
    shape: str = _p(
        "",
        "clear-aperture shape: a disk of diameter_mm, or a square of side diameter_mm",
        choices=("disk", "square"),
    )
    diameter_mm: float = _p("mm", "clear aperture diameter (side, for a square)", 0.0, 1000.0, lo_open=True)
    distance_mm: float = _p(
        "mm", "distance of the mirror centre along the outer axis Z_o", 0.0, 1e5, lo_open=True
    )
    offset_x_mm: float = _p("mm", "mirror centre offset along X_o from the outer axis", -1e4, 1e4)
    offset_y_mm: float = _p("mm", "mirror centre offset along Y_o from the outer axis", -1e4, 1e4)
    material: str = _p("", "reflective coating (effects.reflectance)", choices=("Al", "Ag", "Au", "Cu", "Cr"))
    glass_thickness_mm: float = _p(
        "mm", "second-surface mirror: glass thickness at the centre", 0.0, 100.0, lo_open=True
    )
    glass_ior: float = _p(
        "1", "second-surface mirror: glass refractive index, dimensionless", 1.0, 4.0, lo_open=True
    )
    wedge_arcsec: float = _p(
        "arcsec", "second-surface mirror: wedge between front and back faces", 0.0, 36000.0
    )
    wedge_azimuth_deg: float = _p(
        "deg", "second-surface mirror: direction of the wedge's thick end", **ANGLE_DEG
    )
    figure_power_nm: float = _p("nm", "surface-figure error: power (sag at the aperture edge)", -1e5, 1e5)
    figure_astig_nm: float = _p(
        "nm", "surface-figure error: astigmatism (sag amplitude at the edge)", -1e5, 1e5
    )
    figure_astig_azimuth_deg: float = _p("deg", "surface-figure error: astigmatism axis azimuth", **ANGLE_DEG)


@dataclass(frozen=True)
class Gimbal:
    """The gimbal suspension: ring-bore errors and the angle-sensor readings used."""

    rho_psi_arcsec: float = _p("arcsec", "intermediate-ring bore non-perpendicularity ρψ", -600, 600)
    rho_theta_arcsec: float = _p("arcsec", "outer-ring bore non-perpendicularity ρθ", -600, 600)
    attitude: str = _p(
        "", "which readings: design attitude + offsets, or absolute", choices=("design", "absolute")
    )
    offset_phi_arcsec: float = _p("arcsec", "φ offset from the design attitude", **SMALL_ARCSEC)
    offset_psi_arcsec: float = _p("arcsec", "ψ offset from the design attitude", **SMALL_ARCSEC)
    offset_theta_arcsec: float = _p("arcsec", "θ offset from the design attitude", **SMALL_ARCSEC)
    phi_deg: float = _p("deg", "φ reading (attitude = 'absolute')", **ANGLE_DEG)
    psi_deg: float = _p("deg", "ψ reading (attitude = 'absolute')", **ANGLE_DEG)
    theta_deg: float = _p("deg", "θ reading (attitude = 'absolute')", **ANGLE_DEG)


@dataclass(frozen=True)
class CameraSection:
    """Objective and CCD of the ПО."""

    focal_length_mm: float = _p("mm", "objective focal length f", 0.0, 1e4, lo_open=True)
    entrance_pupil_mm: float = _p("mm", "entrance-pupil diameter", 0.0, 1e3, lo_open=True)
    pixel_pitch_um: float = _p("um", "pixel pitch (square pixels)", 0.0, 1e3, lo_open=True)
    width_px: int = _p("px", "CCD columns W", 2, 65536)
    height_px: int = _p("px", "CCD rows H", 2, 65536)
    housing_diameter_mm: float = _p(
        "mm", "outer diameter of the housing's front face around the pupil (effects.stray_light)", 0.0, 1e4
    )
    housing_reflectance: float = _p(
        "1", "diffuse (Lambertian) reflectance of the housing's front face, dimensionless", 0.0, 1.0
    )
    defocus_um: float = _p(
        "um", "CCD defocus: CCD distance from the lens minus f (effects.defocus)", -1e4, 1e4
    )
    principal_offset_x_px: float = _p("px", "principal point minus (W-1)/2", -1e5, 1e5)
    principal_offset_y_px: float = _p("px", "principal point minus (H-1)/2", -1e5, 1e5)
    distortion_k1: float = _p("1", "OpenCV radial k1, dimensionless", -10.0, 10.0)
    distortion_k2: float = _p("1", "OpenCV radial k2, dimensionless", -10.0, 10.0)
    distortion_p1: float = _p("1", "OpenCV tangential p1, dimensionless", -1.0, 1.0)
    distortion_p2: float = _p("1", "OpenCV tangential p2, dimensionless", -1.0, 1.0)
    distortion_k3: float = _p("1", "OpenCV radial k3, dimensionless", -10.0, 10.0)


@dataclass(frozen=True)
class Source:
    """The built-in source: a reticle in the plane conjugate to the CCD."""

    reticle_x_um: float = _p("um", "reticle centre X in the conjugate plane (PZS axes)", -1e5, 1e5)
    reticle_y_um: float = _p("um", "reticle centre Y in the conjugate plane (PZS axes)", -1e5, 1e5)
    reticle_shape: str = _p(
        "",
        "the lit reticle: a pinhole, a cross-hair, or a Gaussian diffuser spot",
        choices=("pinhole", "crosshair", "gaussian"),
    )
    reticle_diameter_um: float = _p("um", "pinhole diameter", 0.0, 1e4, lo_open=True)
    crosshair_length_um: float = _p("um", "cross-hair: length of each bar", 0.0, 1e5, lo_open=True)
    crosshair_width_um: float = _p("um", "cross-hair: width of each bar", 0.0, 1e4, lo_open=True)
    reticle_sigma_um: float = _p(
        "um", "Gaussian spot: standard deviation of its profile", 0.0, 1e4, lo_open=True
    )
    wavelength_nm: float = _p("nm", "source wavelength", 200.0, 2000.0)
    power_nw: float = _p("nW", "beam power leaving the entrance pupil", 0.0, 1e9, lo_open=True)
    reticle_plane: str = _p(
        "",
        "where the reticle sits: the true focal plane (the return defocused like a star) or "
        "conjugate to the CCD through the lens, the mirror and back (the return sharp)",
        choices=("focal", "ccd_conjugate"),
    )
    objective_transmission: float = _p(
        "1", "objective's transmission on the way back to the CCD, dimensionless", 0.0, 1.0
    )
    beam_splitter_transmission: float = _p(
        "1", "beam splitter's transmission (or reflectance) towards the CCD, dimensionless", 0.0, 1.0
    )


@dataclass(frozen=True)
class Effects:
    """Optical effects of the render, each on or off (parameters in their sections)."""

    defocus: bool = _p("bool", "CCD defocus by camera.defocus_um")
    vignetting: bool = _p("bool", "beam clipped by the mirror aperture and by the entrance pupil on return")
    reflectance: bool = _p("bool", "mirror reflectance of mirror.material (off: a perfect mirror)")
    second_surface: bool = _p("bool", "glass second-surface mirror with wedge and front-surface ghost")
    figure_error: bool = _p("bool", "mirror surface-figure error: mirror.figure_power_nm, figure_astig_nm")
    stray_light: bool = _p("bool", "stray light scattered by the housing around the entrance pupil")


@dataclass(frozen=True)
class Render:
    """How frames are rendered."""

    spp: int = _p("1", "samples per pixel, dimensionless (orthogonal: rounded up to a prime²)", 1, 1 << 20)
    sampler: str = _p(
        "", "Mitsuba sampler", choices=("orthogonal", "multijitter", "ldsampler", "stratified", "independent")
    )
    roi: str = _p(
        "", "render a region around the predicted spot, or the full frame", choices=("auto", "full")
    )
    roi_margin_px: int = _p("px", "ROI margin beyond the spot's geometric extent", 0, 4096)
    seed: int = _p("1", "seed of the frame's sampler, dimensionless", 0, (1 << 31) - 1)
    max_bounces: int = _p("1", "longest light path, in surface interactions, dimensionless", 1, 64)
    spectral: bool = _p("bool", "use a spectral variant, monochromatic at source.wavelength_nm")
    trace: str = _p(
        "",
        "footprint: trace only the pixels the spots can light, per-sample diffraction; "
        "roi: the legacy path (every ROI pixel, max_bounces, truncated Airy kernel)",
        choices=("footprint", "roi"),
    )
    diffraction_draws: int = _p(
        "1", "fewest draws of the Airy pattern in a frame (footprint path), dimensionless", 1024, 1 << 26
    )
    clipped_pupil_min_px: float = _p(
        "px",
        "draw the clipped pupil's own far field where the clipping's lost share × λz_i/(D·p) exceeds "
        "this (footprint path; 0: wherever anything is clipped)",
        0.0,
        1e3,
    )


@dataclass(frozen=True)
class Sensor:
    """The CCD as a detector: photometry and the parameters of each model of [sensor_models]."""

    supersample: int = _p("1", "diffraction: render pixels split k × k, dimensionless", 1, 16)
    exposure_ms: float = _p("ms", "exposure (integration) time", 0.0, 1e6, lo_open=True)
    quantum_efficiency: float = _p(
        "1", "quantum efficiency at the source wavelength, dimensionless", 0.0, 1.0
    )
    photometry: str = _p(
        "",
        "signal from the source power, or the spot scaled to spot_electrons",
        choices=("power", "electrons"),
    )
    spot_electrons_e: float = _p("e", "photo-electrons in the spot (photometry = 'electrons')", 0.0, 1e12)
    dark_current_e_per_s: float = _p("e/s", "mean dark current per pixel", 0.0, 1e9)
    dsnu_percent: float = _p("%", "dark signal non-uniformity: σ of the pixels' dark current", 0.0, 1000.0)
    prnu_percent: float = _p("%", "photo-response non-uniformity: σ of the pixels' gain", 0.0, 100.0)
    full_well_e: float = _p(
        "e", "full-well capacity; the excess blooms along the column", 0.0, 1e9, lo_open=True
    )
    transfer_ms: float = _p("ms", "frame-transfer time: the image crosses the array lit", 0.0, 1e6)
    read_noise_e: float = _p("e", "read noise, σ", 0.0, 1e6)
    gain_e_per_dn: float = _p("e/DN", "conversion gain", 0.0, 1e6, lo_open=True)
    offset_dn: float = _p("DN", "bias offset", 0.0, 1e9)
    adc_bits: int = _p("bits", "ADC resolution", 1, 16)
    hot_pixel_count: int = _p("1", "number of hot pixels, dimensionless", 0, 1 << 24)
    hot_pixel_e_per_s: float = _p("e/s", "dark current of a hot pixel", 0.0, 1e12)
    sensor_seed: int = _p(
        "1", "seed of the fixed patterns (DSNU, PRNU, hot pixels), dimensionless", 0, (1 << 31) - 1
    )
    charge_diffusion_um: float = _p("um", "charge diffusion: σ of its Gaussian kernel", 0.0, 1e3)
    intra_pixel_edge_loss: float = _p(
        "1", "intra-pixel response: sensitivity lost at a pixel's edge, dimensionless", 0.0, 1.0, hi_open=True
    )


@dataclass(frozen=True)
class SensorModels:
    """The detector's models, each on or off (:mod:`avubench.scenes.detector` says in which order
    physics applies them; the new ones come last here, so that each keeps its random stream)."""

    diffraction: bool = _p(
        "bool", "Airy diffraction of the circular pupil (render supersampled, then binned)"
    )
    shot_noise: bool = _p("bool", "photon shot noise (Poisson)")
    dark_current: bool = _p("bool", "dark current with its DSNU, and its shot noise")
    prnu: bool = _p("bool", "photo-response non-uniformity")
    full_well: bool = _p("bool", "full well, with blooming along columns")
    smear: bool = _p("bool", "frame-transfer smear")
    read_noise: bool = _p("bool", "read noise")
    adc: bool = _p("bool", "gain, offset and ADC quantisation (off: DN = electrons)")
    hot_pixels: bool = _p("bool", "hot pixels")
    charge_diffusion: bool = _p("bool", "charge diffusion: a Gaussian blur of the collected charge")
    intra_pixel: bool = _p("bool", "intra-pixel response: sensitivity falling towards each pixel's edges")


@dataclass(frozen=True)
class Campaign:
    """The launch protocol of the seed's trials (METHOD.md §8) and its error sources."""

    segments: int = _p(
        "1",
        "segments per launch (each at its own attitude if segment_offset_arcsec > 0), dimensionless",
        1,
        100,
    )
    frames_per_segment: int = _p("1", "frames per segment, dimensionless", 1, 100000)
    frame_period_s: float = _p("s", "time between frames", 0.0, 3600.0, lo_open=True)
    segment_offset_arcsec: float = _p(
        "arcsec", "segments sit about the design attitude, this far out on φ and ψ", 0.0, 36000.0
    )
    jitter_arcsec: float = _p("arcsec", "platform stabilisation jitter, σ per axis and frame", 0.0, 3600.0)
    drift_arcsec_per_s: float = _p("arcsec/s", "platform drift rate, σ per axis and segment", 0.0, 3600.0)
    sensor_noise_arcsec: float = _p(
        "arcsec", "angle-sensor noise, σ per frame, of φ and θ (and of ψ unless sensor_noise_psi_arcsec ≥ 0)",
        0.0, 3600.0,
    )  # fmt: skip
    sensor_noise_psi_arcsec: float = _p(
        "arcsec", "angle-sensor noise of ψ, σ per frame (negative: as sensor_noise_arcsec)", -1.0, 3600.0
    )
    sensor_quantum_arcsec: float = _p("arcsec", "angle-sensor quantisation step (0: none)", 0.0, 3600.0)
    sensor_zero_arcsec: float = _p(
        "arcsec", "angle-sensor zero offset, σ per axis, drawn once per instrument", 0.0, 3600.0
    )
    sensor_scale_ppm: float = _p(
        "ppm", "angle-sensor scale error, σ per axis, drawn once per instrument", 0.0, 1e5
    )
    sensor_harmonic_arcsec: float = _p(
        "arcsec", "angle-sensor harmonic error: amplitude σ per axis, random phase, once per instrument",
        0.0, 3600.0,
    )  # fmt: skip
    sensor_harmonic_order: int = _p(
        "1", "the harmonic error's order (periods per revolution), dimensionless", 1, 1 << 20
    )
    bore_knowledge_arcsec: float = _p(
        "arcsec", "knowledge error of ρψ, ρθ (truth − gimbal section), σ per bore, once per instrument",
        0.0, 600.0,
    )  # fmt: skip
    wander_alpha_arcsec: float = _p(
        "arcsec", "real wander of the mounting α on its seats, σ per frame (truth moves)", 0.0, 3600.0
    )
    wander_gamma_arcsec: float = _p(
        "arcsec", "real wander of the mounting γ on its seats, σ per frame (truth moves)", 0.0, 3600.0
    )
    flicker_percent: float = _p("%", "source flicker, σ of the power per frame", 0.0, 100.0)
    restab_arcsec: float = _p("arcsec", "re-stabilisation offset, σ per axis and launch", 0.0, 36000.0)
    thermal_arcsec: float = _p(
        "arcsec",
        "thermal change of the actual mounting α (and γ unless thermal_gamma_arcsec ≥ 0), σ per launch",
        0.0, 3600.0,
    )  # fmt: skip
    thermal_gamma_arcsec: float = _p(
        "arcsec", "thermal change of the actual γ, σ per launch (negative: as thermal_arcsec)", -1.0, 3600.0
    )
    passport_sigma_arcsec: float = _p(
        "arcsec", "error of the mirror's passport A_KE (and h_KE unless passport_h_sigma_arcsec ≥ 0), σ, "
        "drawn once per instrument (0: exact)", 0.0, 3600.0,
    )  # fmt: skip
    passport_h_sigma_arcsec: float = _p(
        "arcsec", "error of the passport h_KE, σ, once per instrument (negative: as passport_sigma_arcsec)",
        -1.0, 3600.0,
    )  # fmt: skip
    ue_arcsec: float = _p(
        "arcsec", "the size of one у.е. (conventional unit) of the seed's table", 0.0, 1e6, lo_open=True
    )
    seed: int = _p("1", "seed of the launches' draws, dimensionless", 0, (1 << 31) - 1)

    def per_axis(self, key: str, fallback: str) -> float:
        """``key``'s value, or ``fallback``'s where ``key`` is negative (the per-axis keys)."""
        v = getattr(self, key)
        return getattr(self, fallback) if v < 0 else v


@dataclass(frozen=True)
class Budget:
    """The error budget's Monte Carlo (:mod:`bench.budget`): a shorter run of the campaign's protocol."""

    launches: int = _p("1", "launches per budget run (one run per error source), dimensionless", 2, 1000)
    frames_per_segment: int = _p("1", "frames per segment in a budget run, dimensionless", 2, 100000)


@dataclass(frozen=True)
class Legacy:
    """The legacy star-simulator stand (METHOD.md §9)."""

    stars: int = _p(
        "1", "star simulators: one on the line of sight, the rest on a ring, dimensionless", 2, 64
    )
    ring_radius_deg: float = _p(
        "deg", "angular radius of the ring of simulators about the line of sight", 0.0, 45.0
    )
    alignment_sigma_arcsec: float = _p(
        "arcsec",
        "alignment error of each simulator to the seats, σ per axis, fixed per stand (one draw)",
        0.0,
        3600.0,
    )
    star_radius_arcsec: float = _p(
        "arcsec", "angular radius of a simulator's star", 0.0, 3600.0, lo_open=True
    )
    star_irradiance_nw_per_m2: float = _p(
        "nW/m2", "a star's irradiance at the pupil", 0.0, 1e12, lo_open=True
    )
    measurements: int = _p("1", "measurements of each star per stand draw, dimensionless", 1, 10000)
    draws: int = _p("1", "Monte Carlo draws of the simulators' alignment, dimensionless", 1, 100000)
    seed: int = _p("1", "seed of the alignment draws, dimensionless", 0, (1 << 31) - 1)


@dataclass(frozen=True)
class Replay:
    """How ``avubench replay`` reads a stand's launch folder (docs/REPLAY.md): raw frames, readings."""

    raw_width_px: int = _p("px", "raw binary frames: columns (0: camera.width_px)", 0, 65536)
    raw_height_px: int = _p("px", "raw binary frames: rows (0: camera.height_px)", 0, 65536)
    raw_dtype: str = _p(
        "",
        "raw binary frames: the pixel type",
        choices=("uint8", "uint16", "uint32", "int16", "int32", "float32", "float64"),
    )
    raw_byteorder: str = _p("", "raw binary frames: the byte order", choices=("little", "big"))
    raw_offset_bytes: int = _p("bytes", "raw binary frames: header bytes before the pixels", 0, 1 << 30)
    max_reading_offset_arcsec: float = _p(
        "arcsec", "a row whose readings are farther than this from the design attitude is out of range",
        0.0, 648000.0, lo_open=True,
    )  # fmt: skip


@dataclass(frozen=True)
class Acceptance:
    """The acceptance test of a replayed calibration (``avubench replay``; docs/REPLAY.md)."""

    alpha_tolerance_arcsec: float = _p(
        "arcsec", "every launch's mean α within this of reference_alpha_arcsec", 0.0, 36000.0, lo_open=True
    )
    gamma_tolerance_arcsec: float = _p(
        "arcsec", "every launch's mean γ within this of reference_gamma_arcsec", 0.0, 36000.0, lo_open=True
    )
    reference_alpha_arcsec: float = _p(
        "arcsec", "the α accepted against (0: the nominal mounting)", **SMALL_ARCSEC
    )
    reference_gamma_arcsec: float = _p(
        "arcsec", "the γ accepted against (0: the nominal mounting)", **SMALL_ARCSEC
    )
    within_sigma_limit_arcsec: float = _p(
        "arcsec", "largest σ within a launch (exact solver), α and γ", 0.0, 36000.0, lo_open=True
    )
    between_sigma_limit_arcsec: float = _p(
        "arcsec", "largest σ from launch to launch (exact solver), α and γ", 0.0, 36000.0, lo_open=True
    )
    min_good_frames: int = _p(
        "1", "good rows a launch needs, dimensionless (fewer: flagged, fail)", 1, 1 << 24
    )
    serial_number: str = _p("text", "the instrument's serial number, as the protocol prints it")
    operator: str = _p("text", "who ran the test, as the protocol prints it")
    test_date: str = _p("text", "the test's date, ISO 8601 (empty: the replay's time); history orders by it")


@dataclass(frozen=True)
class Selfcal:
    """Self-calibration (:mod:`avubench.bench.studies.selfcal`): what it estimates, its attitudes and
    noise model, and the angle sensors' zero offsets (truth, reading − true angle)."""

    estimate: tuple[str, ...] = _p(
        "",
        "parameters to estimate",
        choices=(
            "alpha", "gamma", "beta_f", "rho_psi", "rho_theta",
            "zero_phi", "zero_psi", "zero_theta", "focal_length", "cx", "cy",
        ),
    )  # fmt: skip
    raster_size: int = _p(
        "1", "raster of n × n attitudes on φ, ψ about each family point, dimensionless", 1, 51
    )
    raster_step_arcsec: float = _p("arcsec", "raster step on φ and ψ", 0.0, 36000.0, lo_open=True)
    family_points: int = _p(
        "1", "points along the family of autocollimation attitudes (θ turned), dimensionless", 1, 73
    )
    family_step_deg: float = _p("deg", "θ step between the family's points", 0.0, 180.0)
    frames_per_attitude: int = _p("1", "frames at each attitude, dimensionless", 1, 100000)
    centroid_sigma_px: float = _p(
        "px", "centroid noise the estimator assumes, σ per axis", 0.0, 10.0, lo_open=True
    )
    min_lit_fraction: float = _p(
        "1", "least share of the beam an attitude must return, dimensionless", 0.0, 1.0
    )
    phi_limit_deg: float = _p("deg", "gimbal limit: |φ reading| at most this", 0.0, 360.0, lo_open=True)
    psi_limit_deg: float = _p("deg", "gimbal limit: |ψ reading| at most this", 0.0, 90.0, lo_open=True)
    optimise: bool = _p("bool", "choose the attitudes D-optimally from a candidate grid (else the raster)")
    candidate_size: int = _p(
        "1", "D-optimal: candidate grid of n × n over the raster's extent, dimensionless", 2, 101
    )
    attitudes: int = _p("1", "D-optimal: attitudes chosen per family point, dimensionless", 1, 10000)
    zero_phi_arcsec: float = _p("arcsec", "zero offset of the φ angle sensor (truth)", **SMALL_ARCSEC)
    zero_psi_arcsec: float = _p("arcsec", "zero offset of the ψ angle sensor (truth)", **SMALL_ARCSEC)
    zero_theta_arcsec: float = _p("arcsec", "zero offset of the θ angle sensor (truth)", **SMALL_ARCSEC)
    identifiable_sigma_arcsec: float = _p(
        "arcsec", "an angle is called identifiable when its σ is at most this", 0.0, 1e6, lo_open=True
    )
    identifiable_sigma_um: float = _p(
        "um", "the focal length is called identifiable when its σ is at most this", 0.0, 1e6, lo_open=True
    )
    identifiable_sigma_px: float = _p(
        "px", "the principal point is called identifiable when its σ is at most this", 0.0, 1e6, lo_open=True
    )
    seed: int = _p("1", "seed of the frames' draws, dimensionless", 0, (1 << 31) - 1)


SECTIONS: dict[str, type] = {
    "mounting": Mounting,
    "mirror": Mirror,
    "gimbal": Gimbal,
    "camera": CameraSection,
    "source": Source,
    "effects": Effects,
    "render": Render,
    "sensor": Sensor,
    "sensor_models": SensorModels,
    "campaign": Campaign,
    "budget": Budget,
    "legacy": Legacy,
    "replay": Replay,
    "acceptance": Acceptance,
    "selfcal": Selfcal,
}


def _check_value(key: str, typ: type, spec: Spec, value: Any) -> Any:
    """``value`` coerced to ``typ`` and range-checked, or a :class:`BenchError` naming ``key``."""
    if typ == tuple[str, ...]:
        if (
            not isinstance(value, (list, tuple))
            or not value
            or any(v not in spec.choices for v in value)
            or len(set(value)) != len(value)
        ):
            raise BenchError(f"{key} = {value!r} must be a list of distinct names, each {spec.allowed()}")
        return tuple(value)
    if typ is str:
        if spec.unit == "text" and isinstance(value, (int, datetime.date, datetime.time)):
            value = value.isoformat() if not isinstance(value, int) else str(value)  # TOML's dates, numbers
        if not isinstance(value, str) or (spec.choices and value not in spec.choices):
            raise BenchError(f"{key} = {value!r} is not allowed; allowed: {spec.allowed()}")
        return value
    if typ is bool:
        if isinstance(value, str) and value.lower() in ("yes", "no"):
            return value.lower() == "yes"  # as the tables print booleans
        if not isinstance(value, bool):
            raise BenchError(f"{key} = {value!r} must be true or false (or yes or no)")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BenchError(
            f"{key} = {value!r} must be {'an integer' if typ is int else 'a number'}; "
            f"allowed: {spec.allowed()}"
        )
    if typ is int:
        if isinstance(value, float) and not value.is_integer():
            raise BenchError(f"{key} = {value!r} must be an integer; allowed: {spec.allowed()}")
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise BenchError(f"{key} = {value!r} must be finite; allowed: {spec.allowed()}")
    bad_lo = spec.lo is not None and (value <= spec.lo if spec.lo_open else value < spec.lo)
    bad_hi = spec.hi is not None and (value >= spec.hi if spec.hi_open else value > spec.hi)
    if bad_lo or bad_hi:
        raise BenchError(f"{key} = {value!r} is out of range; allowed: {spec.allowed()}")
    return value


def _build_section(name: str, cls: type, table: dict[str, Any]) -> Any:
    hints = get_type_hints(cls)
    values = {}
    for f in dataclasses.fields(cls):
        spec = f.metadata["spec"]
        if f.name not in table:
            raise BenchError(f"missing key '{name}.{f.name}' ({spec.doc})")
        values[f.name] = _check_value(f"{name}.{f.name}", hints[f.name], spec, table[f.name])
    return cls(**values)


def _overlay(data: dict[str, dict[str, Any]], updates: dict[str, Any], where: str) -> None:
    """Write ``updates`` (section → key → value) into ``data``, refusing unknown names."""
    for name, table in updates.items():
        if name not in data:
            raise BenchError(f"{where}: unknown section [{name}]; sections: {', '.join(data)}")
        if not isinstance(table, dict):
            raise BenchError(f"{where}: [{name}] must be a table of keys; got {table!r}")
        for key, value in table.items():
            if key not in data[name]:
                raise BenchError(
                    f"{where}: unknown key '{name}.{key}'; keys of [{name}]: {', '.join(data[name])}"
                )
            data[name][key] = value


def parse_override(text: str) -> tuple[str, str, Any]:
    """``section.key=value`` → (section, key, value); the value is read as TOML, else as a string."""
    if "=" not in text:
        raise BenchError(f"--set {text!r}: expected section.key=value")
    dotted, raw = (s.strip() for s in text.split("=", 1))
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise BenchError(f"--set {text!r}: the key must be section.key, e.g. camera.focal_length_mm")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return parts[0], parts[1], value


def format_override(key: str, value: Any) -> str:
    """``section.key=value`` text that :func:`parse_override` reads back as ``value`` (the --set form)."""
    return f"{key}={_toml_value(value)}"


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise BenchError(f"cannot read bench file '{path}': {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise BenchError(f"bench file '{path}' is not UTF-8 text") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise BenchError(f"bench file '{path}' is not valid TOML: {e}") from None


@dataclass(frozen=True)
class BenchConfig:
    """A resolved, validated bench, in the user units of its keys."""

    mounting: Mounting
    mirror: Mirror
    gimbal: Gimbal
    camera: CameraSection
    source: Source
    effects: Effects
    render: Render
    sensor: Sensor
    sensor_models: SensorModels
    campaign: Campaign
    budget: Budget
    legacy: Legacy
    replay: Replay
    acceptance: Acceptance
    selfcal: Selfcal
    origin: str = "default"

    # --- serialisation ---------------------------------------------------------------
    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Section → key → value, in the keys' units (a valid bench file's content; lists as lists,
        as JSON and TOML read them back)."""
        return {
            name: {
                k: list(v) if isinstance(v, tuple) else v
                for k, v in dataclasses.asdict(getattr(self, name)).items()
            }
            for name in SECTIONS
        }

    def to_toml(self) -> str:
        """The resolved bench as a TOML file that :func:`load_bench` reads back unchanged."""
        lines = [f"# avubench resolved bench (from {self.origin})"]
        for name, table in self.to_dict().items():
            lines.append(f"\n[{name}]")
            for key, value in table.items():
                lines.append(f"{key} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"

    @staticmethod
    def specs() -> dict[str, dict[str, Spec]]:
        """Section → key → :class:`Spec` (unit, meaning, allowed range)."""
        return {
            name: {f.name: f.metadata["spec"] for f in dataclasses.fields(cls)}
            for name, cls in SECTIONS.items()
        }

    # --- internal SI objects -----------------------------------------------------------
    def geometry(self) -> Geometry:
        """The angles of the chain, rad (truth included)."""
        m, k, g = self.mounting, self.mirror, self.gimbal
        return Geometry(
            nominal_A=m.nominal_A_deg * DEG,
            nominal_h=m.nominal_h_deg * DEG,
            nominal_beta=m.nominal_beta_deg * DEG,
            alpha=m.alpha_arcsec * ARCSEC,
            gamma=m.gamma_arcsec * ARCSEC,
            beta_f=m.beta_f_arcsec * ARCSEC,
            ke_A=k.ke_A_arcsec * ARCSEC,
            ke_h=k.ke_h_arcsec * ARCSEC,
            rho_psi=g.rho_psi_arcsec * ARCSEC,
            rho_theta=g.rho_theta_arcsec * ARCSEC,
        )

    def design_gimbal(self) -> GimbalAngles:
        """The design autocollimation attitude of this bench, rad."""
        return design_attitude(self.geometry())

    def gimbal_angles(self) -> GimbalAngles:
        """The angle-sensor readings this bench uses, rad (design + offsets, or absolute)."""
        return self._readings(self.design_gimbal())

    def _readings(self, design: GimbalAngles) -> GimbalAngles:
        g = self.gimbal
        if g.attitude == "absolute":
            return GimbalAngles(g.phi_deg * DEG, g.psi_deg * DEG, g.theta_deg * DEG)
        return design.offset(
            g.offset_phi_arcsec * ARCSEC,
            g.offset_psi_arcsec * ARCSEC,
            g.offset_theta_arcsec * ARCSEC,
        )

    def camera_model(self) -> Camera:
        """The camera geometry in SI units."""
        c = self.camera
        return Camera(
            focal_length_m=c.focal_length_mm * MM,
            pixel_pitch_m=c.pixel_pitch_um * UM,
            width_px=c.width_px,
            height_px=c.height_px,
            cx_px=(c.width_px - 1) / 2.0 + c.principal_offset_x_px,
            cy_px=(c.height_px - 1) / 2.0 + c.principal_offset_y_px,
            distortion=(
                c.distortion_k1,
                c.distortion_k2,
                c.distortion_p1,
                c.distortion_p2,
                c.distortion_k3,
            ),
            defocus_m=c.defocus_um * UM if self.effects.defocus else 0.0,
        )

    def reticle_m(self) -> tuple[float, float]:
        """Reticle centre in the plane conjugate to the CCD, metres (PZS axes)."""
        return (self.source.reticle_x_um * UM, self.source.reticle_y_um * UM)

    @property
    def wavelength_m(self) -> float:
        """Source wavelength, metres."""
        return self.source.wavelength_nm * NM

    def reticle(self) -> Reticle:
        """The lit reticle in the focal plane, metres."""
        s = self.source
        return Reticle(
            focal_length_m=self.camera.focal_length_mm * MM,
            centre_m=self.reticle_m(),
            shape=s.reticle_shape,
            diameter_m=s.reticle_diameter_um * UM,
            bar_length_m=s.crosshair_length_um * UM,
            bar_width_m=s.crosshair_width_um * UM,
            sigma_m=s.reticle_sigma_um * UM,
        )

    def mirror_spec(self) -> MirrorSpec:
        """The mirror КЭ in SI units (frame O placement, rad angles)."""
        m = self.mirror
        return MirrorSpec(
            shape=m.shape,
            diameter_m=m.diameter_mm * MM,
            distance_m=m.distance_mm * MM,
            offset_x_m=m.offset_x_mm * MM,
            offset_y_m=m.offset_y_mm * MM,
            material=m.material,
            glass_thickness_m=m.glass_thickness_mm * MM,
            glass_ior=m.glass_ior,
            wedge_rad=m.wedge_arcsec * ARCSEC,
            wedge_azimuth_rad=m.wedge_azimuth_deg * DEG,
            figure_power_m=m.figure_power_nm * NM,
            figure_astig_m=m.figure_astig_nm * NM,
            figure_astig_azimuth_rad=m.figure_astig_azimuth_deg * DEG,
        )

    def sensor_spec(self) -> SensorSpec:
        """The CCD as a detector in SI units, with the models switched on in ``[sensor_models]``."""
        s = self.sensor
        return SensorSpec(
            supersample=s.supersample,
            exposure_s=s.exposure_ms * 1e-3,
            quantum_efficiency=s.quantum_efficiency,
            photometry=s.photometry,
            spot_electrons_e=s.spot_electrons_e,
            dark_current_e_per_s=s.dark_current_e_per_s,
            dsnu=s.dsnu_percent / 100.0,
            prnu=s.prnu_percent / 100.0,
            full_well_e=s.full_well_e,
            transfer_s=s.transfer_ms * 1e-3,
            read_noise_e=s.read_noise_e,
            gain_e_per_dn=s.gain_e_per_dn,
            offset_dn=s.offset_dn,
            adc_bits=s.adc_bits,
            hot_pixel_count=s.hot_pixel_count,
            hot_pixel_e_per_s=s.hot_pixel_e_per_s,
            pattern_seed=s.sensor_seed,
            charge_diffusion_m=s.charge_diffusion_um * UM,
            intra_pixel_edge_loss=s.intra_pixel_edge_loss,
            models=frozenset(m for m in SENSOR_MODELS if getattr(self.sensor_models, m)),
        )

    def instrument(self, gimbal: GimbalAngles | None = None) -> Instrument:
        """The whole bench as typed SI objects (:mod:`avubench.optics.instrument`).

        ``gimbal``: the readings (rad) the instrument is read at; default the bench's own.
        """
        fx, c = self.effects, self.camera
        design = self.design_gimbal()
        return Instrument(
            geometry=self.geometry(),
            gimbal=self._readings(design) if gimbal is None else gimbal,
            design_gimbal=design,
            camera=self.camera_model(),
            entrance_pupil_m=c.entrance_pupil_mm * MM,
            source=SourceSpec(
                self.reticle(),
                self.wavelength_m,
                self.source.power_nw * NW,
                self.source.reticle_plane,
                self.source.objective_transmission * self.source.beam_splitter_transmission,
            ),
            mirror=self.mirror_spec(),
            housing=Housing(c.housing_diameter_mm * MM, c.housing_reflectance),
            effects=OpticalEffects(
                fx.vignetting, fx.reflectance, fx.second_surface, fx.figure_error, fx.stray_light
            ),
            sensor=self.sensor_spec(),
        )

    def render_settings(self) -> RenderSettings:
        """The ``[render]`` section as typed settings."""
        r = self.render
        return RenderSettings(
            spp=r.spp,
            sampler=r.sampler,
            full=r.roi == "full",
            roi_margin_px=r.roi_margin_px,
            seed=r.seed,
            max_bounces=r.max_bounces,
            spectral=r.spectral,
            trace=r.trace,
            diffraction_draws=r.diffraction_draws,
            clipped_pupil_min_px=r.clipped_pupil_min_px,
        )

    def render_inputs(self) -> tuple[Instrument, RenderSettings]:
        """``(instrument, render settings)``: what ``render_frame(*bench.render_inputs())`` takes."""
        return self.instrument(), self.render_settings()

    def with_values(self, values: dict[str, Any]) -> BenchConfig:
        """A new bench with typed values set, ``{"section.key": value}``, validated like a file's."""
        data = self.to_dict()
        for dotted, value in values.items():
            section, _, key = dotted.partition(".")
            if not key:
                raise BenchError(f"{dotted!r}: the key must be section.key, e.g. camera.focal_length_mm")
            _overlay(data, {section: {key: value}}, dotted)
        return _from_dict(data, self.origin)

    def with_overrides(self, overrides: list[str]) -> BenchConfig:
        """A new bench with ``section.key=value`` overrides applied and validated."""
        data = self.to_dict()
        for text in overrides:
            section, key, value = parse_override(text)
            _overlay(data, {section: {key: value}}, f"--set {text}")
        return _from_dict(data, self.origin)


def _toml_value(value: Any) -> str:
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _from_dict(data: dict[str, dict[str, Any]], origin: str) -> BenchConfig:
    sections = {name: _build_section(name, cls, data[name]) for name, cls in SECTIONS.items()}
    return BenchConfig(**sections, origin=origin)


def bench_from_toml(text: str, origin: str) -> BenchConfig:
    """A bench from TOML text (as written into a frame's metadata), overlaid on the default."""
    data = _read_toml(DEFAULT_BENCH)
    try:
        _overlay(data, tomllib.loads(text), origin)
    except tomllib.TOMLDecodeError as e:
        raise BenchError(f"{origin}: the bench is not valid TOML: {e}") from None
    try:
        return _from_dict(data, origin)
    except BenchError as e:
        raise BenchError(f"{origin}: {e}") from None


def load_bench(path: str | Path | None = None, overrides: list[str] | None = None) -> BenchConfig:
    """The shipped default, overlaid by the file at ``path`` (if any), then by ``overrides``.

    A user file may hold any subset of the keys; the rest keep their default values.
    Raises :class:`BenchError` (one line, naming the key) on any bad input.
    """
    data = _read_toml(DEFAULT_BENCH)
    origin = "default"
    if path is not None:
        origin = str(path)
        _overlay(data, _read_toml(Path(path)), origin)
    try:
        bench = _from_dict(data, origin)
    except BenchError as e:
        raise BenchError(f"{origin}: {e}") from None
    return bench.with_overrides(list(overrides or []))
