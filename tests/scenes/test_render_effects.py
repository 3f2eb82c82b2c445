"""Each optical effect of the render against its physics: vignetting, ghost, reflectance, figure.

Expected values come from independent calculations: the geometric overlap of the beam with
the mirror and the pupil (:func:`optics.vignetting.returned_fraction`), Fresnel's equations at
normal incidence, the analytic spot image of the ghost's effective normal, and the focal
shift of a curved mirror.
"""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.optics.forward import source_direction
from avubench.optics.spot_image import spot_image
from avubench.scenes.layout import layout
from avubench.scenes.materials import conductor_ior, normal_reflectance
from avubench.scenes.render import render_frame
from avubench.scenes.source import CollimatedSource
from avubench.scenes.validate import centroid, geometric_fraction
from tests.scenes.conftest import small_bench

PERFECT = "effects.reflectance=false"


def _flux(bench, **kw) -> float:
    return float(render_frame(*bench.render_inputs(), **kw).irradiance.astype(np.float64).sum())


@pytest.mark.parametrize(
    "clip",
    [
        ("mirror.offset_x_mm=25",),  # a disk mirror beside the beam
        ("mirror.diameter_mm=20",),  # a mirror smaller than the 25 mm beam
        ('mirror.shape="square"', "mirror.diameter_mm=20", "mirror.offset_y_mm=8"),
        ("gimbal.offset_phi_arcsec=3000",),  # a large tilt: the return shears off the pupil
    ],
    ids=["offset", "small", "square", "tilt"],
)
def test_vignetting_matches_the_geometric_overlap(clip):
    unclipped = _flux(small_bench(PERFECT, "effects.vignetting=false"))
    bench = small_bench(PERFECT, *clip)
    fraction = geometric_fraction(bench.instrument())
    assert 0.15 < fraction < 0.9  # the case really clips
    assert _flux(bench) / unclipped == pytest.approx(fraction, rel=0.02)


def test_the_unclipped_beam_keeps_all_its_power():
    # Flux conservation: a perfect mirror returns the source power, less the pupil shear.
    bench = small_bench(PERFECT)
    flux_W = _flux(bench) * (13e-6) ** 2
    assert flux_W == pytest.approx(
        bench.source.power_nw * 1e-9 * geometric_fraction(bench.instrument()), rel=0.002
    )


def test_a_return_sheared_off_the_pupil_brings_the_beams_power_that_comes_back():
    # 3000″ off the design attitude on ψ: the spot 110 px off axis, a third of the beam sheared
    # off the pupil. The CCD receives the source's power times the share of the beam, weighted by
    # its cos⁴ profile where it leaves the pupil, that re-enters it (energy conservation), to 0.1 %.
    # A smooth reticle and 199² samples a pixel: the render's noise in the flux is 0.04 % (seeds
    # 1–8: −0.04 … +0.06 %, mean +0.003 %); weighting the rays by cos⁴ about the CCD point instead
    # gave +0.8 %.
    bench = load_bench(
        overrides=[
            PERFECT, "sensor_models.diffraction=false", "gimbal.offset_psi_arcsec=3000",
            'source.reticle_shape="gaussian"', "render.spp=39601",
        ]
    )  # fmt: skip
    inst, settings = bench.render_inputs()
    frame = render_frame(inst, settings)
    assert np.hypot(*np.subtract(frame.spots["main"], inst.camera.c_px)) > 100
    fraction = geometric_fraction(inst)
    assert 0.5 < fraction < 0.8
    flux_W = float(frame.irradiance.astype(np.float64).sum()) * inst.camera.pixel_pitch_m**2
    assert flux_W / (bench.source.power_nw * 1e-9) == pytest.approx(fraction, rel=1e-3)


@pytest.mark.parametrize("material", ["Al", "Ag", "Au", "Cu", "Cr"])
def test_reflectance_by_material(material):
    perfect = _flux(small_bench(PERFECT))
    coated = _flux(small_bench(f'mirror.material="{material}"'))
    n, k = conductor_ior(material, 650.0)
    assert coated / perfect == pytest.approx(normal_reflectance(n, k), rel=2e-4)


def test_spectral_variant_agrees_with_rgb():
    rgb = _flux(small_bench())
    spectral = _flux(small_bench("render.spectral=true"))
    # Mitsuba's spectral table at 650 nm against our interpolation of the same table: 0.1 %.
    assert spectral / rgb == pytest.approx(1.0, rel=1e-3)


def test_second_surface_ghosts_land_where_the_wedge_puts_them():
    bench = small_bench(
        "effects.second_surface=true",
        "mirror.wedge_arcsec=600",
        "mirror.wedge_azimuth_deg=30",
        "effects.vignetting=false",
        "camera.defocus_um=0",
        'source.reticle_shape="gaussian"',
    )
    frame = render_frame(*bench.render_inputs(), spp=16129)
    img = frame.irradiance.astype(np.float64)
    lay, src = layout(bench.instrument()), CollimatedSource.of(bench.instrument())
    s_O = lay.C_PO_O.T @ source_direction(bench.camera_model(), bench.reticle_m())
    normals = lay.return_normals_O(s_O)
    fluxes = {}
    for name, (x, y) in frame.spots.items():
        x0, y0, r = round(x) - 5, round(y) - 5, 5
        got = centroid(img[y0 : y0 + 2 * r + 1, x0 : x0 + 2 * r + 1], x0, y0)
        ref = spot_image(
            bench.camera_model(), lay.pupil_radius_m, lay.C_PO_O @ normals[name],
            lay.C_PO_O @ (lay.reflector.centre_O - lay.pupil_O), src.reticle, 1.0,
            (x0, y0, 2 * r + 1, 2 * r + 1),
        )  # fmt: skip
        want = centroid(ref, x0, y0)
        # The ghosts get a few % of the samples, so their render noise is the larger.
        tol = 0.003 if name == "main" else 0.015
        assert np.hypot(got[0] - want[0], got[1] - want[1]) <= tol, name
        fluxes[name] = got[2]
    # The ghost sits 2·n·w from the main spot (METHOD-free check of the wedge's size).
    gap = np.hypot(*np.subtract(frame.spots["ghost"], frame.spots["main"]))
    assert gap == pytest.approx(2 * 1.5145 * 600 / 53.6273, rel=0.01)
    n, k = conductor_ior("Al", 650.0)
    r_front = ((1.5145 - 1) / (1.5145 + 1)) ** 2
    r_back = normal_reflectance(n / 1.5145, k / 1.5145)
    main = (1 - r_front) ** 2 * r_back
    assert fluxes["ghost"] / fluxes["main"] == pytest.approx(r_front / main, rel=0.02)
    assert fluxes["ghost2"] / fluxes["main"] == pytest.approx(r_back * r_front, rel=0.02)


def _second_moments(img):
    img = np.asarray(img, dtype=np.float64)
    x, y, total = centroid(img)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    dx, dy = cols - x, rows - y
    return (
        np.array(
            [[(img * dx * dx).sum(), (img * dx * dy).sum()], [(img * dx * dy).sum(), (img * dy * dy).sum()]]
        )
        / total
    )


def _focal_shift_um(sag_nm: float, radius_m: float = 0.02, distance_m: float = 0.25) -> float:
    """Sag s at the edge of a mirror of radius a: curvature 2s/a², a return of vergence
    V = 4s/a² at the mirror and V/(1 − L·V) at the objective, L away, which focuses it
    f²·V/(1 − L·V) nearer: the CCD then sits that far behind focus."""
    V = 4 * sag_nm * 1e-9 / radius_m**2
    return 0.05**2 * V / (1 - distance_m * V) * 1e6


def _moments(*overrides: str) -> np.ndarray:
    frame = render_frame(
        *small_bench("effects.vignetting=false", "render.roi_margin_px=4", *overrides).render_inputs()
    )
    return _second_moments(frame.irradiance)


def test_figure_power_acts_as_the_focal_shift_of_a_curved_mirror():
    P_nm = 5000.0
    curved = _moments("camera.defocus_um=0", "effects.figure_error=true", f"mirror.figure_power_nm={P_nm}",
                      "mirror.figure_astig_nm=0")  # fmt: skip
    flat = _moments(f"camera.defocus_um={_focal_shift_um(P_nm)}")
    assert np.trace(curved) == pytest.approx(np.trace(flat), rel=0.02)
    # ... while the flat mirror at focus gives a much smaller spot.
    assert np.trace(_moments("camera.defocus_um=0")) < 0.5 * np.trace(curved)


def test_figure_astigmatism_elongates_the_spot():
    # With the CCD on one line focus, the spot is a line across the other.
    A_nm = 3000.0
    m = _moments(f"camera.defocus_um={_focal_shift_um(A_nm)}", "effects.figure_error=true",
                 "mirror.figure_power_nm=0", f"mirror.figure_astig_nm={A_nm}")  # fmt: skip
    lo, hi = np.linalg.eigvalsh(m)
    assert hi > 3.0 * lo


def test_housing_stray_light_matches_its_etendue():
    # A large tilt shears 28 % of the return off the pupil onto a white housing face. The face
    # glows with ρ/π·E; the pupil, seen from it through the mirror 2L away, takes the étendue
    # πR²·πR²/(2L)² of the glowing area πR²·(1 − f): Φ = ρ·E·(1 − f)·πR²·R²/(4L²).
    common = ["camera.width_px=400", "camera.height_px=400", PERFECT, "gimbal.offset_phi_arcsec=3000",
              "camera.housing_reflectance=1.0", "camera.housing_diameter_mm=200"]  # fmt: skip
    dark = render_frame(*small_bench(*common).render_inputs(), full=True, spp=49).irradiance.astype(
        np.float64
    )
    glow = render_frame(*small_bench(*common, "effects.stray_light=true").render_inputs(), full=True, spp=49)
    stray = glow.irradiance.astype(np.float64) - dark
    f = geometric_fraction(small_bench(*common).instrument())
    R, L, P = 0.0125, 0.25, small_bench().source.power_nw * 1e-9
    expected = P * (1 - f) * R**2 / (4 * L**2)
    assert stray.sum() * (13e-6) ** 2 == pytest.approx(expected, rel=0.05)
    assert np.count_nonzero(stray > 0) > 0.3 * stray.size  # a broad halo, far out of focus
