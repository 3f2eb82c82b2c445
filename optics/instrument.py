"""The instrument as typed SI objects: what the render, the detector and the pipeline read.

The bench file (:mod:`avubench.bench.config`) is the user's description, in the units of its
keys (mm, µm, arcsec, nW, %); :meth:`BenchConfig.instrument` converts it once into an
:class:`Instrument` made of these frozen dataclasses, in radians, metres, seconds, watts and
plain fractions. The lower layers (``optics``, ``scenes``, ``pipeline``) take these objects and
never the bench file, so the bench model can change without touching them.

Frames: the gimbal readings are the angle sensors' φ, ψ, θ (rad); mirror placements are in
frame O, the reticle in the focal plane in PZS axes (METHOD.md §2, §7).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # annotations only: the bench's configuration imports this module without numpy
    from avubench.optics.camera import Camera
    from avubench.optics.geometry import Geometry, GimbalAngles
    from avubench.optics.lens.prescription import Prescription
    from avubench.optics.reticle import Reticle
    from avubench.optics.spectrum import Curve, Spectrum

__all__ = [
    "SENSOR_MODELS",
    "Housing",
    "Instrument",
    "MirrorSpec",
    "OpticalEffects",
    "SensorSpec",
    "SourceSpec",
]

#: The detector's models; each one's index seeds its random streams, so new ones go last (the
#: order physics applies them is :mod:`avubench.scenes.detector`'s docstring's).
SENSOR_MODELS = (
    "diffraction",
    "shot_noise",
    "dark_current",
    "prnu",
    "full_well",
    "smear",
    "read_noise",
    "adc",
    "hot_pixels",
    "charge_diffusion",
    "intra_pixel",
)


@dataclass(frozen=True)
class SourceSpec:
    """The built-in source: its lit reticle (metres), wavelength (m), beam power (W) leaving the pupil.

    ``reticle_plane``: ``"focal"``, the reticle in the objective's focal plane (a collimated
    beam); ``"ccd_conjugate"``, where the objective, the mirror and the objective again image
    it onto the CCD (:func:`avubench.optics.thinlens.conjugate_reticle_distance`).
    ``return_transmission``: the objective's and the beam splitter's transmission on the way
    back (0–1; ``power_W`` leaves the pupil, the way out is in it already).
    ``spectrum``: its relative spectral power (:class:`~avubench.optics.spectrum.Spectrum`, nm), or
    None for one line at ``wavelength_m``; ``wavelength_m`` is the design wavelength either way.
    """

    reticle: Reticle
    wavelength_m: float
    power_W: float
    reticle_plane: str = "focal"
    return_transmission: float = 1.0
    spectrum: Spectrum | None = None

    @property
    def spectral_power(self) -> Spectrum:
        """:attr:`spectrum`, or the single line at :attr:`wavelength_nm` where it is None."""
        from avubench.optics.spectrum import Spectrum  # numpy: only where a spectrum is asked for

        return self.spectrum if self.spectrum is not None else Spectrum.mono(self.wavelength_nm)

    @property
    def wavelength_nm(self) -> float:
        """Wavelength in nanometres (the coating tables' argument)."""
        return self.wavelength_m / 1e-9


@dataclass(frozen=True)
class MirrorSpec:
    """The mirror КЭ: clear aperture, placement in frame O, coating, glass and figure (SI, rad).

    ``shape`` is ``"disk"`` (diameter ``diameter_m``) or ``"square"`` (side ``diameter_m``); its
    centre sits at ``(offset_x_m, offset_y_m, distance_m)`` in frame O. ``material`` names the
    coating (:mod:`avubench.scenes.materials`). The glass, wedge and figure describe a
    second-surface mirror and a surface-figure error; :class:`OpticalEffects` says whether they act.
    """

    shape: str
    diameter_m: float
    distance_m: float
    offset_x_m: float
    offset_y_m: float
    material: str
    glass_thickness_m: float
    glass_ior: float
    wedge_rad: float
    wedge_azimuth_rad: float
    figure_power_m: float
    figure_astig_m: float
    figure_astig_azimuth_rad: float


@dataclass(frozen=True)
class Housing:
    """The housing's front face about the entrance pupil: outer diameter (m), Lambertian reflectance."""

    diameter_m: float
    reflectance: float


@dataclass(frozen=True)
class OpticalEffects:
    """The render's optical effects, each on or off (defocus is in :attr:`Camera.defocus_m`)."""

    vignetting: bool
    reflectance: bool
    second_surface: bool
    figure_error: bool
    stray_light: bool


@dataclass(frozen=True)
class SensorSpec:
    """The CCD as a detector, SI: photometry, noise, well, read-out; ``models`` are those switched on.

    Times in seconds, charges in electrons, ``dsnu`` and ``prnu`` relative σ (fractions),
    ``gain_e_per_dn`` e⁻/DN, ``offset_dn`` DN. ``pattern_seed`` seeds the fixed patterns (DSNU,
    PRNU, hot pixels). ``supersample`` splits render pixels k × k for diffraction.
    ``charge_diffusion_m``: σ (m) of the charge's Gaussian spread; ``intra_pixel_edge_loss``:
    the share of the sensitivity lost at a pixel's edge (:mod:`avubench.scenes.detector`).
    ``quantum_efficiency_curve``: QE (0–1) against wavelength (nm), used instead of the scalar
    ``quantum_efficiency`` where given.
    """

    supersample: int
    exposure_s: float
    quantum_efficiency: float
    photometry: str
    spot_electrons_e: float
    dark_current_e_per_s: float
    dsnu: float
    prnu: float
    full_well_e: float
    transfer_s: float
    read_noise_e: float
    gain_e_per_dn: float
    offset_dn: float
    adc_bits: int
    hot_pixel_count: int
    hot_pixel_e_per_s: float
    pattern_seed: int
    models: frozenset[str]
    charge_diffusion_m: float = 0.0
    intra_pixel_edge_loss: float = 0.0
    quantum_efficiency_curve: Curve | None = None

    def quantum_efficiency_at(self, wavelength_nm: Any) -> Any:
        """QE (0–1) at ``wavelength_nm`` (nm, a float or a numpy array): the curve's, else the scalar."""
        if self.quantum_efficiency_curve is None:
            import numpy as np

            return self.quantum_efficiency + 0.0 * np.asarray(wavelength_nm, dtype=np.float64)
        return self.quantum_efficiency_curve.at(wavelength_nm)

    def __post_init__(self) -> None:
        unknown = set(self.models) - set(SENSOR_MODELS)
        if unknown:
            raise ValueError(f"unknown sensor models {sorted(unknown)}; known: {', '.join(SENSOR_MODELS)}")

    def on(self, model: str) -> bool:
        """Whether detector model ``model`` (one of :data:`SENSOR_MODELS`) is switched on."""
        return model in self.models

    @property
    def adc_top_dn(self) -> int:
        """The largest DN the read-out writes: ``2^bits − 1`` with the ADC, 65535 without it."""
        return (1 << self.adc_bits) - 1 if self.on("adc") else 65535

    @property
    def read_noise_counts(self) -> float:
        """Read noise σ in electrons when that model is on, else 0."""
        return self.read_noise_e if self.on("read_noise") else 0.0

    @property
    def saturation_e(self) -> float:
        """Charge at which a pixel reads saturated: the ADC's top or the full well, whichever first."""
        well = self.full_well_e if self.on("full_well") else math.inf
        if self.on("adc"):
            return min((self.adc_top_dn - self.offset_dn) * self.gain_e_per_dn, well)
        return min(65535.0, well)  # DN = electrons, rounded and clipped to 16 bits


@dataclass(frozen=True)
class Instrument:
    """The whole bench in SI: chain angles (truth included), readings, camera, source, mirror, sensor.

    ``gimbal`` holds the angle-sensor readings the bench uses (rad); ``design_gimbal`` the design
    autocollimation attitude (rad). ``entrance_pupil_m`` is the pupil's diameter. ``objective``:
    the objective's prescription (:class:`~avubench.optics.lens.prescription.Prescription`, traced
    surface by surface; :attr:`camera` then holds its EFL, and its CCD sits at the back focal
    distance plus :attr:`Camera.defocus_m`), or None for the ideal thin lens.
    """

    geometry: Geometry
    gimbal: GimbalAngles
    design_gimbal: GimbalAngles
    camera: Camera
    entrance_pupil_m: float
    source: SourceSpec
    mirror: MirrorSpec
    housing: Housing
    effects: OpticalEffects
    sensor: SensorSpec
    objective: Prescription | None = None

    @property
    def pupil_radius_m(self) -> float:
        """Entrance-pupil radius, metres."""
        return self.entrance_pupil_m / 2.0

    @property
    def reticle_m(self) -> tuple[float, float]:
        """Reticle centre in the plane conjugate to the CCD, metres (PZS axes)."""
        return self.source.reticle.centre_m

    def replace(self, **changes: object) -> Instrument:
        """A copy with some parts replaced (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]
