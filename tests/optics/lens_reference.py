"""The lens validation against an independent lens code, optiland: the cases and their figures.

``tests/optics/test_lens_optiland.py`` asserts them; ``benchmarks/lens_validation.py`` prints
them. Each shipped design (the double Gauss and the Cooke triplet) is rebuilt in optiland from
the same prescription (its glasses from optiland's own copy of the makers' catalogues) and
compared at the default bench's wavelength, at the axis, mid-field and the corner of the
default CCD (field slopes along the diagonal that put the paraxial image there).

Lengths in the rows: mm for the focal figures, px (the default bench's pitch) for positions,
µm for spot radii; the wavefront (OPD over the exit pupil) in waves.

The PSF (the far field of the pupil function, :mod:`avubench.optics.lens.pupil` through
:func:`avubench.scenes.farfield.pupil_far_field`) against optiland's scalar FFT PSF
(``ScalarFFTPSF``, :data:`OPTILAND_PSF_RAYS` across the pupil zero-padded to
:data:`OPTILAND_PSF_GRID`: its pixel λF_w/4, 0.025–0.064 px, its encircled energy and centroid
within 1e-4 of twice the rays and grid), both about the chief ray through the paraxial pupil's
centre, without Fresnel losses (optiland's scalar PSF has none), each pixel or cell spread over
its square (:func:`avubench.scenes.farfield.encircled`): the encircled energy at
:data:`PSF_RADII_PX` about the chief ray's image, and the centroid of the light within
:data:`PSF_WINDOW_PX` of it (a whole-plane centroid hangs on how far the 1/r³ wings are taken).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from importlib.resources import files

import numpy as np

from avubench.optics.lens.glass import AIR, glass
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import Prescription, load_lens
from avubench.optics.lens.pupil import pupil_function
from avubench.optics.lens.spot import polychromatic_spot, pupil_grid, spot
from avubench.optics.lens.wavefront import wavefront
from avubench.optics.spectrum import Spectrum, read_curve, shipped_spectrum
from avubench.scenes.farfield import encircled, pupil_far_field

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

_DEFAULT = tomllib.loads(files("avubench.bench").joinpath("default.toml").read_text(encoding="utf-8"))
#: The default bench's pixel pitch (m), CCD half-width (m) and source wavelength (nm).
PITCH_M = _DEFAULT["camera"]["pixel_pitch_um"] * 1e-6
HALF_WIDTH_M = 0.5 * _DEFAULT["camera"]["width_px"] * PITCH_M
WAVELENGTH_NM = float(_DEFAULT["source"]["wavelength_nm"])
DESIGNS = ("double-gauss-50", "cooke-triplet-50")
FIELDS = {"axis": 0.0, "mid-field": 0.5, "corner": 1.0}
N_PUPIL = 48
#: The polychromatic rows' spectrum: the shipped red LED (optics/spectrum.py) cut into this many bands.
BANDS = 5
#: The Fraunhofer F and C lines (nm): the corner's lateral colour over the visible, beside the LED's.
F_C_NM = (486.1327, 656.2725)
#: The polychromatic centroid's and the lateral colour's tolerance, px (the issue's).
POLY_TOL_PX = 0.002


def led_bands() -> tuple[np.ndarray, np.ndarray]:
    """The wavelengths (nm) and weights of the shipped red LED's :data:`BANDS` bands."""
    led = Spectrum("table", WAVELENGTH_NM, table=read_curve(shipped_spectrum(), "relative power"))
    return led.bands(BANDS)


#: optiland's FFT PSF: rays across the pupil, and the zero-padded grid (pixel λF_w / 4).
OPTILAND_PSF_RAYS = 512
OPTILAND_PSF_GRID = 2048
#: The PSF's encircled energy radii (px) about the chief ray's image, and its centroid's window (px).
PSF_RADII_PX = (1.0, 2.0, 3.0)
PSF_WINDOW_PX = 5.0


def optiland_model(lens: Prescription, wavelength_nm: float, image_distance_m: float, max_field_deg: float):
    """The prescription as an optiland ``Optic`` (mm), aperture floating by the stop's size, its image
    surface ``image_distance_m`` behind the last vertex, one angle field of ``max_field_deg``."""
    from optiland.materials import Material
    from optiland.optic import Optic
    from optiland.physical_apertures import RadialAperture

    op = Optic()
    op.surfaces.add(index=0, radius=math.inf, thickness=math.inf)
    last = len(lens.surfaces) - 1
    for i, s in enumerate(lens.surfaces):
        kw = {
            "index": i + 1,
            "radius": s.radius_m * 1e3,
            "thickness": (image_distance_m if i == last else s.thickness_m) * 1e3,
            "is_stop": s.stop,
            "conic": s.conic,
            "aperture": RadialAperture(r_max=s.semi_diameter_m * 1e3),
        }
        if s.glass != AIR:
            kw["material"] = Material(s.glass, glass(s.glass).maker.lower())
        if s.aspheric:
            kw["surface_type"] = "even_asphere"
            kw["coefficients"] = [0.0] + [a * 1e-3 ** (2 * j + 3) for j, a in enumerate(s.aspheric)]
        op.surfaces.add(**kw)
    op.surfaces.add(index=last + 2)
    op.set_aperture(
        aperture_type="float_by_stop_size", value=2e3 * lens.surfaces[lens.stop_index].semi_diameter_m
    )
    op.fields.set_type(field_type="angle")
    op.fields.add(y=max_field_deg)
    op.wavelengths.add(value=wavelength_nm * 1e-3, is_primary=True)
    return op


@dataclass(frozen=True)
class Row:
    """One compared figure: ours, optiland's, and the tolerance on their difference (``relative``:
    on the difference over the reference)."""

    design: str
    quantity: str
    unit: str
    ours: float
    reference: float
    tolerance: float
    relative: bool = False

    @property
    def difference(self) -> float:
        return self.ours - self.reference

    @property
    def holds(self) -> bool:
        d = abs(self.difference)
        return d <= self.tolerance * (abs(self.reference) if self.relative else 1.0)


def _f(v: object) -> float:
    """A float of optiland's scalar or one-element array."""
    return float(np.asarray(v).ravel()[0])


def _optiland_trace(op, hx, hy, px, py, wavelength_nm):
    op.trace_generic(hx, hy, np.asarray(px, float), np.asarray(py, float), wavelength_nm * 1e-3)
    sg = op.surfaces
    return sg.x, sg.y, sg.intensity


def _optiland_chief(op, hx, hy, stop, wavelength_nm):
    """Optiland's real chief ray (Newton on its own trace to the stop's centre): its image point, mm."""
    p, h = np.zeros(2), 1e-6
    for _ in range(20):
        pts = np.array([p, p + (h, 0.0), p + (0.0, h)])
        x, y, _ = _optiland_trace(op, hx, hy, pts[:, 0], pts[:, 1], wavelength_nm)
        f = np.array([x[stop][0], y[stop][0]])
        J = np.array([[x[stop][1] - f[0], x[stop][2] - f[0]], [y[stop][1] - f[1], y[stop][2] - f[1]]]) / h
        step = np.linalg.solve(J, f)
        p = p - step
        if np.max(np.abs(step)) < 1e-14:
            break
    x, y, _ = _optiland_trace(op, hx, hy, [p[0]], [p[1]], wavelength_nm)
    return float(x[-1][0]), float(y[-1][0])


def _optiland_opd_waves(op, hx, hy, px, py, field_tan, epd_mm, wavelength_nm):
    """Optiland's OPD (waves) of the rays through ``(px, py)``: its own paths, its own reference
    sphere (centred on its chief ray's image point, through its exit-pupil point), the path from its
    launch plane (normal to the axis) turned into the path from the wave's plane."""
    from optiland.wavefront.reference_geometry import SphericalReference

    wl = wavelength_nm * 1e-3  # µm
    c = op.trace_generic(hx, hy, np.zeros(1), np.zeros(1), wl)
    xp = [_f(v) for v in op.paraxial.exit_pupil_point_gcs()]
    centre = (_f(c.x), _f(c.y), _f(c.z))
    R = math.sqrt(sum((a - b) ** 2 for a, b in zip(centre, xp, strict=True)))
    ref = SphericalReference(centre, R)
    chief = _f(c.opd) - _f(ref.path_length(c, 1.0))
    r = op.trace_generic(hx, hy, px, py, wl)
    tx, ty = field_tan
    launch = 0.5 * epd_mm * (px * tx + py * ty) / math.sqrt(tx * tx + ty * ty + 1.0)
    opl = np.asarray(r.opd - ref.path_length(r, 1.0)) + launch
    alive = np.asarray(op.surfaces.intensity[-1]) > 0.0
    return np.where(alive, (chief - opl) * 1e3 / wl, np.nan)


def _optiland_psf(op, hx, hy, wavelength_nm):
    """optiland's scalar FFT PSF at the field ``(hx, hy)`` (module docstring): ``(encircled energies at
    PSF_RADII_PX, centroid (x, y) within PSF_WINDOW_PX)``, px about its chief ray's image."""
    from optiland.psf.fft import ScalarFFTPSF
    from optiland.utils import get_working_FNO

    wl = wavelength_nm * 1e-3  # µm
    psf = ScalarFFTPSF(op, (hx, hy), wl, num_rays=OPTILAND_PSF_RAYS, grid_size=OPTILAND_PSF_GRID)
    image = np.asarray(psf.psf, dtype=float)
    image /= image.sum()
    # Its pixel: λ F_w / Q, Q = grid / (rays − 1) (optiland's own _get_psf_units); zero frequency at
    # grid/2 after fftshift, rows along y.
    fno = _f(get_working_FNO(op, (hx, hy), wl))
    step = wl * 1e-6 * fno * (OPTILAND_PSF_RAYS - 1) / OPTILAND_PSF_GRID / PITCH_M
    k = (np.arange(OPTILAND_PSF_GRID) - OPTILAND_PSF_GRID // 2) * step
    x, y = (v.ravel() for v in np.meshgrid(k, k))
    mass = image.ravel()
    ee = [encircled(mass, x, y, step, r) for r in PSF_RADII_PX]
    win = np.where(np.hypot(x, y) <= PSF_WINDOW_PX, mass, 0.0)
    return ee, (float(win @ x) / win.sum(), float(win @ y) / win.sum())


def _our_psf(lens, field, wavelength_nm, par):
    """Ours as :func:`_optiland_psf` gives optiland's: the chief ray through the paraxial pupil's centre,
    no Fresnel loss."""
    pf = pupil_function(lens, field, wavelength_nm, aim_chief=False, fresnel=False, par=par)
    ff = pupil_far_field(pf.field, pf.unit_m / PITCH_M, pf.flux, pf.reach_units, pf.subsample)
    return [ff.encircled_energy(r) for r in PSF_RADII_PX], ff.centroid_px(PSF_WINDOW_PX)


def validation_rows(design: str, wavelength_nm: float = WAVELENGTH_NM) -> list[Row]:
    """Every compared figure of one shipped design (module docstring)."""
    lens = load_lens(design)
    par = paraxial_figures(lens, wavelength_nm)
    t_corner = HALF_WIDTH_M / par.efl_m
    max_deg = math.degrees(math.atan(t_corner))
    op = optiland_model(lens, wavelength_nm, par.bfl_m, max_deg)
    ref = op.paraxial
    mm = 1e3

    def rel(quantity: str, ours_m: float, reference_mm: float) -> Row:
        return Row(design, quantity, "mm", ours_m * mm, reference_mm, 1e-6, True)

    rows = [
        rel("EFL", par.efl_m, _f(ref.f2())),
        rel("BFL", par.bfl_m, par.bfl_m * mm + _f(ref.F2())),
        rel("FFL", par.ffl_m, -_f(ref.F1())),
        rel("entrance pupil diameter", par.entrance_pupil_diameter_m, _f(ref.EPD())),
        rel("entrance pupil position", par.entrance_pupil_z_m, _f(ref.EPL())),
        rel("exit pupil diameter", par.exit_pupil_diameter_m, abs(_f(ref.XPD()))),
        rel("exit pupil position", par.exit_pupil_z_m, _f(ref.XPL()) + par.bfl_m * mm),
    ]
    px_per_mm = 1e-3 / PITCH_M
    px, py = pupil_grid(N_PUPIL)
    stop = lens.stop_index + 1
    for label, frac in FIELDS.items():
        t = frac * t_corner
        field = (t, t)
        s = spot(lens, field, wavelength_nm, n_pupil=N_PUPIL, par=par)
        hx = hy = math.degrees(math.atan(t)) / max_deg
        cx, cy = _optiland_chief(op, hx, hy, stop, wavelength_nm)
        x, y, i = _optiland_trace(op, hx, hy, px, py, wavelength_nm)
        ok = i[-1] > 0.0
        xo, yo = x[-1][ok], y[-1][ok]
        rms_o = float(np.sqrt(np.mean((xo - xo.mean()) ** 2 + (yo - yo.mean()) ** 2)))
        c = s.centroid_m
        k = mm * px_per_mm  # m → px
        tol = 0.01 * max(s.rms_radius_m * k, 1e-9)  # 1 % of the spot's RMS radius, px
        rows += [
            Row(
                design, f"{label}: chief ray x (from the axis)", "px", s.chief_m[0] * k, cx * px_per_mm, 1e-3
            ),
            Row(
                design, f"{label}: chief ray y (from the axis)", "px", s.chief_m[1] * k, cy * px_per_mm, 1e-3
            ),
            Row(design, f"{label}: rays through", "", float(len(s.x_m)), float(ok.sum()), 0.0),
            Row(design, f"{label}: spot centroid x", "px", c[0] * k, float(xo.mean()) * px_per_mm, tol),
            Row(design, f"{label}: spot centroid y", "px", c[1] * k, float(yo.mean()) * px_per_mm, tol),
            Row(design, f"{label}: spot RMS radius", "µm", s.rms_radius_m * 1e6, rms_o * 1e3, 0.01, True),
        ]
        # The wavefront, about the chief ray through the paraxial pupil's centre (as optiland takes it).
        w = wavefront(lens, field, wavelength_nm, pupil=(px, py), aim_chief=False, par=par)
        wo = _optiland_opd_waves(op, hx, hy, px, py, field, par.entrance_pupil_diameter_m * mm, wavelength_nm)
        same = np.isfinite(w.opd_waves) == np.isfinite(wo)
        ok_w = np.isfinite(wo)
        worst = float(np.max(np.abs(w.opd_waves[ok_w] - wo[ok_w]))) if same.all() else math.inf
        rms_wo = float(np.sqrt(np.mean((wo[ok_w] - wo[ok_w].mean()) ** 2)))
        rows += [
            Row(design, f"{label}: OPD RMS", "waves", w.rms_waves, rms_wo, 0.01, True),
            Row(design, f"{label}: OPD, largest ray difference", "waves", worst, 0.0, 1e-4),
        ]
        # The PSF: the far field of the pupil function against optiland's FFT PSF.
        (ee, c), (ee_o, c_o) = (
            _our_psf(lens, field, wavelength_nm, par),
            _optiland_psf(op, hx, hy, wavelength_nm),
        )
        rows += [
            Row(design, f"{label}: PSF encircled energy, {r:g} px", "", e, e_o, 0.01, True)
            for r, e, e_o in zip(PSF_RADII_PX, ee, ee_o, strict=True)
        ]
        rows += [
            Row(design, f"{label}: PSF centroid {axis}", "px", c[i], c_o[i], 2e-3)
            for i, axis in enumerate("xy")
        ]
    return rows + polychromatic_rows(design, wavelength_nm)


def _optiland_centroids(op, hx, hy, px, py) -> tuple[np.ndarray, np.ndarray]:
    """Optiland's spot centroid (mm) at each wavelength of its list, and the weights it holds."""
    cs = []
    for wl_um in op.wavelengths.get_wavelengths():
        x, y, i = _optiland_trace(op, hx, hy, px, py, wl_um * 1e3)
        ok = i[-1] > 0.0
        cs.append((float(x[-1][ok].mean()), float(y[-1][ok].mean())))
    return np.array(cs), np.asarray(op.wavelengths.weights, dtype=float)


def _xy_rows(design: str, quantity: str, ours_px: np.ndarray, reference_px: np.ndarray) -> list[Row]:
    """The x and y rows of a figure in px (``quantity`` with ``{}`` for the axis), to :data:`POLY_TOL_PX`."""
    return [
        Row(design, quantity.format(a), "px", float(ours_px[j]), float(reference_px[j]), POLY_TOL_PX)
        for j, a in enumerate("xy")
    ]


def polychromatic_rows(design: str, wavelength_nm: float = WAVELENGTH_NM) -> list[Row]:
    """The spectrum's rows of one design: at the axis, mid-field and corner the polychromatic centroid
    (the red LED's bands, :func:`led_bands`, on the image plane of ``wavelength_nm``) against optiland's
    spots at the same wavelengths weighted by the weights its own wavelength list holds (its
    ``SpotDiagram`` centroids the primary wavelength only), and at the corner the lateral colour: the
    longest band's centroid minus the shortest's, and the C line's minus the F line's."""
    lens = load_lens(design)
    par = paraxial_figures(lens, wavelength_nm)
    t_corner = HALF_WIDTH_M / par.efl_m
    max_deg = math.degrees(math.atan(t_corner))
    nm, weights = led_bands()
    op = optiland_model(lens, wavelength_nm, par.bfl_m, max_deg)
    op.wavelengths[0].weight = 0.0  # the primary (the design wavelength) sets the pupil and image plane
    for w_nm, g in zip(nm, weights, strict=True):
        op.wavelengths.add(value=float(w_nm) * 1e-3, weight=float(g))
    fc = optiland_model(lens, wavelength_nm, par.bfl_m, max_deg)
    for w_nm in F_C_NM:
        fc.wavelengths.add(value=w_nm * 1e-3)
    px, py = pupil_grid(N_PUPIL)
    k = 1e-3 / PITCH_M  # mm → px
    rows = []
    for label, frac in FIELDS.items():
        t = frac * t_corner
        hx = hy = math.degrees(math.atan(t)) / max_deg
        ours = polychromatic_spot(lens, (t, t), nm, weights, wavelength_nm, n_pupil=N_PUPIL)
        cs, ws = _optiland_centroids(op, hx, hy, px, py)
        ref = ws @ cs / ws.sum()
        rows += _xy_rows(
            design, f"{label}: polychromatic centroid {{}}", np.asarray(ours.centroid_m) * 1e3 * k, ref * k
        )
        if label != "corner":
            continue
        lc = np.asarray(ours.lateral_colour_m)
        lc_ref = cs[-1] - cs[1]  # the longest band minus the shortest (index 0: the primary)
        ours_fc = polychromatic_spot(lens, (t, t), F_C_NM, (1.0, 1.0), wavelength_nm, n_pupil=N_PUPIL)
        cs_fc, _ = _optiland_centroids(fc, hx, hy, px, py)
        fc_ref = cs_fc[2] - cs_fc[1]
        span = f"{nm[0]:.0f}–{nm[-1]:.0f} nm"
        rows += _xy_rows(design, f"corner: lateral colour {{}}, {span}", lc * 1e3 * k, lc_ref * k)
        rows += _xy_rows(
            design,
            "corner: lateral colour {}, C − F line",
            np.asarray(ours_fc.lateral_colour_m) * 1e3 * k,
            fc_ref * k,
        )
    return rows


__all__ = [
    "BANDS",
    "DESIGNS",
    "FIELDS",
    "Row",
    "led_bands",
    "optiland_model",
    "polychromatic_rows",
    "validation_rows",
]
