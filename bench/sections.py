"""The instrument's physical sections of a bench, and their conversion to the SI objects of :mod:`optics`.

Each section is a frozen dataclass of keys in the units of their names (``focal_length_mm``), each
declared once with :func:`avubench.bench.schema.param`: default, unit, meaning, range, and the
comment ``default.toml`` prints above it. :class:`InstrumentSections` turns a bench's sections
into :class:`~avubench.optics.instrument.Instrument` (radians, metres) and
:class:`~avubench.scenes.settings.RenderSettings`.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from avubench.bench.schema import BenchError, optional, param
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

if TYPE_CHECKING:
    from avubench.optics.camera import Camera
    from avubench.optics.geometry import Geometry, GimbalAngles
    from avubench.optics.lens.prescription import Prescription
    from avubench.optics.spectrum import Curve, Spectrum

__all__ = [
    "ANGLE_DEG",
    "PHYSICAL_SECTIONS",
    "SMALL_ARCSEC",
    "SWITCHED",
    "THIN",
    "CameraSection",
    "Effects",
    "Gimbal",
    "InstrumentSections",
    "Mirror",
    "Mounting",
    "Render",
    "Sensor",
    "SensorModels",
    "Source",
    "objective_lens",
    "spectrum_curve",
]

ANGLE_DEG = {"lo": -360.0, "hi": 360.0}
#: ``camera.objective``'s value for the ideal thin lens.
THIN = "thin"
SMALL_ARCSEC = {"lo": -36000.0, "hi": 36000.0}  # ±10°: the small deviations of this method
SEED = {"lo": 0, "hi": (1 << 31) - 1}
#: ``source.spectrum``'s values: :data:`avubench.optics.spectrum.KINDS`, written here so that reading
#: a bench loads no numpy (tests/bench/test_spectrum_keys.py holds the two equal).
SPECTRUM_KINDS = ("mono", "gaussian", "table")


def objective_lens(name: str) -> Prescription:
    """The prescription ``camera.objective`` names (a lens file's path or a shipped lens's name), read
    once per file and modification time; :class:`BenchError` in one line where it cannot be read."""
    path = Path(name)
    stamp = path.stat().st_mtime_ns if path.is_file() else None
    return _objective_lens(name, stamp)


@functools.lru_cache(maxsize=16)
def _objective_lens(name: str, stamp: int | None) -> Prescription:
    from avubench.optics.lens.prescription import load_lens  # numpy: only for a prescription

    try:
        return load_lens(name)
    except ValueError as e:
        raise BenchError(f"camera.objective = {name!r}: {e}") from None


def spectrum_curve(key: str, name: str, what: str, at_most: float | None = None) -> Curve:
    """The CSV table ``key`` names (a path; :func:`~avubench.optics.spectrum.read_curve`), read once per
    file and modification time; :class:`BenchError` in one line, naming ``key``, where it cannot be."""
    path = Path(name)
    stamp = path.stat().st_mtime_ns if path.is_file() else None
    return _spectrum_curve(key, name, what, at_most, stamp)


@functools.lru_cache(maxsize=16)
def _spectrum_curve(key: str, name: str, what: str, at_most: float | None, stamp: int | None) -> Curve:
    from avubench.optics.spectrum import SpectrumError, read_curve  # numpy: only for a table

    try:
        return read_curve(name, what, at_most=at_most)
    except SpectrumError as e:
        raise BenchError(f"{key} = {name!r}: {e}") from None


@dataclass(frozen=True)
class Mounting:
    """The ПО on the ГСП: nominal mounting (C_NOM) and the actual deviation (C_FAK, truth)."""

    nominal_A_deg: float = param(
        45.0, "deg", "nominal mounting angle A", **ANGLE_DEG,
        note="Nominal mounting of the ПО on the ГСП (C_NOM = Cy(90° - A)·Cx(h)·Cz(β)).",
    )  # fmt: skip
    nominal_h_deg: float = param(60.0, "deg", "nominal mounting angle h", -90.0, 90.0)
    nominal_beta_deg: float = param(0.0, "deg", "nominal mounting angle β", **ANGLE_DEG)
    alpha_arcsec: float = param(
        60.0, "arcsec", "actual deviation α (truth)", **SMALL_ARCSEC,
        note="Actual deviation from it (C_FAK = Cy(α)·Cx(γ)·Cz(β_f)): the truth the method solves for.",
    )  # fmt: skip
    gamma_arcsec: float = param(-40.0, "arcsec", "actual deviation γ (truth)", **SMALL_ARCSEC)
    beta_f_arcsec: float = param(0.0, "arcsec", "actual roll deviation β_f (truth)", **SMALL_ARCSEC)


@dataclass(frozen=True)
class Mirror:
    """The mirror КЭ on the outer gimbal axis."""

    ke_A_arcsec: float = param(
        45.0, "arcsec", "passport angle A_KE of the mirror normal", **SMALL_ARCSEC,
        note="Passport angles of the КЭ normal about the outer gimbal axis (C_KE = Cx(h_KE)·Cy(A_KE)).",
    )  # fmt: skip
    ke_h_arcsec: float = param(-30.0, "arcsec", "passport angle h_KE of the mirror normal", **SMALL_ARCSEC)
    shape: str = param(
        "disk", "", "clear-aperture shape: a disk of diameter_mm, or a square of side diameter_mm",
        choices=("disk", "square"),
        note="Clear aperture and placement: centre on the outer axis Z_o at distance_mm, offset in X_o, Y_o.",
    )  # fmt: skip
    diameter_mm: float = param(
        40.0, "mm", "clear aperture diameter (side, for a square)", 0.0, 1000.0, lo_open=True
    )
    distance_mm: float = param(
        250.0, "mm", "distance of the mirror centre along the outer axis Z_o", 0.0, 1e5, lo_open=True
    )
    offset_x_mm: float = param(0.0, "mm", "mirror centre offset along X_o from the outer axis", -1e4, 1e4)
    offset_y_mm: float = param(0.0, "mm", "mirror centre offset along Y_o from the outer axis", -1e4, 1e4)
    material: str = param(
        "Al", "", "reflective coating (effects.reflectance)", choices=("Al", "Ag", "Au", "Cu", "Cr"),
        note="Aluminium coating (effects.reflectance).",
    )  # fmt: skip
    glass_thickness_mm: float = param(
        6.0, "mm", "second-surface mirror: glass thickness at the centre", 0.0, 100.0, lo_open=True,
        note="Second-surface variant (effects.second_surface): N-BK7 at 650 nm, 1′ wedge.",
    )  # fmt: skip
    glass_ior: float = param(
        1.5145, "1", "second-surface mirror: glass refractive index, dimensionless", 1.0, 4.0, lo_open=True
    )
    wedge_arcsec: float = param(
        60.0, "arcsec", "second-surface mirror: wedge between front and back faces", 0.0, 36000.0
    )
    wedge_azimuth_deg: float = param(
        0.0, "deg", "second-surface mirror: direction of the wedge's thick end", **ANGLE_DEG
    )
    figure_power_nm: float = param(
        65.0, "nm", "surface-figure error: power (sag at the aperture edge)", -1e5, 1e5,
        note="Surface-figure error (effects.figure_error): λ/10 of power and λ/20 of astigmatism at 650 nm.",
    )  # fmt: skip
    figure_astig_nm: float = param(
        32.5, "nm", "surface-figure error: astigmatism (sag amplitude at the edge)", -1e5, 1e5
    )
    figure_astig_azimuth_deg: float = param(
        30.0, "deg", "surface-figure error: astigmatism axis azimuth", **ANGLE_DEG
    )

    def spec(self) -> MirrorSpec:
        """The mirror КЭ in SI units (frame O placement, rad angles)."""
        return MirrorSpec(
            shape=self.shape,
            diameter_m=self.diameter_mm * MM,
            distance_m=self.distance_mm * MM,
            offset_x_m=self.offset_x_mm * MM,
            offset_y_m=self.offset_y_mm * MM,
            material=self.material,
            glass_thickness_m=self.glass_thickness_mm * MM,
            glass_ior=self.glass_ior,
            wedge_rad=self.wedge_arcsec * ARCSEC,
            wedge_azimuth_rad=self.wedge_azimuth_deg * DEG,
            figure_power_m=self.figure_power_nm * NM,
            figure_astig_m=self.figure_astig_nm * NM,
            figure_astig_azimuth_rad=self.figure_astig_azimuth_deg * DEG,
        )


@dataclass(frozen=True)
class Gimbal:
    """The gimbal suspension: ring-bore errors and the angle-sensor readings used."""

    rho_psi_arcsec: float = param(
        10.0, "arcsec", "intermediate-ring bore non-perpendicularity ρψ", -600, 600,
        note="Bore non-perpendicularities of the intermediate and outer rings.",
    )  # fmt: skip
    rho_theta_arcsec: float = param(-8.0, "arcsec", "outer-ring bore non-perpendicularity ρθ", -600, 600)
    attitude: str = param(
        "design", "", "which readings: design attitude + offsets, or absolute",
        choices=("design", "absolute"),
        note='"design": the design autocollimation attitude plus the offsets below; "absolute": the '
        "angle-sensor readings phi_deg, psi_deg, theta_deg.",
    )  # fmt: skip
    offset_phi_arcsec: float = param(0.0, "arcsec", "φ offset from the design attitude", **SMALL_ARCSEC)
    offset_psi_arcsec: float = param(0.0, "arcsec", "ψ offset from the design attitude", **SMALL_ARCSEC)
    offset_theta_arcsec: float = param(0.0, "arcsec", "θ offset from the design attitude", **SMALL_ARCSEC)
    phi_deg: float = param(0.0, "deg", "φ reading (attitude = 'absolute')", **ANGLE_DEG)
    psi_deg: float = param(0.0, "deg", "ψ reading (attitude = 'absolute')", **ANGLE_DEG)
    theta_deg: float = param(0.0, "deg", "θ reading (attitude = 'absolute')", **ANGLE_DEG)


@dataclass(frozen=True)
class CameraSection:
    """Objective and CCD of the ПО."""

    objective: str = param(
        "thin", "text",
        "the objective: an ideal thin lens, or a lens prescription traced surface by surface",
        described='"thin", a lens file (.toml or Zemax .zmx) or a shipped lens\'s name (avubench lens list)',
        note='"thin": an ideal thin lens of focal_length_mm and entrance_pupil_mm. A lens file\'s path or a '
        "shipped lens's name (`avubench lens list`): that prescription, traced surface by surface; "
        "focal_length_mm and entrance_pupil_mm are then its EFL and entrance pupil at "
        "source.wavelength_nm (derived: leave them out), the CCD at its back focal distance plus "
        "defocus_um (docs/LENS.md).",
    )  # fmt: skip
    focal_length_mm: float = param(
        50.0, "mm", "objective focal length f", 0.0, 1e4, lo_open=True,
        note="1024 × 1024 frame-transfer CCD with 13 µm pixels behind a 50 mm f/2 objective: 53.6″ per "
        "pixel, 15.2° field.",
    )  # fmt: skip
    entrance_pupil_mm: float = param(25.0, "mm", "entrance-pupil diameter", 0.0, 1e3, lo_open=True)
    pixel_pitch_um: float = param(13.0, "um", "pixel pitch (square pixels)", 0.0, 1e3, lo_open=True)
    width_px: int = param(1024, "px", "CCD columns W", 2, 65536)
    height_px: int = param(1024, "px", "CCD rows H", 2, 65536)
    housing_diameter_mm: float = param(
        60.0, "mm", "outer diameter of the housing's front face around the pupil (effects.stray_light)",
        0.0, 1e4,
        note="The housing's front face around the pupil (effects.stray_light): black anodised, 5 %.",
    )  # fmt: skip
    housing_reflectance: float = param(
        0.05, "1", "diffuse (Lambertian) reflectance of the housing's front face, dimensionless", 0.0, 1.0
    )
    defocus_um: float = param(
        25.0, "um", "CCD defocus: CCD distance from the lens minus f (effects.defocus)", -1e4, 1e4,
        note="CCD behind the focal plane by defocus_um (effects.defocus), spreading the spot as star "
        "sensors do: a blur disk of D·δ/f = 12.5 µm across.",
    )  # fmt: skip
    principal_offset_x_px: float = param(
        0.0, "px", "principal point minus (W-1)/2", -1e5, 1e5,
        note="Principal point, as an offset from the array centre ((W-1)/2, (H-1)/2).",
    )  # fmt: skip
    principal_offset_y_px: float = param(0.0, "px", "principal point minus (H-1)/2", -1e5, 1e5)
    distortion_k1: float = param(
        0.0, "1", "OpenCV radial k1, dimensionless", -10.0, 10.0,
        note="OpenCV distortion coefficients (k1, k2, p1, p2, k3), dimensionless; all 0 = none.",
    )  # fmt: skip
    distortion_k2: float = param(0.0, "1", "OpenCV radial k2, dimensionless", -10.0, 10.0)
    distortion_p1: float = param(0.0, "1", "OpenCV tangential p1, dimensionless", -1.0, 1.0)
    distortion_p2: float = param(0.0, "1", "OpenCV tangential p2, dimensionless", -1.0, 1.0)
    distortion_k3: float = param(0.0, "1", "OpenCV radial k3, dimensionless", -10.0, 10.0)

    def prescription(self) -> Prescription | None:
        """The objective's prescription (:func:`objective_lens`), or None for the thin lens."""
        return None if self.objective == THIN else objective_lens(self.objective)

    def model(self, defocus: bool) -> Camera:
        """The camera geometry in SI units; ``defocus``: whether ``defocus_um`` applies (effects.defocus)."""
        from avubench.optics.camera import Camera  # numpy: only once the bench is built into SI objects

        return Camera(
            focal_length_m=self.focal_length_mm * MM,
            pixel_pitch_m=self.pixel_pitch_um * UM,
            width_px=self.width_px,
            height_px=self.height_px,
            cx_px=(self.width_px - 1) / 2.0 + self.principal_offset_x_px,
            cy_px=(self.height_px - 1) / 2.0 + self.principal_offset_y_px,
            distortion=(
                self.distortion_k1,
                self.distortion_k2,
                self.distortion_p1,
                self.distortion_p2,
                self.distortion_k3,
            ),
            defocus_m=self.defocus_um * UM if defocus else 0.0,
        )


@dataclass(frozen=True)
class Source:
    """The built-in source: a reticle in the plane conjugate to the CCD."""

    reticle_x_um: float = param(
        0.0, "um", "reticle centre X in the conjugate plane (PZS axes)", -1e5, 1e5,
        note="The built-in source: a lit pinhole in the plane conjugate to the CCD.",
    )  # fmt: skip
    reticle_y_um: float = param(0.0, "um", "reticle centre Y in the conjugate plane (PZS axes)", -1e5, 1e5)
    reticle_shape: str = param(
        "pinhole", "", "the lit reticle: a pinhole, a cross-hair, or a Gaussian diffuser spot",
        choices=("pinhole", "crosshair", "gaussian"),
    )  # fmt: skip
    reticle_diameter_um: float = param(30.0, "um", "pinhole diameter", 0.0, 1e4, lo_open=True)
    crosshair_length_um: float = param(120.0, "um", "cross-hair: length of each bar", 0.0, 1e5, lo_open=True)
    crosshair_width_um: float = param(10.0, "um", "cross-hair: width of each bar", 0.0, 1e4, lo_open=True)
    reticle_sigma_um: float = param(
        10.0, "um", "Gaussian spot: standard deviation of its profile", 0.0, 1e4, lo_open=True
    )
    wavelength_nm: float = param(
        650.0, "nm", "source wavelength (spectrum = 'mono'), the Gaussian's centre, the design wavelength",
        200.0, 2000.0,
    )  # fmt: skip
    spectrum: str = param(
        "mono", "", "the source's spectrum: one line at wavelength_nm, a Gaussian about it, or a CSV table",
        choices=SPECTRUM_KINDS,
        note='"mono": one line at wavelength_nm. "gaussian": a Gaussian line about wavelength_nm of '
        'fwhm_nm. "table": the relative power of spectrum_csv. Each traced path draws its own wavelength '
        "from it: the diffraction's scale and a prescription's glass indices follow it; the lens's "
        "figures stay those at wavelength_nm (docs/RENDER.md).",
    )  # fmt: skip
    fwhm_nm: float = param(
        20.0, "nm", "Gaussian spectrum (spectrum = 'gaussian'): full width at half maximum", 0.0, 500.0,
        lo_open=True,
    )  # fmt: skip
    spectrum_csv: str | None = optional(
        "text", "table spectrum (spectrum = 'table'): a CSV of rows 'nm, relative_power'",
        absent="the shipped typical red LED (optics/data/spectra/red-led.csv)",
        described="a CSV file's path (rows 'nm, relative_power', a header allowed)",
    )  # fmt: skip
    power_nw: float = param(
        0.01, "nW", "beam power leaving the entrance pupil", 0.0, 1e9, lo_open=True,
        note="10 pW leave the pupil: with the [sensor] defaults, about 2.6e5 e⁻ in the spot.",
    )  # fmt: skip
    reticle_plane: str = param(
        "focal", "",
        "where the reticle sits: the true focal plane (the return defocused like a star) or "
        "conjugate to the CCD through the lens, the mirror and back (the return sharp)",
        choices=("focal", "ccd_conjugate"),
        note='"focal": the reticle in the true focal plane, the beam collimated, the return as defocused '
        'as a star (vignetting moves its centroid). "ccd_conjugate": the reticle where the lens, the '
        "mirror and the lens again image it onto the CCD (about f − δ), the return sharp.",
    )  # fmt: skip
    objective_transmission: float = param(
        1.0, "1", "objective's transmission on the way back to the CCD, dimensionless", 0.0, 1.0,
        note="Transmission on the way back, objective and beam splitter (their product scales the "
        "return). power_nw is what leaves the pupil, the way out already in it: 1 keeps the default "
        "spot's electrons; a real head's 50 % splitter and 95 % objective would be 0.5 and 0.95.",
    )  # fmt: skip
    beam_splitter_transmission: float = param(
        1.0, "1", "beam splitter's transmission (or reflectance) towards the CCD, dimensionless", 0.0, 1.0
    )

    def reticle(self, focal_length_mm: float) -> Reticle:
        """The lit reticle in the focal plane of an objective of ``focal_length_mm``, metres."""
        return Reticle(
            focal_length_m=focal_length_mm * MM,
            centre_m=(self.reticle_x_um * UM, self.reticle_y_um * UM),
            shape=self.reticle_shape,
            diameter_m=self.reticle_diameter_um * UM,
            bar_length_m=self.crosshair_length_um * UM,
            bar_width_m=self.crosshair_width_um * UM,
            sigma_m=self.reticle_sigma_um * UM,
        )

    def spectrum_table(self) -> str | None:
        """The CSV file a ``"table"`` spectrum reads (:attr:`spectrum_csv`, else the shipped red
        LED's path), None for a line or a Gaussian."""
        if self.spectrum != "table":
            return None
        if self.spectrum_csv is not None:
            return self.spectrum_csv
        from avubench.optics.spectrum import shipped_spectrum

        return str(shipped_spectrum())

    def spectral_power(self) -> Spectrum:
        """The spectrum :attr:`spectrum` names (nm); :class:`BenchError` in one line where it cannot be."""
        from avubench.optics.spectrum import Spectrum, SpectrumError

        table = None
        name = self.spectrum_table()
        if name is not None:
            table = spectrum_curve("source.spectrum_csv", name, "relative power")
        fwhm = self.fwhm_nm if self.spectrum == "gaussian" else 0.0
        try:
            return Spectrum(self.spectrum, self.wavelength_nm, fwhm, table)
        except SpectrumError as e:
            raise BenchError(f"source.spectrum = {self.spectrum!r}: {e}") from None


@dataclass(frozen=True)
class Effects:
    """Optical effects of the render, each on or off (parameters in their sections)."""

    defocus: bool = param(True, "bool", "CCD defocus by camera.defocus_um")
    vignetting: bool = param(
        True, "bool", "beam clipped by the mirror aperture and by the entrance pupil on return"
    )
    reflectance: bool = param(True, "bool", "mirror reflectance of mirror.material (off: a perfect mirror)")
    second_surface: bool = param(
        False, "bool", "glass second-surface mirror with wedge and front-surface ghost"
    )
    figure_error: bool = param(
        False, "bool", "mirror surface-figure error: mirror.figure_power_nm, figure_astig_nm"
    )
    stray_light: bool = param(False, "bool", "stray light scattered by the housing around the entrance pupil")


@dataclass(frozen=True)
class Render:
    """How frames are rendered; :meth:`settings` is what the renderer takes."""

    spp: int = param(
        8464, "1", "samples per pixel, dimensionless (orthogonal: rounded up to a prime²)", 1, 1 << 20,
        note="Samples per CCD pixel: 23² for each of the 4 × 4 finer pixels that diffraction renders. "
        "Render noise of the spot's centroid below 0.002 px in under 0.2 s (benchmarks/render.py).",
    )  # fmt: skip
    sampler: str = param(
        "orthogonal", "", "Mitsuba sampler",
        choices=("orthogonal", "multijitter", "ldsampler", "stratified", "independent"),
    )  # fmt: skip
    roi: str = param(
        "auto", "", "render a region around the predicted spot, or the full frame", choices=("auto", "full")
    )
    roi_margin_px: int = param(3, "px", "ROI margin beyond the spot's geometric extent", 0, 4096)
    seed: int = param(1, "1", "seed of the frame's sampler, dimensionless", **SEED)
    max_bounces: int = param(8, "1", "longest light path, in surface interactions, dimensionless", 1, 64)
    spectral: bool = param(False, "bool", "use a spectral variant, monochromatic at source.wavelength_nm")
    trace: str = param(
        "footprint", "",
        "footprint: trace only the pixels the spots can light, per-sample diffraction; "
        "roi: the region-of-interest path (every ROI pixel, max_bounces, truncated Airy kernel)",
        choices=("footprint", "roi"),
        note='"footprint": trace only the pixels the spots can light and the bounces the scene needs (one '
        'for a first-surface mirror), diffraction drawn per sample; "roi": the region-of-interest path.',
    )  # fmt: skip
    diffraction_draws: int = param(
        1 << 19, "1", "fewest draws of the Airy pattern in a frame (footprint path), dimensionless",
        1024, 1 << 26,
        note="Fewest draws of the Airy pattern a frame takes (2¹⁹): its centroid is exact, but a sharp "
        "spot's second moments scatter by 1–3 % from seed to seed at this count, as 1/√draws "
        "(docs/RENDER.md).",
    )  # fmt: skip
    clipped_pupil_min_px: float = param(
        0.001, "px",
        "draw the clipped pupil's own far field where the clipping's lost share × λz_i/(D·p) exceeds "
        "this (footprint path; 0: wherever anything is clipped)",
        0.0, 1e3,
        note="Where vignetting clips the return, its light diffracts by the lit part of the pupil: the "
        "draws come from that part's own far field when the share lost × λz_i/(D·p) exceeds this (px), "
        "from the full pupil's Airy pattern below it (default f/2: a tenth of a pixel per unit, so "
        "above 1 %).",
    )  # fmt: skip

    def settings(self) -> RenderSettings:
        """The section as the renderer's typed settings: the same keys, ``roi`` as ``full``."""
        values = dataclasses.asdict(self)
        return RenderSettings(full=values.pop("roi") == "full", **values)


@dataclass(frozen=True)
class Sensor:
    """The CCD as a detector: photometry and the parameters of each model of [sensor_models]."""

    supersample: int = param(
        4, "1", "diffraction: render pixels split k × k, dimensionless", 1, 16,
        note="A back-illuminated frame-transfer CCD of the CCD47-20 class (docs/BENCH.md).",
    )  # fmt: skip
    exposure_ms: float = param(10.0, "ms", "exposure (integration) time", 0.0, 1e6, lo_open=True)
    quantum_efficiency: float = param(
        0.9, "1", "quantum efficiency at the source wavelength, dimensionless", 0.0, 1.0
    )
    quantum_efficiency_csv: str | None = optional(
        "text", "quantum efficiency curve: a CSV of rows 'nm, QE' (0–1), used instead of quantum_efficiency",
        absent="quantum_efficiency at every wavelength",
        described="a CSV file's path (rows 'nm, QE', QE 0–1, a header allowed)",
    )  # fmt: skip
    photometry: str = param(
        "power", "", "signal from the source power, or the spot scaled to spot_electrons",
        choices=("power", "electrons"),
    )  # fmt: skip
    spot_electrons_e: float = param(
        250000.0, "e", "photo-electrons in the spot (photometry = 'electrons')", 0.0, 1e12
    )
    dark_current_e_per_s: float = param(20.0, "e/s", "mean dark current per pixel", 0.0, 1e9)
    dsnu_percent: float = param(
        10.0, "%", "dark signal non-uniformity: σ of the pixels' dark current", 0.0, 1000.0
    )
    prnu_percent: float = param(1.0, "%", "photo-response non-uniformity: σ of the pixels' gain", 0.0, 100.0)
    full_well_e: float = param(
        100000.0, "e", "full-well capacity; the excess blooms along the column", 0.0, 1e9, lo_open=True
    )
    transfer_ms: float = param(0.5, "ms", "frame-transfer time: the image crosses the array lit", 0.0, 1e6)
    read_noise_e: float = param(5.0, "e", "read noise, σ", 0.0, 1e6)
    gain_e_per_dn: float = param(2.0, "e/DN", "conversion gain", 0.0, 1e6, lo_open=True)
    offset_dn: float = param(500.0, "DN", "bias offset", 0.0, 1e9)
    adc_bits: int = param(16, "bits", "ADC resolution", 1, 16)
    hot_pixel_count: int = param(10, "1", "number of hot pixels, dimensionless", 0, 1 << 24)
    hot_pixel_e_per_s: float = param(20000.0, "e/s", "dark current of a hot pixel", 0.0, 1e12)
    sensor_seed: int = param(
        7, "1", "seed of the fixed patterns (DSNU, PRNU, hot pixels), dimensionless", **SEED
    )
    charge_diffusion_um: float = param(
        3.0, "um", "charge diffusion: σ of its Gaussian kernel", 0.0, 1e3,
        note="Charge diffusion: σ of the Gaussian spread of the collected charge "
        "(sensor_models.charge_diffusion).",
    )  # fmt: skip
    intra_pixel_edge_loss: float = param(
        0.1, "1", "intra-pixel response: sensitivity lost at a pixel's edge, dimensionless", 0.0, 1.0,
        hi_open=True,
        note="Intra-pixel response: the sensitivity at a pixel's edge is 1 − this of its centre's, a "
        "parabola across each axis, mean 1 (sensor_models.intra_pixel).",
    )  # fmt: skip

    def quantum_efficiency_curve(self) -> Curve | None:
        """The QE curve :attr:`quantum_efficiency_csv` names (None where it is absent)."""
        if self.quantum_efficiency_csv is None:
            return None
        return spectrum_curve(
            "sensor.quantum_efficiency_csv", self.quantum_efficiency_csv, "quantum efficiency", at_most=1.0
        )

    def spec(self, models: SensorModels) -> SensorSpec:
        """The CCD as a detector in SI units, with the ``models`` switched on."""
        return SensorSpec(
            supersample=self.supersample,
            exposure_s=self.exposure_ms * 1e-3,
            quantum_efficiency=self.quantum_efficiency,
            quantum_efficiency_curve=self.quantum_efficiency_curve(),
            photometry=self.photometry,
            spot_electrons_e=self.spot_electrons_e,
            dark_current_e_per_s=self.dark_current_e_per_s,
            dsnu=self.dsnu_percent / 100.0,
            prnu=self.prnu_percent / 100.0,
            full_well_e=self.full_well_e,
            transfer_s=self.transfer_ms * 1e-3,
            read_noise_e=self.read_noise_e,
            gain_e_per_dn=self.gain_e_per_dn,
            offset_dn=self.offset_dn,
            adc_bits=self.adc_bits,
            hot_pixel_count=self.hot_pixel_count,
            hot_pixel_e_per_s=self.hot_pixel_e_per_s,
            pattern_seed=self.sensor_seed,
            charge_diffusion_m=self.charge_diffusion_um * UM,
            intra_pixel_edge_loss=self.intra_pixel_edge_loss,
            models=frozenset(m for m in SENSOR_MODELS if getattr(models, m)),
        )


@dataclass(frozen=True)
class SensorModels:
    """The detector's models, each on or off (:mod:`avubench.scenes.detector` says in which order
    physics applies them; the new ones come last here, so that each keeps its random stream)."""

    diffraction: bool = param(
        True, "bool", "Airy diffraction of the circular pupil (render supersampled, then binned)"
    )
    shot_noise: bool = param(True, "bool", "photon shot noise (Poisson)")
    dark_current: bool = param(True, "bool", "dark current with its DSNU, and its shot noise")
    prnu: bool = param(True, "bool", "photo-response non-uniformity")
    full_well: bool = param(True, "bool", "full well, with blooming along columns")
    smear: bool = param(True, "bool", "frame-transfer smear")
    read_noise: bool = param(True, "bool", "read noise")
    adc: bool = param(True, "bool", "gain, offset and ADC quantisation (off: DN = electrons)")
    hot_pixels: bool = param(True, "bool", "hot pixels")
    charge_diffusion: bool = param(
        False, "bool", "charge diffusion: a Gaussian blur of the collected charge",
        note="Off by default (the frames of earlier versions stay as they were): switch on to study them.",
    )  # fmt: skip
    intra_pixel: bool = param(
        False, "bool", "intra-pixel response: sensitivity falling towards each pixel's edges"
    )


#: Each on/off switch and the parameters it applies (``bench show`` lists them together; the file
#: keeps each key in its own section).
SWITCHED: dict[str, tuple[str, ...]] = {
    "effects.defocus": ("camera.defocus_um",),
    "effects.reflectance": ("mirror.material",),
    "effects.second_surface": (
        "mirror.glass_thickness_mm",
        "mirror.glass_ior",
        "mirror.wedge_arcsec",
        "mirror.wedge_azimuth_deg",
    ),
    "effects.figure_error": (
        "mirror.figure_power_nm",
        "mirror.figure_astig_nm",
        "mirror.figure_astig_azimuth_deg",
    ),
    "effects.stray_light": ("camera.housing_diameter_mm", "camera.housing_reflectance"),
    "sensor_models.diffraction": ("sensor.supersample",),
    "sensor_models.dark_current": ("sensor.dark_current_e_per_s", "sensor.dsnu_percent"),
    "sensor_models.prnu": ("sensor.prnu_percent",),
    "sensor_models.full_well": ("sensor.full_well_e",),
    "sensor_models.smear": ("sensor.transfer_ms",),
    "sensor_models.read_noise": ("sensor.read_noise_e",),
    "sensor_models.adc": ("sensor.gain_e_per_dn", "sensor.offset_dn", "sensor.adc_bits"),
    "sensor_models.hot_pixels": ("sensor.hot_pixel_count", "sensor.hot_pixel_e_per_s"),
    "sensor_models.charge_diffusion": ("sensor.charge_diffusion_um",),
    "sensor_models.intra_pixel": ("sensor.intra_pixel_edge_loss",),
}

#: The physical sections of a bench, in file order: name → section class.
PHYSICAL_SECTIONS: dict[str, type] = {
    "mounting": Mounting,
    "mirror": Mirror,
    "gimbal": Gimbal,
    "camera": CameraSection,
    "source": Source,
    "effects": Effects,
    "render": Render,
    "sensor": Sensor,
    "sensor_models": SensorModels,
}


class InstrumentSections:
    """The conversions of a bench's physical sections to the SI objects (radians, metres).

    A base of :class:`avubench.bench.config.Bench`, which holds the sections.
    """

    mounting: Mounting
    mirror: Mirror
    gimbal: Gimbal
    camera: CameraSection
    source: Source
    effects: Effects
    render: Render
    sensor: Sensor
    sensor_models: SensorModels

    def geometry(self) -> Geometry:
        """The angles of the chain, rad (truth included)."""
        from avubench.optics.geometry import Geometry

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
        from avubench.optics.geometry import design_attitude

        return design_attitude(self.geometry())

    def gimbal_angles(self) -> GimbalAngles:
        """The angle-sensor readings this bench uses, rad (design + offsets, or absolute)."""
        return self._readings(self.design_gimbal())

    def _readings(self, design: GimbalAngles) -> GimbalAngles:
        from avubench.optics.geometry import GimbalAngles

        g = self.gimbal
        if g.attitude == "absolute":
            return GimbalAngles(g.phi_deg * DEG, g.psi_deg * DEG, g.theta_deg * DEG)
        return design.offset(
            g.offset_phi_arcsec * ARCSEC,
            g.offset_psi_arcsec * ARCSEC,
            g.offset_theta_arcsec * ARCSEC,
        )

    def camera_model(self) -> Camera:
        """The camera geometry in SI units (the defocus where ``effects.defocus``)."""
        return self.camera.model(self.effects.defocus)

    def reticle_m(self) -> tuple[float, float]:
        """Reticle centre in the plane conjugate to the CCD, metres (PZS axes)."""
        return (self.source.reticle_x_um * UM, self.source.reticle_y_um * UM)

    @property
    def wavelength_m(self) -> float:
        """Source wavelength, metres."""
        return self.source.wavelength_nm * NM

    def reticle(self) -> Reticle:
        """The lit reticle in the focal plane, metres."""
        return self.source.reticle(self.camera.focal_length_mm)

    def mirror_spec(self) -> MirrorSpec:
        """The mirror КЭ in SI units (frame O placement, rad angles)."""
        return self.mirror.spec()

    def sensor_spec(self) -> SensorSpec:
        """The CCD as a detector in SI units, with the models switched on in ``[sensor_models]``."""
        return self.sensor.spec(self.sensor_models)

    def instrument(self, gimbal: GimbalAngles | None = None) -> Instrument:
        """The whole bench as typed SI objects (:mod:`avubench.optics.instrument`).

        ``gimbal``: the readings (rad) the instrument is read at; default the bench's own.
        """
        fx, c, s = self.effects, self.camera, self.source
        design = self.design_gimbal()
        return Instrument(
            geometry=self.geometry(),
            gimbal=self._readings(design) if gimbal is None else gimbal,
            design_gimbal=design,
            camera=self.camera_model(),
            entrance_pupil_m=c.entrance_pupil_mm * MM,
            objective=c.prescription(),
            source=SourceSpec(
                self.reticle(),
                self.wavelength_m,
                s.power_nw * NW,
                s.reticle_plane,
                s.objective_transmission * s.beam_splitter_transmission,
                None if s.spectrum == "mono" else s.spectral_power(),
            ),
            mirror=self.mirror_spec(),
            housing=Housing(c.housing_diameter_mm * MM, c.housing_reflectance),
            effects=OpticalEffects(
                fx.vignetting, fx.reflectance, fx.second_surface, fx.figure_error, fx.stray_light
            ),
            sensor=self.sensor_spec(),
        )

    def render_settings(self) -> RenderSettings:
        """The ``[render]`` section as typed settings (:meth:`Render.settings`)."""
        return self.render.settings()

    def render_inputs(self) -> tuple[Instrument, RenderSettings]:
        """``(instrument, render settings)``: what ``render_frame(*bench.render_inputs())`` takes."""
        return self.instrument(), self.render_settings()
