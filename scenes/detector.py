"""The CCD as a detector: irradiance → photo-electrons → DN, model by model in physical order.

Each model is a small function of the frame and its parameters, switched in
``[sensor_models]`` and parameterised in ``[sensor]``; each draws from its own random stream:
a temporal one seeded by the frame's seed (shot, dark and read noise) and a fixed-pattern one
seeded by ``sensor.sensor_seed`` (DSNU, PRNU, hot pixels), so a sensor keeps its pattern over
frames while its noise changes. Diffraction, the first model, acts on the supersampled render
(:mod:`scenes.diffraction`). Frames are ``img[row, col]`` (METHOD.md §7); columns are read out
along the rows' index, so charge blooms and smears along a column.

0. intra-pixel response (``intra_pixel``, in the render, before the samples are binned:
   :func:`intra_pixel_response`): a pixel's sensitivity falls as a parabola towards its edges,
   separably in x and y, ``s(u) = (1 − d·(2u − 1)²) / (1 − d/3)`` at the position ``u ∈ [0, 1)``
   across the pixel, mean 1 (a flat field reads the same), ``1 − d`` of the centre's at the edge
   (``d = intra_pixel_edge_loss``). Only the footprint path (``render.trace = "footprint"``)
   applies it; a frame without it is unchanged.
1. photo-electrons: ``E · A_pix · t · QE · λ/(hc)``, or the whole frame scaled so that the
   spot holds ``spot_electrons_e`` (``photometry = "electrons"``); the optics' transmission on
   the way back (``source.objective_transmission · beam_splitter_transmission``) is in ``E``
   already (the render scales the return by it);
1b. charge diffusion (``charge_diffusion``): the mean electrons convolved, along each axis, with
   a discrete Gaussian kernel whose variance is exactly ``(σ/p)²`` px² (σ =
   ``charge_diffusion_um``; for σ ≳ 0.7 px the sampled Gaussian, below it a sampled Gaussian of
   the width that gives that variance: :func:`diffusion_kernel`); charge that diffuses off the
   array is lost. Before the shot noise, which it does not change;
2. photon shot noise: Poisson;
3. dark current ``D`` e⁻/s with DSNU (a log-normal pattern of relative σ ``dsnu``), Poisson;
4. PRNU: a Gaussian gain pattern of relative σ ``prnu``;
5. full well: charge over the well spills, half each way, into the next pixels of its column
   that have room (what runs past the array's end is lost);
6. frame-transfer smear: while the image crosses the array in ``transfer`` time, each pixel
   collects ``transfer/(H·t)`` of the mean photo-electrons of every pixel of its column, with
   its own Poisson shot noise (when ``shot_noise`` is on): photons that arrived during the
   transfer;
7. read noise: Gaussian, σ in e⁻;
8. gain, offset and ADC: ``DN = round(e⁻/gain + offset)``, clipped to ``[0, 2^bits − 1]``;
9. hot pixels: ``hot_pixel_count`` pixels with a dark current of ``hot_pixel_e_per_s``,
   (applied with the dark current, listed last as the issue lists them).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.instrument import SENSOR_MODELS, Instrument, SensorSpec

__all__ = [
    "MODELS",
    "DetectorFrame",
    "detect_frame",
    "diffuse_charge",
    "diffusion_kernel",
    "effective_quantum_efficiency",
    "expected_dn",
    "fixed_patterns",
    "intra_pixel_response",
    "master_flat",
    "photo_electrons",
]

#: The models in the order they are applied; the index seeds each model's random streams.
MODELS = SENSOR_MODELS

_H, _C = 6.62607015e-34, 299792458.0  # Planck constant (J s), speed of light (m/s)


@dataclass(frozen=True)
class DetectorFrame:
    """The detector's output: ``dn`` (uint16, ``img[row, col]``) and what it was made of.

    ``mean_electrons``: the expected photo-electrons of each pixel before any noise;
    ``electrons``: the charge read out (after noise, well and smear, before the ADC);
    ``saturated``: pixels at the full well or at the ADC's top; ``hot``: the hot pixels.
    """

    dn: NDArray[np.uint16]
    mean_electrons: NDArray[np.float64]
    electrons: NDArray[np.float64]
    saturated: NDArray[np.bool_]
    hot: NDArray[np.bool_]
    info: dict[str, Any] = field(default_factory=dict)


def _rng(seed: int, model: str, stream: int) -> np.random.Generator:
    return np.random.default_rng([seed, MODELS.index(model), stream])


def effective_quantum_efficiency(inst: Instrument) -> float:
    """The QE (dimensionless) that, with the photons per joule at the design wavelength ``λ₀``
    (``source.wavelength_m``), gives the spectrum's electrons per joule:
    ``∫S(λ)·QE(λ)·λ dλ / (λ₀ ∫S(λ) dλ)`` (:meth:`~avubench.optics.spectrum.Spectrum.average`);
    for one line at ``λ₀`` and a scalar QE, that QE itself."""
    s, src = inst.sensor, inst.source
    if src.spectrum is None and s.quantum_efficiency_curve is None:
        return s.quantum_efficiency
    spectrum = src.spectral_power
    return spectrum.average(lambda nm: s.quantum_efficiency_at(nm) * nm) / spectrum.reference_nm


def photo_electrons(inst: Instrument, irradiance_W_m2: NDArray[np.floating]) -> NDArray[np.float64]:
    """Expected photo-electrons per pixel, ``E · A_pix · t · QE · λ/(hc)``, or scaled to the spot's.

    With a spectrum or a QE curve, ``QE · λ/(hc)`` is their spectrum-weighted average
    ``∫S·QE·λ/(hc) dλ / ∫S dλ`` (:func:`effective_quantum_efficiency`); irradiance in W m⁻²."""
    s = inst.sensor
    E = np.asarray(irradiance_W_m2, dtype=np.float64)
    if s.photometry == "electrons":
        total = E.sum()
        return E * (s.spot_electrons_e / total) if total > 0 else np.zeros_like(E)
    pitch = inst.camera.pixel_pitch_m
    photons_per_joule = inst.source.wavelength_m / (_H * _C)
    return E * pitch * pitch * s.exposure_s * effective_quantum_efficiency(inst) * photons_per_joule


def intra_pixel_response(
    x_px: NDArray[np.float64], y_px: NDArray[np.float64], edge_loss: float
) -> NDArray[np.float64]:
    """The relative sensitivity (mean 1 over a pixel) at positions ``(x_px, y_px)`` (METHOD.md §7:
    pixel ``col`` spans ``col − ½ … col + ½``): ``s(u)·s(v)``, ``s(u) = (1 − d·(2u − 1)²)/(1 − d/3)``."""

    def s(p: NDArray[np.float64]) -> NDArray[np.float64]:
        w = 2.0 * (p + 0.5 - np.floor(p + 0.5)) - 1.0  # −1 … 1 across the pixel
        return (1.0 - edge_loss * w * w) / (1.0 - edge_loss / 3.0)

    return s(x_px) * s(y_px)


@functools.lru_cache(maxsize=8)
def diffusion_kernel(sigma_px: float) -> NDArray[np.float64]:
    """A symmetric discrete kernel (sum 1) of variance exactly ``sigma_px²``: a sampled Gaussian,
    its width solved for where sampling would change the variance (below about 0.7 px)."""
    if sigma_px <= 0.0:
        return np.ones(1)
    half = int(np.ceil(5.0 * sigma_px)) + 1
    i = np.arange(-half, half + 1, dtype=np.float64)

    def kernel(w: float) -> NDArray[np.float64]:
        k = np.exp(-0.5 * (i / w) ** 2)
        return k / k.sum()

    def excess(w: float) -> float:
        return float(kernel(w) @ (i * i)) - sigma_px**2

    w = sigma_px
    if abs(excess(w)) > 1e-12 * max(sigma_px**2, 1e-30):
        from scipy.optimize import brentq

        w = brentq(excess, 1e-3 * sigma_px, sigma_px + 1.0, xtol=1e-14)
    return kernel(w)


def diffuse_charge(mean_e: NDArray[np.float64], sigma_px: float) -> NDArray[np.float64]:
    """``mean_e`` convolved along rows and columns with :func:`diffusion_kernel` (zero off the array)."""
    from scipy.ndimage import convolve1d

    k = diffusion_kernel(float(sigma_px))
    out = convolve1d(np.asarray(mean_e, dtype=np.float64), k, axis=0, mode="constant")
    return convolve1d(out, k, axis=1, mode="constant")


def _spill(col: NDArray[np.float64], start: int, step: int, charge: float, well: float) -> None:
    """Pour ``charge`` into ``col`` from ``start`` on, by ``step``, filling each pixel up to ``well``."""
    i = start
    while charge > 0.0 and 0 <= i < len(col):
        room = well - col[i]
        if room > 0.0:
            take = min(room, charge)
            col[i] += take
            charge -= take
        i += step
    # Charge that runs past the array's end is lost (into the serial register's drain).


def _bloom(e: NDArray[np.float64], well: float) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Clip each pixel at ``well``, its excess split between the pixels above and below in its column."""
    e = e.copy()
    rows, cols = np.nonzero(e > well)
    for c in np.unique(cols):
        col = e[:, c]
        for r in rows[cols == c]:
            excess = col[r] - well
            if excess <= 0.0:
                continue
            col[r] = well
            _spill(col, r - 1, -1, excess / 2.0, well)
            _spill(col, r + 1, +1, excess / 2.0, well)
    return e, e >= well


@functools.lru_cache(maxsize=4)
def fixed_patterns(
    sensor: SensorSpec, shape: tuple[int, ...]
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.bool_]]:
    """The sensor's fixed patterns over a frame of ``shape``: the PRNU gain (clipped at 0; ``None``
    when off), the dark-current rate (e⁻/s, DSNU and hot pixels in it) and the hot pixels.

    They depend on the sensor alone (``pattern_seed``), not on the frame, so they are drawn once
    per sensor and shape and kept (read-only) for the frames that follow.
    """
    s = sensor
    gain = None
    if s.on("prnu"):
        gain = np.maximum(1.0 + _rng(s.pattern_seed, "prnu", 0).normal(0.0, s.prnu, shape), 0.0)
    hot = np.zeros(shape, dtype=bool)
    dark_rate = np.zeros(shape)
    if s.on("dark_current"):
        sigma = s.dsnu
        mu = -0.5 * np.log1p(sigma**2)  # a log-normal of mean 1 and relative σ = dsnu
        dark_rate = s.dark_current_e_per_s * _rng(s.pattern_seed, "dark_current", 0).lognormal(
            mu, np.sqrt(np.log1p(sigma**2)), shape
        )
    if s.on("hot_pixels") and s.hot_pixel_count > 0:
        size = int(np.prod(shape))
        idx = _rng(s.pattern_seed, "hot_pixels", 0).choice(
            size, size=min(s.hot_pixel_count, size), replace=False
        )
        hot.flat[idx] = True
        dark_rate[hot] = s.hot_pixel_e_per_s
    for a in (gain, dark_rate, hot):
        if a is not None:
            a.setflags(write=False)
    return gain, dark_rate, hot


def master_flat(sensor: SensorSpec, shape: tuple[int, ...]) -> NDArray[np.float64] | None:
    """The master flat of this sensor over a frame of ``shape`` (``img[row, col]``): each pixel's
    relative gain, the PRNU pattern the frames carry (what a stand measures with a uniform lamp);
    ``None`` when the sensor has no PRNU (a flat of ones). :mod:`avubench.pipeline.flat` divides
    the spot's signal by it."""
    return fixed_patterns(sensor, tuple(shape))[0]


def _signal(
    inst: Instrument, irradiance_W_m2: NDArray[np.floating]
) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """The spot's photo-electrons before PRNU, each pixel's mean signal charge (e⁻: diffusion and
    PRNU applied, no noise), the dark-current rate (e⁻/s) and the hot pixels."""
    s = inst.sensor
    mean = photo_electrons(inst, irradiance_W_m2)
    spot_electrons = float(mean.sum())  # before PRNU: the light that arrived
    gain, dark_rate, hot = fixed_patterns(s, mean.shape)
    if s.on("charge_diffusion") and s.charge_diffusion_m > 0.0:
        mean = diffuse_charge(mean, s.charge_diffusion_m / inst.camera.pixel_pitch_m)
    if gain is not None:
        mean = mean * gain
    return spot_electrons, mean, dark_rate, hot


def _smear_mean(mean: NDArray[np.float64], s: SensorSpec) -> NDArray[np.float64]:
    """``(1, W)`` the mean charge (e⁻) each pixel of a column collects during the frame transfer:
    ``transfer/(H·t)`` of its column's mean signal."""
    return mean.sum(axis=0, keepdims=True) * s.transfer_s / (mean.shape[0] * s.exposure_s)


def expected_dn(inst: Instrument, irradiance_W_m2: NDArray[np.floating]) -> NDArray[np.float64]:
    """The mean DN frame of ``irradiance_W_m2`` (W m⁻², ``img[row, col]``): what
    :func:`detect_frame` gives on average over frame seeds, without its noise and the ADC's
    rounding (float64, clipped to the ADC's range). The fixed patterns (PRNU, DSNU, hot pixels)
    are in it, as they are in every frame of this sensor; the full well clips each pixel's mean
    charge where :func:`detect_frame` spills it along the column. The frame an estimator's
    systematic error is read off (``selfcal``'s phase bias)."""
    s = inst.sensor
    _, mean, dark_rate, _ = _signal(inst, irradiance_W_m2)
    e = mean + dark_rate * s.exposure_s if (s.on("dark_current") or s.on("hot_pixels")) else mean
    if s.on("full_well"):
        e = np.minimum(e, s.full_well_e)
    if s.on("smear") and s.transfer_s > 0:
        e = e + _smear_mean(mean, s)
    dn = e / s.gain_e_per_dn + s.offset_dn if s.on("adc") else e
    return np.clip(dn, 0.0, float(s.adc_top_dn))


def detect_frame(inst: Instrument, irradiance_W_m2: NDArray[np.floating], seed: int) -> DetectorFrame:
    """The DN frame of ``irradiance_W_m2`` (W m⁻², ``img[row, col]``), frame seed ``seed``."""
    s = inst.sensor
    t = s.exposure_s
    spot_electrons, mean, dark_rate, hot = _signal(inst, irradiance_W_m2)
    shape = mean.shape
    e = _rng(seed, "shot_noise", 1).poisson(mean).astype(np.float64) if s.on("shot_noise") else mean.copy()
    hot = hot.copy()
    if s.on("dark_current") or s.on("hot_pixels"):
        dark = dark_rate * t
        e += _rng(seed, "dark_current", 1).poisson(dark) if s.on("shot_noise") else dark
    saturated = np.zeros(shape, dtype=bool)
    if s.on("full_well"):
        e, saturated = _bloom(e, s.full_well_e)
    if s.on("smear") and s.transfer_s > 0:
        # Each pixel of a column passes under every other during the transfer, collecting the
        # photons that arrive meanwhile: a mean of its own, with its own shot noise.
        smear = np.broadcast_to(_smear_mean(mean, s), shape)
        e = e + (_rng(seed, "smear", 1).poisson(smear) if s.on("shot_noise") else smear)
    if s.on("read_noise"):
        e = e + _rng(seed, "read_noise", 1).normal(0.0, s.read_noise_e, shape)
    top = s.adc_top_dn
    if s.on("adc"):
        dn = np.clip(np.rint(e / s.gain_e_per_dn + s.offset_dn), 0, top)
    else:
        dn = np.clip(np.rint(e), 0, top)
    saturated |= dn >= top
    info = {
        "spot_mean_electrons_e": spot_electrons,
        "adc_top_dn": top,
        "models_on": [m for m in MODELS if s.on(m)],
    }
    return DetectorFrame(dn.astype(np.uint16), mean, e, saturated, hot, info)
