"""The render behind a real objective (issue 26): the return traced through every surface.

The reference is the same light traced the other way, forward, in numpy float64 (:func:`forward_light`):
rays from points of the reticle's pinhole out through the prescription (the étendue weights of
:mod:`avubench.optics.lens.objective`), reflected by the mirror's plane within its aperture (the
layout's, in closed form), and in again through the prescription onto the CCD. The render traces
the other way (CCD → lens → Mitsuba's mirror → lens → reticle, drjit float32) and draws its rays
on the CCD side; by reciprocity the two must give the same power and the same centre of light,
each within its own noise. Tolerances: 4 σ of the render's scatter from seed to seed at the
samples used (measured over ten seeds: stated beside each), combined with 4 σ of the reference's
own Monte Carlo noise (which it returns).

With diffraction on, the render draws the double pass's aberrated far field instead
(:mod:`avubench.scenes.double_pass`: the thin lens of the same EFL and pupil traces the scene, each
sample moved onto the double pass's centre of light and drawn from its table, the power set to
its); the same reference checks it, with diffraction off the full trace through every surface.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.optics.arrays import NUMPY
from avubench.optics.forward import predict_spot
from avubench.optics.lens.spot import spot
from avubench.optics.lens.trace import Rays
from avubench.scenes.double_pass import thin_lens_power_W, thin_lens_stand_in
from avubench.scenes.layout import layout
from avubench.scenes.objective import LensReticle, objective_of
from avubench.scenes.render import double_pass_drawn, light_centre_px, render_frame

LENS = "star-camera-real-objective"
#: Geometric optics, a perfect mirror (its coating's reflectance would only scale both sides).
PLAIN = ["render.spp=4489", "sensor_models.diffraction=false", "effects.reflectance=false"]
SMALL = ["camera.width_px=160", "camera.height_px=160", *PLAIN]
#: The render's scatter from seed to seed on the small bench at 67² samples a pixel (ten seeds,
#: design attitude): the centre of light 0.0072 px (the larger axis), the power 0.34 %. The
#: double Gauss's spot at its paraxial focus plus 25 µm is large (double-pass spherical
#: aberration, about 2 px RMS), hence more than the thin lens's 0.002 px.
RENDER_SIGMA_PX, RENDER_SIGMA_POWER = 0.0072, 0.0034
#: The same at 134² samples a pixel, 3000″ off on ψ (the return clipped to 69 %): 0.0055 px, 0.25 %.
RENDER_SIGMA_PX_4X, RENDER_SIGMA_POWER_4X = 0.0055, 0.0025
#: With diffraction on (the drawn double pass), 67² samples a pixel, ten seeds: the small bench at
#: the design attitude 0.00053 px, 0.034 %; the default CCD, 3000″ on ψ, 0.0010 px, 0.042 % (the
#: thin lens's samples of the reticle's sharp image, each moved by one stratified draw from the table).
DRAWN_SIGMA = {0: (0.00053, 0.00034), 3000: (0.0010, 0.00042)}


def forward_light(inst, n=1_000_000, seed=0):
    """``(power W, (x, y) px, σ of the centre px, relative σ of the power)`` of the light the CCD of
    ``inst`` receives, by ``n`` rays traced forward from the reticle (module docstring); with a
    spectrum (``inst.source.spectrum``), each ray at its own wavelength drawn from it."""
    lay = layout(inst, inst.gimbal)
    src = LensReticle.of(inst, lay)
    ob, ret, cam = src.objective, inst.source.reticle, inst.camera
    rng = np.random.default_rng(seed)
    rr, ph = ret.diameter_m / 2.0 * np.sqrt(rng.random(n)), 2.0 * np.pi * rng.random(n)
    qx, qy = ret.centre_m[0] + rr * np.cos(ph), ret.centre_m[1] + rr * np.sin(ph)
    rs = ob.sample_radius_m(math.hypot(*ret.centre_m) + ret.diameter_m)
    ra, pa = rs * np.sqrt(rng.random(n)), 2.0 * np.pi * rng.random(n)
    if inst.source.spectrum is not None:
        ob = dataclasses.replace(ob, trace_nm=inst.source.spectrum.sample(rng.random(n)))
    out, g = ob.reverse(NUMPY, qx, qy, ob.reticle_z_m, ra * np.cos(pa), ra * np.sin(pa),
                        clip=inst.effects.vignetting)  # fmt: skip
    w = np.where(out.alive, math.pi * rs * rs * g * out.throughput, 0.0)
    o = np.stack(ob.po_point(out.x, out.y, out.z))
    d = np.stack(ob.po_direction(out.dx, out.dy, out.dz))
    C = lay.C_PO_O
    c, nrm = C @ (lay.reflector.centre_O - lay.pupil_O), C @ lay.reflector.normal_O
    t = np.einsum("i,ij->j", nrm, c[:, None] - o) / np.einsum("i,ij->j", nrm, d)
    hit = o + t * d
    rel = hit - c[:, None]
    on = (t > 0.0) & (np.einsum("ij,ij->j", rel, rel) <= lay.mirror_half_size_m**2)
    back = d - 2.0 * np.einsum("i,ij->j", nrm, d) * nrm[:, None]
    rays = Rays(*ob.po_point(*hit), *ob.po_direction(*back), on & out.alive, np.ones(n), np.zeros(n))
    # The CCD side is the pupil's, clipped with vignetting off too (as the thin lens draws it).
    land = ob.forward(NUMPY, rays, ob.image_z_m, clip=True)
    W = np.where(land.alive, w * land.throughput, 0.0)
    x, y = cam.ccd_to_pixel_xy(land.x, land.y)
    lit = W > 0.0
    W, x, y = W[lit], x[lit], y[lit]
    cx, cy = float(W @ x / W.sum()), float(W @ y / W.sum())
    sigma_px = max(math.sqrt(np.sum(W**2 * (v - m) ** 2)) / W.sum() for v, m in ((x, cx), (y, cy)))
    mean = W.sum() / n
    sigma_power = math.sqrt(np.sum(W**2) / n - mean**2) / math.sqrt(n) / mean
    return src.peak_radiance_W_m2_sr * ret.area_m2 * mean, (cx, cy), sigma_px, sigma_power


def _power_W(frame, inst) -> float:
    p = inst.camera.pixel_pitch_m
    return float(frame.irradiance.astype(np.float64).sum()) * p * p


def _rms_radius_px(irradiance) -> float:
    im = irradiance.astype(np.float64)
    cx, cy = light_centre_px(im)
    rows, cols = np.indices(im.shape)
    return float(np.sqrt(np.sum(im * ((cols - cx) ** 2 + (rows - cy) ** 2)) / im.sum()))


def _tolerances(render_px, render_power, mc_px, mc_power) -> tuple[float, float]:
    return 4.0 * math.hypot(render_px, mc_px), 4.0 * math.hypot(render_power, mc_power)


def test_the_lens_render_gives_the_power_and_centre_the_forward_trace_gives():
    bench = load_bench(LENS, SMALL)
    inst, settings = bench.render_inputs()
    power, centre, mc_px, mc_power = forward_light(inst)
    tol_px, tol_power = _tolerances(RENDER_SIGMA_PX, RENDER_SIGMA_POWER, mc_px, mc_power)
    frame = render_frame(inst, settings)
    assert _power_W(frame, inst) / power - 1.0 == pytest.approx(0.0, abs=tol_power)
    assert np.allclose(light_centre_px(frame.irradiance), centre, rtol=0, atol=tol_px)
    # The returned light is the beam's power (10 pW leave the lens) less the way back's Fresnel
    # losses at eight glass–air surfaces, uncoated (about 41 %): not the thin lens's.
    thin = load_bench(None, SMALL).render_inputs()
    assert 0.5 < power / inst.source.power_W < 0.65
    assert _power_W(render_frame(*thin), thin[0]) / thin[0].source.power_W > 0.95


def test_at_the_design_attitude_the_light_sits_on_the_traced_chief_ray():
    # The mirror 25 mm from the pupil: the return walks off the outgoing beam by micrometres, so
    # neither the clipping nor the outgoing beam's spherical aberration moves the light.
    bench = load_bench(LENS, [*SMALL, "mirror.distance_mm=25"])
    inst, settings = bench.render_inputs()
    frame = render_frame(inst, settings)
    cam, ob = inst.camera, objective_of(inst)
    u = cam.pixel_to_direction(np.asarray(frame.spots["main"]))  # the return's direction, ПО frame
    s = spot(ob.lens, (-u[0] / u[2], -u[1] / u[2]), ob.wavelength_nm, defocus_m=ob.defocus_m)
    chief = cam.ccd_to_pixel_xy(*s.chief_m)
    assert np.allclose(light_centre_px(frame.irradiance), chief, rtol=0, atol=4.0 * RENDER_SIGMA_PX)


@pytest.mark.slow
def test_off_axis_the_lens_render_follows_the_trace_not_the_thin_lens():
    # 3000″ on ψ: the spot 112 px off the axis, the return clipped to 69 % by the stop and the
    # elements. The thin lens of the same EFL and entrance pupil puts the light elsewhere: the real
    # lens's distortion, its aberrations on both passes and where each surface clips the beam.
    over = [*PLAIN, "render.spp=17956", "gimbal.offset_psi_arcsec=3000"]
    lens = load_bench(LENS, over)
    inst, settings = lens.render_inputs()
    power, centre, mc_px, mc_power = forward_light(inst, n=2_000_000)
    tol_px, tol_power = _tolerances(RENDER_SIGMA_PX_4X, RENDER_SIGMA_POWER_4X, mc_px, mc_power)
    frame = render_frame(inst, settings)
    got = np.asarray(light_centre_px(frame.irradiance))
    assert _power_W(frame, inst) / power - 1.0 == pytest.approx(0.0, abs=tol_power)
    assert np.allclose(got, centre, rtol=0, atol=tol_px)
    same = [f"camera.{k}={getattr(lens.camera, k)!r}" for k in ("focal_length_mm", "entrance_pupil_mm")]
    thin = load_bench(None, [*over, *same]).render_inputs()
    thin_centre = np.asarray(light_centre_px(render_frame(*thin).irradiance))
    assert np.hypot(*(got - thin_centre)) > 3.0 * tol_px


def test_with_a_spectrum_each_path_is_traced_at_its_own_wavelength(tmp_path):
    # Two narrow lines, 480 and 820 nm, in equal power: the render traces each path at the wavelength
    # it draws, so its power and centre of light are the forward trace's with the same spectrum, and
    # the lens's longitudinal colour (each line focused off the CCD) widens the spot: its RMS radius
    # 5.8 px where the design wavelength's is 2.1 px (at the design attitude, near the axis, the lateral
    # colour moves the centre by 0.01 px only).
    table = tmp_path / "two-lines.csv"
    table.write_text("nm, relative_power\n475, 0\n480, 1\n485, 0\n815, 0\n820, 1\n825, 0\n", encoding="utf-8")
    both = load_bench(LENS, [*SMALL, 'source.spectrum="table"', f"source.spectrum_csv={str(table)!r}"])
    inst, settings = both.render_inputs()
    power, centre, mc_px, mc_power = forward_light(inst)
    tol_px, tol_power = _tolerances(RENDER_SIGMA_PX, RENDER_SIGMA_POWER, mc_px, mc_power)
    frame = render_frame(inst, settings)
    got = np.asarray(light_centre_px(frame.irradiance))
    assert _power_W(frame, inst) / power - 1.0 == pytest.approx(0.0, abs=tol_power)
    assert np.allclose(got, centre, rtol=0, atol=tol_px)
    # The spot's width and the seed's frame need no such precision: 20² samples a pixel.
    mono = render_frame(*load_bench(LENS, SMALL).render_inputs(), spp=400)
    assert _rms_radius_px(frame.irradiance) > 2.0 * _rms_radius_px(mono.irradiance)
    # The same seed, the same frame.
    again = render_frame(inst, settings, spp=400)
    assert np.array_equal(render_frame(inst, settings, spp=400).irradiance, again.irradiance)


@pytest.mark.parametrize("psi_arcsec", [0, 3000])
def test_with_diffraction_the_drawn_double_pass_gives_the_forward_traces_power_and_centre(psi_arcsec):
    # At 3000″ the return is clipped to 69 % and its table's own centroid lies 0.04 px off the
    # traced centre of light: the render must place the light by the trace, not by the table.
    size = ["camera.width_px=160", "camera.height_px=160"] if psi_arcsec == 0 else []
    over = [*size, "render.spp=4489", "effects.reflectance=false", f"gimbal.offset_psi_arcsec={psi_arcsec}"]
    inst, settings = load_bench(LENS, over).render_inputs()
    power, centre, mc_px, mc_power = forward_light(inst)
    tol_px, tol_power = _tolerances(*DRAWN_SIGMA[psi_arcsec], mc_px, mc_power)
    frame = render_frame(inst, settings)
    assert frame.diffraction_pupil == "double_pass"
    assert _power_W(frame, inst) / power - 1.0 == pytest.approx(0.0, abs=tol_power)
    assert np.allclose(light_centre_px(frame.irradiance), centre, rtol=0, atol=tol_px)


@pytest.mark.slow  # three full traces behind the double Gauss: about 10 s
def test_the_drawn_double_pass_has_the_full_traces_shape_not_only_its_centre(monkeypatch):
    # 300″ on φ: the double pass's coma makes the spot lopsided. The drawn frame must differ from the
    # full trace's (every surface traced, Airy draws) by no more than two full traces of other seeds
    # differ from each other, and a little: a drawn spot turned by a half turn (its coma pointing the
    # wrong way, its centre still placed right) was 3x that apart.
    import avubench.scenes.render as render

    over = ["render.spp=4489", "effects.reflectance=false", "gimbal.offset_phi_arcsec=300"]
    inst, settings = load_bench(LENS, over).render_inputs()
    drawn = render_frame(inst, settings, seed=1)
    assert drawn.diffraction_pupil == "double_pass"
    monkeypatch.setattr(render, "double_pass_drawn", lambda *args: False)
    full = [render_frame(inst, settings, seed=k).irradiance.astype(float) for k in (1, 2, 3)]

    def apart(a, b):
        return float(np.abs(a / a.sum() - b / b.sum()).sum())

    floor = apart(full[0], full[1])  # the full trace's own render noise, 0.048 here
    assert apart(drawn.irradiance.astype(float), full[2]) < 1.5 * floor


def test_a_spectrum_keeps_the_full_trace_with_diffraction_on():
    # The drawn double pass's table is one wavelength's: a spectrum's colour needs each path traced.
    on = ["sensor_models.diffraction=true"]
    mono = load_bench(LENS, on).render_inputs()
    led = load_bench(LENS, [*on, 'source.spectrum="table"']).render_inputs()
    assert double_pass_drawn(*mono) and not double_pass_drawn(*led)


def test_the_stand_ins_power_is_what_its_trace_returns():
    # 3000″ on ψ: the return's shear moves the thin lens's cos⁴ beam profile, by 3.5 % here; the
    # closed form the double pass's power is set against must follow the traced frame.
    over = ["render.spp=4489", "effects.reflectance=false", "sensor_models.diffraction=false",
            "gimbal.offset_psi_arcsec=3000"]  # fmt: skip
    lens, settings = load_bench(LENS, over).render_inputs()
    inst = thin_lens_stand_in(lens)
    lay = layout(inst, inst.gimbal)
    image = predict_spot(inst.geometry, inst.gimbal, inst.camera, inst.reticle_m).spot_px
    expected = thin_lens_power_W(inst, lay, (image[0], image[1]))
    assert expected / inst.source.power_W < 0.98
    got = _power_W(render_frame(inst, settings), inst)
    assert got / expected - 1.0 == pytest.approx(0.0, abs=4.0 * RENDER_SIGMA_POWER)
