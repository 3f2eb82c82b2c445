"""The clipped pupil's own far field (issue 12: "the diffraction of the actual (clipped) pupil").

Checked against the exact Airy pattern (the full circle through the same table), against an
independent forward trace and the closed-form overlap of two disks (the lit pupil), against the
traced geometric blur (the mask's axes), and against GalSim's optical PSF of the same lit pupil
(``galsim.OpticalPSF`` with ``pupil_plane_im``: its own FFT of the pupil image).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.special import j0, j1

from avubench.bench.config import load_bench
from avubench.optics.units import ARCSEC
from avubench.optics.vignetting import returned_footprint
from avubench.scenes.farfield import far_field, lost_share
from avubench.scenes.layout import layout
from avubench.scenes.lit import lit_pupil, return_geometry
from avubench.scenes.render import render_frame
from tests.scenes.conftest import small_bench
from tests.scenes.test_diffraction import POINT, ee_and_moments

#: Gimbal offsets that shear the return across the pupil (along −Y_PO): with the 1 mm pupil of
#: :data:`RESOLVED`, a quarter of its diameter (27 % of its area lost).
SHEAR = ["effects.vignetting=true", "gimbal.offset_psi_arcsec=70", "gimbal.offset_phi_arcsec=70"]
#: A resolved point source at focus (f/50, 4 µm pixels: the Airy unit λz/D is 8 px).
RESOLVED = [
    *POINT,
    "camera.entrance_pupil_mm=1.0",
    "camera.pixel_pitch_um=4.0",
    "camera.width_px=256",
    "camera.height_px=256",
    "render.spp=33856",
    "mounting.alpha_arcsec=0",
    "mounting.gamma_arcsec=0",
    *SHEAR,
]


def disk(n: int) -> np.ndarray:
    """The full circle's lit share on an n² grid over its square (2 × 2 points a cell)."""
    u = (np.arange(2 * n) + 0.5) / n - 1.0
    inside = (u[None, :] ** 2 + u[:, None] ** 2 <= 1.0).astype(float)
    return inside.reshape(n, 2, n, 2).mean(axis=(1, 3))


#: Radii (units of λz/D) where the full circle's encircled energy is checked: core to far wings.
RADII = (0.3, 0.61, 1.0, 1.5, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 100.0)


def full_circle_errors(unit_px: float, draws: int = 1 << 22):
    """``(errors, table)``: the draws' encircled energy less the Airy's ``1 − J0² − J1²`` at
    :data:`RADII`, for the full circle through :func:`far_field` at ``unit_px``."""
    ff = far_field(disk(128), unit_px)
    dx, dy = ff.deviations(np.random.default_rng(5), draws)
    r = np.hypot(dx, dy) / unit_px
    return [float(np.mean(r <= x)) - (1 - j0(math.pi * x) ** 2 - j1(math.pi * x) ** 2) for x in RADII], ff


@pytest.mark.parametrize("unit_px", [0.1, 8.0])
def test_the_full_circle_gives_the_airy_encircled_energy(unit_px):
    # Table (8 or 32 cells a unit), Laplacian and box corrections, guide and wings together:
    # the draws' encircled energy against 1 − J0² − J1², from the core to 100 units (the wings
    # beyond the table's 16 or 8 units). Monte Carlo noise at 2²² draws: 2.4e-4 at most.
    errors, ff = full_circle_errors(unit_px)
    for radius, error in zip(RADII, errors, strict=True):
        assert abs(error) <= 6e-4, radius
    assert lost_share(disk(128)) == pytest.approx(0.0, abs=1e-4)
    # The radius of the ROI's 99.9 %: the wings' 1/r law, as the Airy's 2/(πv).
    assert ff.radius_px(0.999) == pytest.approx(2.0 / (math.pi**2 * 1e-3) * unit_px, rel=0.05)


def lit_pupil_shares() -> tuple[float, float, float]:
    """The share of :data:`RESOLVED`'s sheared pupil lost: by :func:`lit_pupil` (256²), by the
    forward trace of optics.vignetting (pupil → mirror → lens plane, uniform beam), and by two
    disks of diameter D sheared by the chief ray's return point (the lens between them)."""
    inst = load_bench(overrides=RESOLVED).instrument()
    lay = layout(inst)
    geometry = return_geometry(inst, lay)
    forward = returned_footprint(*geometry, n_grid=1201)[0]
    _, hx, hy = lay.chief_return(geometry[4])
    t = math.hypot(hx, hy) / (2.0 * lay.pupil_radius_m)
    lens = 2.0 / math.pi * (math.acos(t) - t * math.sqrt(1.0 - t * t))
    return lost_share(lit_pupil(inst, lay, 256)), 1.0 - forward, 1.0 - lens


def test_the_lit_pupil_agrees_with_the_forward_trace_and_two_disks():
    lost, forward, disks = lit_pupil_shares()
    assert lost == pytest.approx(forward, abs=2e-3)
    assert 0.2 < disks < 0.35
    assert lost == pytest.approx(disks, abs=2e-3)


def test_the_lit_pupil_lies_on_the_ccd_as_the_traced_blur_does():
    # The mask's axes against the tracer's: a defocused spot, no diffraction, is the lit pupil's
    # shadow scaled by δ/f (inverted: the covariance keeps its sign). A diagonal shear gives the
    # blur an off-diagonal moment whose sign a flipped axis would reverse (ψ alone shears the
    # return along (−1, −0.85) of X_PO, Y_PO here; 20 % of the pupil lost).
    bench = small_bench(
        "camera.entrance_pupil_mm=5", "camera.defocus_um=2000",
        "gimbal.offset_psi_arcsec=400", "effects.vignetting=true",
    )  # fmt: skip
    inst, settings = bench.render_inputs()
    img = render_frame(inst, settings).irradiance.astype(float)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    w = img / img.sum()
    cx, cy = (w * cols).sum(), (w * rows).sum()
    blur = np.array([[(w * (cols - cx) ** 2).sum(), (w * (cols - cx) * (rows - cy)).sum()],
                     [(w * (cols - cx) * (rows - cy)).sum(), (w * (rows - cy) ** 2).sum()]])  # fmt: skip
    mask = lit_pupil(inst, layout(inst), 256)
    n, R = mask.shape[0], inst.pupil_radius_m
    u = (np.arange(n) - (n - 1) / 2.0) * 2.0 * R / n
    m = mask / mask.sum()
    mx, my = (m * u[None, :]).sum(), (m * u[:, None]).sum()
    X, Y = u[None, :] - mx, u[:, None] - my
    cam = inst.camera
    k2 = (cam.defocus_m / cam.focal_length_m / cam.pixel_pitch_m) ** 2
    pupil = k2 * np.array([[(m * X * X).sum(), (m * X * Y).sum()], [(m * X * Y).sum(), (m * Y * Y).sum()]])
    assert abs(pupil[0, 1]) > 0.1 * pupil[0, 0]  # the shear is diagonal: the test can tell
    # The blur adds the pixel's 1/12 px² and the cos⁴ weighting across the pupil: within 6 %.
    assert blur[0, 1] == pytest.approx(pupil[0, 1], rel=0.06)
    assert blur[0, 0] - 1 / 12 == pytest.approx(pupil[0, 0], rel=0.06)
    assert blur[1, 1] - 1 / 12 == pytest.approx(pupil[1, 1], rel=0.06)


def _encircled(mass: np.ndarray, x: np.ndarray, y: np.ndarray, r: float) -> float:
    """The mass of the cells whose centres ``(x, y)`` lie within ``r`` of the origin."""
    return float(mass[np.hypot(x, y) <= r].sum())


def test_the_far_field_carries_the_beams_profile_across_the_lit_pupil():
    # The default f/2 objective 3000″ off on ψ: 36 % of the pupil sheared off, and the beam's cos⁴
    # profile falls from 1 to 0.75 across what is lit (it left the pupil off its centre). The
    # table's encircled energy at 3 and 5 units of λz/D (0.3, 0.5 px) against an independent FFT of
    # the pupil's amplitude √(irradiance) (256² points, zero-padded eightfold) to 6·10⁻⁴; the lit
    # mask taken as uniform is 2–3·10⁻³ off (the profile moves EE(0.3 px) by +0.35 %).
    inst = load_bench(overrides=["gimbal.offset_psi_arcsec=3000"]).instrument()
    lay, cam = layout(inst), inst.camera
    unit = inst.source.wavelength_m * cam.image_distance_m / (inst.entrance_pupil_m * cam.pixel_pitch_m)
    mask = lit_pupil(inst, lay, 128)
    irr = lit_pupil(inst, lay, 128, profile=True)
    assert 0.3 < lost_share(mask) < 0.4 and irr[mask > 0].min() < 0.8 * irr.max()
    n, pad = 256, 8
    amp = np.zeros((n * pad, n * pad))
    amp[:n, :n] = np.sqrt(lit_pupil(inst, lay, n, subsample=1, profile=True))
    power = np.fft.fftshift(np.abs(np.fft.fft2(amp)) ** 2)
    f = (np.arange(n * pad) - n * pad // 2) / pad  # units of 1/D
    fx, fy = np.broadcast_to(f[None, :], power.shape), np.broadcast_to(f[:, None], power.shape)
    for r in (3.0, 5.0):
        want = _encircled(power, fx, fy, r) / power.sum()
        got = {}
        for name, ff in (("profile", far_field(mask, unit, irr)), ("uniform", far_field(mask, unit))):
            mass = np.diff(np.concatenate([[0.0], ff.cdf]))
            x, y = ff.corner_x_px[:-1] + ff.cell_px / 2, ff.corner_y_px[:-1] + ff.cell_px / 2
            got[name] = _encircled(mass, x / unit, y / unit, r)
        assert got["profile"] == pytest.approx(want, abs=6e-4)
        assert abs(got["uniform"] - want) > 1.2e-3


def galsim_reference(inst, frame) -> np.ndarray:
    """GalSim's image of the frame's spot: the optical PSF of the lit pupil (a 512² binary image
    of it), with the pinhole's disk, drawn with its pixel on the same CCD; normalised to sum 1."""
    galsim = pytest.importorskip("galsim")
    cam = inst.camera
    n = 512
    mask = (lit_pupil(inst, layout(inst), n, subsample=1) > 0.5).astype(float)
    D = inst.entrance_pupil_m
    psf = galsim.OpticalPSF(
        lam=inst.source.wavelength_m * 1e9, diam=D, pupil_plane_im=galsim.Image(mask, scale=D / n),
        pupil_plane_size=8 * D, oversampling=2.0, pad_factor=4.0, scale_unit=galsim.arcsec,
    )  # fmt: skip
    pin = inst.source.reticle.diameter_m / 2.0 / cam.focal_length_m / ARCSEC
    scale = cam.pixel_pitch_m / cam.image_distance_m / ARCSEC
    x, y = frame.spots["main"]
    h, w = frame.irradiance.shape
    offset = (x - (w - 1) / 2.0, y - (h - 1) / 2.0)
    prof = galsim.Convolve(psf, galsim.TopHat(radius=pin))
    ref = prof.drawImage(nx=w, ny=h, scale=scale, offset=offset).array
    return ref / ref.sum()


def clipped_point_source():
    """:data:`RESOLVED` at 2²² draws: ``(frame, its GalSim reference, the same frame drawn from the
    full pupil's Airy pattern)``, each image normalised to sum 1, and the spot ``(x, y)`` px."""
    inst, settings = load_bench(overrides=[*RESOLVED, "render.diffraction_draws=4194304"]).render_inputs()
    frame = render_frame(inst, settings)
    airy = render_frame(inst, dataclasses.replace(settings, clipped_pupil_min_px=1e6))
    ref = galsim_reference(inst, frame)
    img, full = (f.irradiance.astype(np.float64) / f.irradiance.sum() for f in (frame, airy))
    return (frame, img), ref, (airy, full), frame.spots["main"]


def test_a_clipped_point_source_matches_galsim():
    # 27 % of the pupil sheared off: the pattern widens across the clipped edge. Encircled
    # energy at 1, 2, 3 px and the second moments in the ±5.5 px window within 1 % of GalSim's
    # (2²² draws: the moments' Monte Carlo noise 0.3 %); the full pupil's Airy draws miss by 30 %.
    pytest.importorskip("galsim")
    (frame, img), ref, (airy, full), c = clipped_point_source()
    assert frame.diffraction_pupil == "lit" and 0.25 < frame.lit_pupil_lost_share < 0.3
    (ee, mom), (ee_ref, mom_ref) = ee_and_moments(img, c), ee_and_moments(ref, c)
    for got, want in (*zip(ee, ee_ref, strict=True), *zip(mom, mom_ref, strict=True)):
        assert got == pytest.approx(want, rel=0.01)
    assert airy.diffraction_pupil == "full"
    assert ee_and_moments(full, c)[0][0] > 1.2 * ee_ref[0]


def centred_centroids(phase: int, seeds: tuple[int, ...] = (1, 2, 3)):
    """:data:`RESOLVED` with the spot at the frame's centre plus the sub-pixel phase
    ``(phase/3, −phase/6)`` px (the principal point moved under it): ``(the whole frame's centre
    of mass per seed, (len(seeds), 2) px; GalSim's on the same frame; the last frame)``."""
    inst = load_bench(overrides=RESOLVED).instrument()
    x, y = render_frame(inst, load_bench(overrides=RESOLVED).render_settings(), spp=16).spots["main"]
    c = (inst.camera.width_px - 1) / 2.0
    bench = load_bench(
        overrides=[*RESOLVED, f"camera.principal_offset_x_px={c - x + phase / 3:.6f}",
                   f"camera.principal_offset_y_px={c - y - phase / 6:.6f}"]
    )  # fmt: skip
    inst, settings = bench.render_inputs()
    rows, cols = np.mgrid[0 : inst.camera.height_px, 0 : inst.camera.width_px]
    got = []
    for seed in seeds:
        frame = render_frame(inst, settings, seed=seed)
        img = frame.irradiance.astype(np.float64)
        img /= img.sum()
        got.append([(img * cols).sum(), (img * rows).sum()])
        assert frame.diffraction_pupil == "lit"
    ref = galsim_reference(inst, frame)
    return np.array(got), np.array([(ref * cols).sum(), (ref * rows).sum()]), frame


@pytest.mark.parametrize("phase", [0, 2])
def test_a_clipped_point_source_keeps_its_sub_pixel_position(phase):
    # The clipped pattern is point-symmetric and each draw is taken ±: with the spot at the
    # frame's centre (the principal point moved under it) plus a sub-pixel phase, the whole
    # frame's centre of mass is GalSim's on the same frame to 0.002 px (the frame's edges cut
    # the wings unevenly: 0.005 px off the truth at phase 2). A frame's own render noise is
    # 0.001 px here (fewer samples lit, and the wings' draws): the mean of three seeds is held.
    pytest.importorskip("galsim")
    got, want, frame = centred_centroids(phase)
    c = (frame.irradiance.shape[1] - 1) / 2.0
    assert abs(frame.spots["main"][0] - c - phase / 3) < 1e-3
    assert math.hypot(*(got.mean(axis=0) - want)) <= 0.002


def test_the_frame_says_whose_far_field_it_drew():
    # The default bench: 0.9 % of the pupil sheared off at f/2 (0.1 px a unit) is below the
    # threshold; diffraction off draws nothing.
    inst, settings = load_bench(overrides=["camera.width_px=128", "camera.height_px=128"]).render_inputs()
    frame = render_frame(inst, settings)
    assert frame.diffraction_pupil == "full" and 0.005 < frame.lit_pupil_lost_share < 0.013
    assert frame.metadata()["diffraction_pupil"] == "full"
    sensor = dataclasses.replace(inst.sensor, models=inst.sensor.models - {"diffraction"})
    off = render_frame(dataclasses.replace(inst, sensor=sensor), settings)
    assert off.diffraction_pupil == "none"


def test_a_sliver_of_a_return_and_none_at_all_both_render():
    # Sheared by nearly the 1 mm pupil: a sliver comes back (0.4 % of the pupil), widely diffracted;
    # sheared by more: nothing comes back, nothing is drawn, and no error either way.
    inst, settings = load_bench(overrides=[*RESOLVED, "gimbal.offset_psi_arcsec=400"]).render_inputs()
    sliver = render_frame(inst, settings)
    assert sliver.diffraction_pupil == "lit" and 0.99 < sliver.lit_pupil_lost_share < 1.0
    assert float(sliver.irradiance.sum()) > 0.0 and np.isfinite(sliver.irradiance).all()
    inst, settings = load_bench(overrides=[*RESOLVED, "gimbal.offset_psi_arcsec=1000"]).render_inputs()
    dark = render_frame(inst, settings, spp=64)
    assert dark.lit_pupil_lost_share == 1.0 and dark.diffraction_pupil == "full"
    assert float(dark.irradiance.sum()) == 0.0


def phase_disk(n: int, phase) -> tuple[np.ndarray, float]:
    """The full circle's pupil function on an n² grid over its square (2 × 2 points a cell, each
    ``exp(2πi·phase(x, y))``, x, y in units of D about the centre): ``(cell means, flux in cells)``."""
    u = ((np.arange(2 * n) + 0.5) / n - 1.0) / 2.0
    x, y = np.meshgrid(u, u)
    inside = (x * x + y * y <= 0.25).astype(float)
    p = inside * np.exp(2j * np.pi * phase(x, y))
    return p.reshape(n, 2, n, 2).mean(axis=(1, 3)), float(inside.sum()) / 4.0


@pytest.mark.parametrize("tilt", [(0.0, 0.0), (3.25, -1.5)])
def test_a_tilted_pupil_function_moves_the_airy_pattern_by_its_tilt(tilt):
    # P = exp(2πi (a x + b y)) over the full circle: the Airy pattern moved to (a, b) units
    # (+x for +a: light goes where the phase slope points). Its encircled energy about there, by the
    # cells' squares (encircled), against 1 − J0² − J1² from the core to 10 units to 6·10⁻⁴ (the
    # real mask's far field holds the same); the table is not taken as point-symmetric.
    from avubench.scenes.farfield import encircled, pupil_far_field

    unit = 0.1
    p, flux = phase_disk(128, lambda x, y: tilt[0] * x + tilt[1] * y)
    ff = pupil_far_field(p, unit, flux, reach_units=16.0 + math.hypot(*tilt))
    assert not ff.point_symmetric
    mass, x, y = ff.cells()
    peak = int(np.argmax(mass))
    assert abs(x[peak] / unit - tilt[0]) <= 0.5 / 8 + 1e-9 and abs(y[peak] / unit - tilt[1]) <= 0.5 / 8 + 1e-9
    for v in (0.61, 1.0, 2.0, 5.0, 10.0):
        ee = encircled(mass, x - tilt[0] * unit, y - tilt[1] * unit, ff.cell_px, v * unit)
        assert ee == pytest.approx(1 - j0(math.pi * v) ** 2 - j1(math.pi * v) ** 2, abs=6e-4), v
    if tilt == (0.0, 0.0):
        assert ff.centroid_px() == pytest.approx((0.0, 0.0), abs=1e-12)
        airy = 1 - j0(2 * math.pi) ** 2 - j1(2 * math.pi) ** 2
        assert ff.encircled_energy(2.0 * unit) == pytest.approx(airy, abs=6e-4)


def test_an_aberrated_pupils_draws_keep_its_centroid():
    # Coma (W = 0.6 waves · (3r² − 2) y, r in pupil radii) moves the light off the centre along y;
    # its draws are taken as they come (not paired ±): their mean within 6 units of the centre is
    # the table's centroid there to the Monte Carlo noise (2²⁰ draws; the shift is 20σ and more).
    from avubench.scenes.farfield import pupil_far_field

    unit = 0.25
    p, flux = phase_disk(128, lambda x, y: 0.6 * (3.0 * 4 * (x * x + y * y) - 2.0) * 2 * y)
    ff = pupil_far_field(p, unit, flux, reach_units=24.0)
    cx, cy = ff.centroid_px(6 * unit)
    dx, dy = ff.deviations(np.random.default_rng(7), 1 << 20)
    near = np.hypot(dx, dy) <= 6 * unit
    sigma = float(np.std(dy[near])) / math.sqrt(near.sum())
    assert abs(cy) > 20 * sigma and abs(cx) < 1e-12
    assert float(dy[near].mean()) == pytest.approx(cy, abs=4 * sigma)
    assert float(dx[near].mean()) == pytest.approx(0.0, abs=4 * sigma)


def test_an_aberrated_pupils_wings_move_no_centroid():
    # The same coma: its table's outermost ring is lopsided (0.4 of its light's mean azimuth along
    # y), which would put the 1/r wings' mean 0.03 px (60 σ) off within 100 units; their azimuth is
    # drawn point-symmetric, so that the draws' first moment within that window, every draw
    # counted (those beyond it as 0), is the cells' (mean_px): what the render places on the
    # traced centre of light.
    from avubench.scenes.farfield import pupil_far_field

    unit = 0.25
    p, flux = phase_disk(128, lambda x, y: 0.6 * (3.0 * 4 * (x * x + y * y) - 2.0) * 2 * y)
    ff = pupil_far_field(p, unit, flux, reach_units=24.0)
    dx, dy = ff.deviations(np.random.default_rng(3), 1 << 22)
    window = np.hypot(dx, dy) <= 100 * unit
    assert ff.tail_fraction > 5e-3 and (~window).any()
    for d, want in zip((dx, dy), ff.mean_px(), strict=True):
        moment = np.where(window, d, 0.0)
        sigma = float(moment.std()) / math.sqrt(len(moment))
        assert float(moment.mean()) == pytest.approx(want, abs=4 * sigma)
    assert ff.mean_px()[1] == pytest.approx((1.0 - ff.tail_fraction) * ff.centroid_px()[1], rel=1e-12)
