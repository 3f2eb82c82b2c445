"""The studies' parameters: one typed section per study, each the type of its bench section.

``bench.campaign`` is a :class:`CampaignParams`, ``bench.budget`` a :class:`BudgetParams`, and so
on; each key is declared once here (:func:`avubench.bench.schema.param`) with its default, unit,
meaning, range and the comment ``default.toml`` prints above it. The per-axis keys that inherit a
shared key are optional (:func:`avubench.bench.schema.optional`): absent, they take the shared
key's value, which :meth:`avubench.bench.config.Bench.resolved` gives.
"""

from __future__ import annotations

from dataclasses import dataclass

from avubench.bench.schema import optional, param
from avubench.bench.sections import SEED, SMALL_ARCSEC

__all__ = [
    "STUDY_SECTIONS",
    "AcceptanceParams",
    "BudgetParams",
    "CampaignParams",
    "LegacyParams",
    "PipelineParams",
    "ReplayParams",
    "SelfcalParams",
]


@dataclass(frozen=True)
class PipelineParams:
    """How the pipeline turns a measured spot into α, γ, in every study that solves one
    (campaign, budget, replay, ``solve``; docs/PIPELINE.md)."""

    correct_return_shift: bool = param(
        False, "bool",
        "take the return shift the known geometry predicts (vignetting; px) off the centroid before "
        "solving (pipeline.solve.predicted_return_shift_px)",
        note="Off: the centroid is solved as measured. On: the shift the known geometry (nominal mounting, "
        "passport, readings) predicts for the clipped return is taken off first (docs/CAMPAIGN.md).",
    )  # fmt: skip
    flat_field: str = param(
        "none", "",
        "the spot's signal divided by each pixel's gain before the centroid: none, or sensor (the "
        "sensor model's PRNU pattern, the master flat of simulated frames)",
        choices=("none", "sensor"),
        note="none: the centroid sees the pixels as read (the PRNU pattern biases it: docs/PIPELINE.md). "
        "sensor: each pixel of the spot's cutout is divided by the sensor's own gain, the master flat a "
        "stand would measure (simulated frames only; not with replay).",
    )  # fmt: skip


@dataclass(frozen=True)
class CampaignParams:
    """The launch protocol of the paper's trials (METHOD.md §8) and its error sources."""

    segments: int = param(
        3, "1", "segments per launch (each at its own attitude if segment_offset_arcsec > 0), dimensionless",
        1, 100,
        note="The paper's protocol: three segments of 25 s, one frame a second (METHOD.md §8).",
    )  # fmt: skip
    frames_per_segment: int = param(25, "1", "frames per segment, dimensionless", 1, 100000)
    frame_period_s: float = param(1.0, "s", "time between frames", 0.0, 3600.0, lo_open=True)
    segment_offset_arcsec: float = param(
        0.0, "arcsec", "segments sit about the design attitude, this far out on φ and ψ", 0.0, 36000.0,
        note="All three at the design autocollimation attitude, where the method works and a real "
        "protocol holds the platform; 300 puts them 300″ off it, at 0°, 120°, 240° (docs/CAMPAIGN.md).",
    )  # fmt: skip
    jitter_arcsec: float = param(
        1.0, "arcsec", "platform stabilisation jitter, σ per axis and frame", 0.0, 3600.0,
        note="Error sources (assumed, of the size such platforms have; docs/BENCH.md).",
    )  # fmt: skip
    drift_arcsec_per_s: float = param(
        0.02, "arcsec/s", "platform drift rate, σ per axis and segment", 0.0, 3600.0
    )
    sensor_noise_arcsec: float = param(
        1.0, "arcsec",
        "angle-sensor noise, σ per frame, of φ and θ (and of ψ where sensor_noise_psi_arcsec is absent)",
        0.0, 3600.0,
    )  # fmt: skip
    sensor_noise_psi_arcsec: float | None = optional(
        "arcsec", "angle-sensor noise of ψ, σ per frame", 0.0, 3600.0,
        inherits="campaign.sensor_noise_arcsec", old_absent="negative",
    )  # fmt: skip
    sensor_quantum_arcsec: float = param(
        0.5, "arcsec", "angle-sensor quantisation step (0: none)", 0.0, 3600.0
    )
    sensor_zero_arcsec: float = param(
        1.0, "arcsec", "angle-sensor zero offset, σ per axis, drawn once per instrument", 0.0, 3600.0,
        note="Fixed per instrument (drawn once per Monte Carlo trial; docs/CAMPAIGN.md says where from).",
    )  # fmt: skip
    sensor_scale_ppm: float = param(
        0.0, "ppm", "angle-sensor scale error, σ per axis, drawn once per instrument", 0.0, 1e5
    )
    sensor_harmonic_arcsec: float = param(
        0.0, "arcsec", "angle-sensor harmonic error: amplitude σ per axis, random phase, once per instrument",
        0.0, 3600.0,
    )  # fmt: skip
    sensor_harmonic_order: int = param(
        1, "1", "the harmonic error's order (periods per revolution), dimensionless", 1, 1 << 20
    )
    bore_knowledge_arcsec: float = param(
        1.0, "arcsec", "knowledge error of ρψ, ρθ (truth − gimbal section), σ per bore, once per instrument",
        0.0, 600.0,
    )  # fmt: skip
    wander_alpha_arcsec: float = param(
        0.0, "arcsec", "real wander of the mounting α on its seats, σ per frame (truth moves)", 0.0, 3600.0,
        note="Per frame: the mounting's wander on its seats and the source's flicker; per launch: the "
        "platform's re-stabilisation and the mounting's thermal change.",
    )  # fmt: skip
    wander_gamma_arcsec: float = param(
        0.0, "arcsec", "real wander of the mounting γ on its seats, σ per frame (truth moves)", 0.0, 3600.0
    )
    flicker_percent: float = param(1.0, "%", "source flicker, σ of the power per frame", 0.0, 100.0)
    restab_arcsec: float = param(
        30.0, "arcsec", "re-stabilisation offset, σ per axis and launch", 0.0, 36000.0
    )
    thermal_arcsec: float = param(
        1.0, "arcsec",
        "thermal change of the actual mounting α (and γ where thermal_gamma_arcsec is absent), σ per launch",
        0.0, 3600.0,
    )  # fmt: skip
    thermal_gamma_arcsec: float | None = optional(
        "arcsec", "thermal change of the actual γ, σ per launch", 0.0, 3600.0,
        inherits="campaign.thermal_arcsec", old_absent="negative",
    )  # fmt: skip
    passport_sigma_arcsec: float = param(
        2.0, "arcsec",
        "error of the mirror's passport A_KE (and h_KE where passport_h_sigma_arcsec is absent), σ, "
        "drawn once per instrument (0: exact)",
        0.0, 3600.0,
        note="The mirror's passport, fixed per instrument.",
    )  # fmt: skip
    passport_h_sigma_arcsec: float | None = optional(
        "arcsec", "error of the passport h_KE, σ, once per instrument", 0.0, 3600.0,
        inherits="campaign.passport_sigma_arcsec", old_absent="negative",
    )  # fmt: skip
    ue_arcsec: float = param(
        1.0, "arcsec", "the size of one у.е. (conventional unit) of the paper's table", 0.0, 1e6, lo_open=True
    )
    seed: int = param(11, "1", "seed of the launches' draws, dimensionless", **SEED)


@dataclass(frozen=True)
class BudgetParams:
    """The error budget's Monte Carlo (:mod:`bench.budget`): a shorter run of the campaign's protocol."""

    launches: int = param(
        3, "1", "launches per budget run (one run per error source), dimensionless", 2, 1000,
        note="Each error source alone, then all together: one run of the campaign's protocol each, with "
        "fewer frames (docs/CAMPAIGN.md).",
    )  # fmt: skip
    frames_per_segment: int = param(5, "1", "frames per segment in a budget run, dimensionless", 2, 100000)


@dataclass(frozen=True)
class LegacyParams:
    """The legacy star-simulator stand (METHOD.md §9)."""

    stars: int = param(
        5, "1", "star simulators: one on the line of sight, the rest on a ring, dimensionless", 2, 64,
        note="Five simulators (the line of sight and a 5° ring); 10″ alignment per axis, so that the "
        "stand's errors land in the paper's 10…20 у.е. at 1 у.е. = 1″ (an assumption: docs/BENCH.md).",
    )  # fmt: skip
    ring_radius_deg: float = param(
        5.0, "deg", "angular radius of the ring of simulators about the line of sight", 0.0, 45.0
    )
    alignment_sigma_arcsec: float = param(
        10.0, "arcsec",
        "alignment error of each simulator to the seats, σ per axis, fixed per stand (one draw)",
        0.0, 3600.0,
    )  # fmt: skip
    star_radius_arcsec: float = param(
        10.0, "arcsec", "angular radius of a simulator's star", 0.0, 3600.0, lo_open=True
    )
    star_irradiance_nw_per_m2: float = param(
        4.0, "nW/m2", "a star's irradiance at the pupil", 0.0, 1e12, lo_open=True
    )
    measurements: int = param(3, "1", "measurements of each star per stand draw, dimensionless", 1, 10000)
    draws: int = param(20, "1", "Monte Carlo draws of the simulators' alignment, dimensionless", 1, 100000)
    seed: int = param(23, "1", "seed of the alignment draws, dimensionless", **SEED)


@dataclass(frozen=True)
class ReplayParams:
    """How ``avubench replay`` reads a stand's launch folder (docs/REPLAY.md): raw frames, readings."""

    raw_width_px: int | None = optional(
        "px", "raw binary frames: columns", 1, 65536, inherits="camera.width_px", old_absent="zero",
        note="How `avubench replay` reads a stand's launch folder (docs/REPLAY.md). Raw binary frames "
        "(.raw, .bin) have no header of their own: their shape (absent: the camera's), pixel type, byte "
        "order and header length are said here.",
    )  # fmt: skip
    raw_height_px: int | None = optional(
        "px", "raw binary frames: rows", 1, 65536, inherits="camera.height_px", old_absent="zero"
    )
    raw_dtype: str = param(
        "uint16", "", "raw binary frames: the pixel type",
        choices=("uint8", "uint16", "uint32", "int16", "int32", "float32", "float64"),
    )  # fmt: skip
    raw_byteorder: str = param("little", "", "raw binary frames: the byte order", choices=("little", "big"))
    raw_offset_bytes: int = param(0, "bytes", "raw binary frames: header bytes before the pixels", 0, 1 << 30)
    max_reading_offset_arcsec: float = param(
        3600.0, "arcsec",
        "a row whose readings are farther than this from the design attitude is out of range",
        0.0, 648000.0, lo_open=True,
        note="A row whose angle-sensor readings lie farther than this from the design autocollimation "
        "attitude is out of range (1°: ten times the segment offsets and re-stabilisation "
        "of the paper's protocol).",
    )  # fmt: skip


@dataclass(frozen=True)
class AcceptanceParams:
    """The acceptance test of a replayed calibration (``avubench replay``; docs/REPLAY.md)."""

    alpha_tolerance_arcsec: float = param(
        20.0, "arcsec", "every launch's mean α within this of reference_alpha_arcsec", 0.0, 36000.0,
        lo_open=True,
        note="The acceptance test of a replay (docs/REPLAY.md). Every launch's mean α, γ (exact solver) "
        "must lie within the tolerance of the reference (α = γ = 0 is the nominal mounting): 20″, the "
        "upper end of the paper's 10…20 у.е. limiting error of the legacy stand at 1 у.е. = 1″.",
    )  # fmt: skip
    gamma_tolerance_arcsec: float = param(
        20.0, "arcsec", "every launch's mean γ within this of reference_gamma_arcsec", 0.0, 36000.0,
        lo_open=True,
    )  # fmt: skip
    reference_alpha_arcsec: float = param(
        0.0, "arcsec", "the α accepted against (α = 0 is the nominal mounting)", **SMALL_ARCSEC
    )
    reference_gamma_arcsec: float = param(
        0.0, "arcsec", "the γ accepted against (γ = 0 is the nominal mounting)", **SMALL_ARCSEC
    )
    within_sigma_limit_arcsec: float = param(
        2.6, "arcsec", "largest σ within a launch (exact solver), α and γ", 0.0, 36000.0, lo_open=True,
        note="σ within a launch and from launch to launch (exact solver, α and γ): twice the paper's "
        "largest figures (1.3 and 1.9 у.е., METHOD.md §8) at 1 у.е. = 1″.",
    )  # fmt: skip
    between_sigma_limit_arcsec: float = param(
        3.8, "arcsec", "largest σ from launch to launch (exact solver), α and γ", 0.0, 36000.0, lo_open=True
    )
    min_good_frames: int = param(
        10, "1", "good rows a launch needs, dimensionless (fewer: flagged, fail)", 1, 1 << 24,
        note="A launch with fewer good rows is flagged and fails the test.",
    )  # fmt: skip
    decision_rule: str = param(
        "simple", "", "how the result α̂, γ̂ ± U is judged against the tolerance (docs/REPLAY.md)",
        choices=("simple", "guarded"),
        note="simple: |α̂ − reference| ≤ tolerance passes. guarded (ILAC-G8, guard band U): passes where "
        "|α̂ − reference| + U ≤ tolerance, fails where |α̂ − reference| − U > tolerance, and is "
        "conditional between.",
    )  # fmt: skip
    serial_number: str | None = optional(
        "text", "the instrument's serial number, as the protocol prints it", absent="not given",
        old_absent="empty", note="The protocol's paperwork.",
    )  # fmt: skip
    operator: str | None = optional(
        "text", "who ran the test, as the protocol prints it", absent="not given", old_absent="empty"
    )
    test_date: str | None = optional(
        "text", "the test's date, ISO 8601; history orders by it", absent="the replay's time",
        old_absent="empty",
    )  # fmt: skip


@dataclass(frozen=True)
class SelfcalParams:
    """Self-calibration (:mod:`avubench.bench.studies.selfcal`): what it estimates, its attitudes and
    noise model, and the angle sensors' zero offsets (truth, reading − true angle)."""

    estimate: tuple[str, ...] = param(
        ("alpha", "gamma", "beta_f"), "", "parameters to estimate",
        choices=(
            "alpha", "gamma", "beta_f", "rho_psi", "rho_theta",
            "zero_phi", "zero_psi", "zero_theta", "focal_length", "cx", "cy",
        ),
        note="Self-calibration (docs/SELFCAL.md): α, γ, β_f from a 3 × 3 raster of ±3000″ on φ and ψ "
        "about the design attitude, 25 frames each; the spot goes up to 143 px off centre, still lit.",
    )  # fmt: skip
    raster_size: int = param(
        3, "1", "raster of n × n attitudes on φ, ψ about each family point, dimensionless", 1, 51
    )
    raster_step_arcsec: float = param(3000.0, "arcsec", "raster step on φ and ψ", 0.0, 36000.0, lo_open=True)
    family_points: int = param(
        1, "1", "points along the family of autocollimation attitudes (θ turned), dimensionless", 1, 73
    )
    family_step_deg: float = param(30.0, "deg", "θ step between the family's points", 0.0, 180.0)
    frames_per_attitude: int = param(25, "1", "frames at each attitude, dimensionless", 1, 100000)
    centroid_sigma_px: float = param(
        0.005, "px", "centroid noise the estimator assumes, σ per axis", 0.0, 10.0, lo_open=True,
        note="The pipeline's centroid noise on the default bench (docs/PIPELINE.md): 0.005 px.",
    )  # fmt: skip
    min_lit_fraction: float = param(
        0.3, "1", "least share of the beam an attitude must return, dimensionless", 0.0, 1.0
    )
    phi_limit_deg: float = param(
        180.0, "deg", "gimbal limit: |φ reading| at most this", 0.0, 360.0, lo_open=True
    )
    psi_limit_deg: float = param(
        80.0, "deg", "gimbal limit: |ψ reading| at most this", 0.0, 90.0, lo_open=True
    )
    optimise: bool = param(
        False, "bool", "choose the attitudes D-optimally from a candidate grid (else the raster)"
    )
    candidate_size: int = param(
        7, "1", "D-optimal: candidate grid of n × n over the raster's extent, dimensionless", 2, 101
    )
    attitudes: int = param(9, "1", "D-optimal: attitudes chosen per family point, dimensionless", 1, 10000)
    zero_phi_arcsec: float = param(
        0.0, "arcsec", "zero offset of the φ angle sensor (truth)", **SMALL_ARCSEC,
        note="The angle sensors' zero offsets (truth): reading − true angle.",
    )  # fmt: skip
    zero_psi_arcsec: float = param(0.0, "arcsec", "zero offset of the ψ angle sensor (truth)", **SMALL_ARCSEC)
    zero_theta_arcsec: float = param(
        0.0, "arcsec", "zero offset of the θ angle sensor (truth)", **SMALL_ARCSEC
    )
    identifiable_sigma_arcsec: float = param(
        20.0, "arcsec", "an angle is called identifiable when its σ is at most this", 0.0, 1e6, lo_open=True
    )
    identifiable_sigma_um: float = param(
        10.0, "um", "the focal length is called identifiable when its σ is at most this", 0.0, 1e6,
        lo_open=True,
    )  # fmt: skip
    identifiable_sigma_px: float = param(
        0.5, "px", "the principal point is called identifiable when its σ is at most this", 0.0, 1e6,
        lo_open=True,
    )  # fmt: skip
    seed: int = param(31, "1", "seed of the frames' draws, dimensionless", **SEED)


#: The studies' sections of a bench, in file order: name → section class.
STUDY_SECTIONS: dict[str, type] = {
    "pipeline": PipelineParams,
    "campaign": CampaignParams,
    "budget": BudgetParams,
    "legacy": LegacyParams,
    "replay": ReplayParams,
    "acceptance": AcceptanceParams,
    "selfcal": SelfcalParams,
}
