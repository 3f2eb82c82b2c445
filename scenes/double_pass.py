"""The pupil function of the double pass behind a prescription: reticle centre → lens → mirror →
lens → CCD, for the far field the render draws (issue 26 stage 2, docs/LENS.md).

Frames and units: the lens frame of :mod:`avubench.optics.lens.prescription` (metres; ``z`` along
the axis, first vertex at 0) for the rays, the ПО frame for the mirror (the layout's, in closed
form), CCD pixels (METHOD.md §7) for what the render uses.

Rays leave the reticle's centre through the points of an ``m × m`` grid (``m = N·s``: ``N`` cells
a side, ``s × s`` rays a cell) over the square ``[−R, R]²`` of the sampling disk's plane
(:meth:`~avubench.optics.lens.objective.Objective.reverse`, ``R`` its
:meth:`~avubench.optics.lens.objective.Objective.sample_radius_m`), out through every surface
(stopped by the semi-diameters and the stop with ``effects.vignetting``), are reflected by the
mirror's plane within its aperture (the reflector of :mod:`avubench.scenes.layout`: a perfect
plane, no figure, no coating), and come in through every surface (clipped: the CCD side is the
pupil's) to the CCD's plane. Each ray carries:

- the power ``g · T_out · T_in · dA`` (``g = z_d²/r⁴`` the étendue weight, ``T`` the two passes'
  Fresnel throughputs, ``dA`` a grid point's area): amplitude² in the pupil function, and the
  return's power ``L · A_ret · Σ`` (the reticle a pinhole of area ``A_ret`` at its peak radiance
  ``L``, :class:`~avubench.scenes.objective.LensReticle`);
- its OPD (waves; > 0 where the path is shorter, :mod:`avubench.optics.lens.pupil`'s sign) against
  the sphere about the bundle's centre of light on the CCD plane through the paraxial exit pupil's
  centre, relative to the power-weighted mean path.

The far field of ``P = √(power) · exp(−2πi·OPD)`` over the grid
(:func:`avubench.scenes.farfield.pupil_far_field`) is the spot about that centre. The grid's
coordinates are not the image's: the landing directions are linear in the grid point,
``(d_x, d_y) ≈ d₀ + J a`` (``J`` fitted over the lit rays), so one unit of the far field is
``λ / (2R·√|det J|)`` on the CCD; ``J``'s diagonal is negative for rays converging on the CCD,
where the far field of ``P`` is the image as it comes (a positive one would turn it by a half turn,
``P(−a)``). What this leaves out: ``J``'s shear and anisotropy (one
scale for both axes), the field's variation across the reticle's pinhole (one point, its centre),
the mirror's figure (the pupil function's mirror is a plane), and a ghost's own path.

The render (:func:`avubench.scenes.render.render_frame`, :func:`double_pass_draws`) traces the
scene by the thin lens of the same EFL and pupil (:func:`thin_lens_stand_in`) and moves each
sample by a draw from this far field, placed on the double pass's centre of light and scaled to
its power (:func:`thin_lens_power_W`); docs/LENS.md says what that loses.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.arrays import NUMPY
from avubench.optics.forward import predict_spot
from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument
from avubench.optics.lens.pupil import DIFFRACTION_REACH, cell_field, transverse_aberration_units
from avubench.optics.lens.trace import Rays
from avubench.optics.thinlens import irradiance_weight, object_slope
from avubench.scenes.farfield import FarField, pupil_far_field
from avubench.scenes.layout import Layout, layout
from avubench.scenes.objective import LensReticle
from avubench.scenes.source import CollimatedSource

__all__ = [
    "DoublePass",
    "DoublePassDraws",
    "double_pass_draws",
    "double_pass_pupil",
    "thin_lens_power_W",
    "thin_lens_stand_in",
]


@dataclass(frozen=True)
class DoublePass:
    """The double pass's pupil function over the sampling square (module docstring).

    field
        ``N × N`` complex: each cell's mean of ``√w · exp(−2πi·OPD)`` (``w`` a ray's power relative
        to the brightest ray's); rows along the grid's y, columns along its x, turned by a half
        turn where the image is inverted (so that they run along the CCD's rows and columns).
    flux
        ``Σ`` of the cells' mean ``w`` (cells).
    unit_px
        the far field's unit on the CCD, px.
    reach_units
        the largest transverse aberration plus :data:`DIFFRACTION_REACH`, far-field units.
    centre_px
        the bundle's centre of light on the CCD ``(x, y)``, px: the return's, exact.
    power_W
        the power the CCD receives (a perfect mirror; before ``source.return_transmission``), W.
    subsample
        rays a cell along each axis.
    """

    field: NDArray[np.complex128]
    flux: float
    unit_px: float
    reach_units: float
    centre_px: tuple[float, float]
    power_W: float
    subsample: int


def _mirror(lay: Layout, o: tuple, d: tuple, const: Any = float) -> tuple[tuple, tuple, Any, Any]:
    """Rays from ``o`` along unit ``d`` (ПО frame, m; component tuples of numpy or drjit arrays)
    reflected by the layout's reflector plane: ``(hit point, reflected direction, hit within the
    aperture, path length m)``. ``const`` lifts the mirror's figures into the arrays' type (drjit:
    opaque, so that one compiled kernel serves every attitude)."""
    C = lay.C_PO_O
    c = [const(v) for v in C @ (lay.reflector.centre_O - lay.pupil_O)]
    n = [const(v) for v in C @ lay.reflector.normal_O]
    dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2]
    t = ((c[0] - o[0]) * n[0] + (c[1] - o[1]) * n[1] + (c[2] - o[2]) * n[2]) / dn
    hit = tuple(o[i] + t * d[i] for i in range(3))
    rel = tuple(hit[i] - c[i] for i in range(3))
    on = (t > 0.0) & (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] <= const(lay.mirror_half_size_m**2))
    return hit, tuple(d[i] - 2.0 * dn * n[i] for i in range(3)), on, t


def _drjit_f64() -> tuple[SimpleNamespace, Any, Any] | None:
    """drjit's LLVM float64 for the trace: ``(namespace, Float64, const)``, or None without it. Its
    ``maximum`` a select (this LLVM cannot select ``fmaximum`` on f64)."""
    try:
        import drjit as dr
        from drjit.llvm import Float64
    except ImportError:  # pragma: no cover - drjit is a dependency
        return None
    xp = SimpleNamespace(
        sqrt=dr.sqrt, select=dr.select, cos=dr.cos, maximum=lambda a, b: dr.select(a > b, a, b)
    )
    return xp, Float64, lambda v: dr.opaque(Float64, float(v))


def _landing(
    ob: Any, lay: Layout, cx: float, cy: float, ax: NDArray, ay: NDArray, clip: bool
) -> tuple[Rays, NDArray]:
    """The double pass of the rays from the reticle point ``(cx, cy)`` through ``(ax, ay)`` on the
    sampling plane (lens frame, m; module docstring) to the CCD's plane: ``(rays there, numpy;
    étendue weight, m⁻²)``. In one drjit kernel where drjit's LLVM backend loads (the same
    arithmetic, float64), else numpy."""
    f64 = _drjit_f64()
    xp, lift, const = (NUMPY, np.asarray, float) if f64 is None else f64
    out, g = ob.reverse(xp, cx, cy, ob.reticle_z_m, lift(ax), lift(ay), clip=clip)
    o = ob.po_point(out.x, out.y, out.z)
    hit, back, on, t = _mirror(lay, o, ob.po_direction(out.dx, out.dy, out.dz), const)
    rays = Rays(*ob.po_point(*hit), *ob.po_direction(*back), on & out.alive, out.throughput, out.opl + t)
    land = ob.forward(xp, rays, ob.image_z_m, clip=True)
    fields = [getattr(land, k) for k in ("x", "y", "z", "dx", "dy", "dz", "alive", "throughput", "opl")]
    if f64 is not None:
        import drjit as dr

        dr.eval(*fields, g)
    return Rays(*(np.asarray(v) for v in fields)), np.asarray(g)


def double_pass_pupil(inst: Instrument, lay: Layout, n_grid: int = 256, subsample: int = 2) -> DoublePass:
    """The double pass's pupil function of the reticle's centre at the readings of ``lay``, on an
    ``n_grid``-cell grid of ``subsample²`` rays a cell (module docstring); ``inst.objective`` set."""
    src = LensReticle.of(inst, lay)
    ob, cam, ret = src.objective, inst.camera, inst.source.reticle
    cx, cy = ret.centre_m
    lam = ob.wavelength_nm * 1e-9
    R = ob.sample_radius_m(math.hypot(cx, cy))
    m = n_grid * subsample
    u = ((np.arange(m) + 0.5) / m * 2.0 - 1.0) * R
    gx, gy = np.meshgrid(u, u)
    ax, ay = gx.ravel(), gy.ravel()
    land, g = _landing(ob, lay, cx, cy, ax, ay, inst.effects.vignetting)
    w = np.where(land.alive, g * land.throughput, 0.0)
    lit = w > 0.0
    if not lit.any():
        raise ValueError(f"lens {ob.lens.name}: no light from the reticle's centre returns to the CCD")
    total = float(w.sum())
    xc, yc = float(w @ np.where(lit, land.x, 0.0)) / total, float(w @ np.where(lit, land.y, 0.0)) / total
    # The path to the reference sphere about (xc, yc) through the exit pupil's centre, backwards
    # from the landing point along the ray (image space is air).
    zc = ob.image_z_m
    radius = math.sqrt(xc * xc + yc * yc + (zc - ob.lens.track_m - ob.paraxial.exit_pupil_z_m) ** 2)
    ex, ey, ez = land.x - xc, land.y - yc, land.z - zc
    b = ex * land.dx + ey * land.dy + ez * land.dz
    back_to_sphere = b + np.sqrt(np.maximum(b * b - (ex * ex + ey * ey + ez * ez) + radius * radius, 0.0))
    opl = np.where(lit, land.opl - back_to_sphere, 0.0)
    opd = np.where(lit, (float(w @ opl) / total - opl) / lam, 0.0).reshape(m, m)
    # The landing directions' Jacobian over the grid, J = ∂(d_x, d_y)/∂(a_x, a_y), fitted (1/m).
    A = np.stack([np.ones(int(lit.sum())), ax[lit], ay[lit]], axis=1)
    J = np.linalg.lstsq(A, np.stack([land.dx[lit], land.dy[lit]], axis=1), rcond=None)[0][1:]
    unit_px = lam / (2.0 * R * math.sqrt(abs(float(np.linalg.det(J))))) / cam.pixel_pitch_m
    aberration = transverse_aberration_units(opd, lit.reshape(m, m))
    peak = float(w.max())
    field = cell_field(w.reshape(m, m) / peak, opd, n_grid, subsample)
    # Rays converging on the CCD land with directions falling across the grid (J's diagonal
    # negative, as behind any lens): the far field of P(a) as it comes is then the image, as for a
    # single pass (:mod:`avubench.optics.lens.pupil`). Only a grid whose directions rise across it
    # (an image turned by a half turn against that) takes the far field of P(−a).
    if np.trace(J) > 0.0:
        field = field[::-1, ::-1]
    dA = (2.0 * R / m) ** 2
    return DoublePass(
        field=field,
        flux=total / peak / subsample**2,
        unit_px=unit_px,
        reach_units=aberration + DIFFRACTION_REACH,
        centre_px=tuple(float(v) for v in cam.ccd_to_pixel_xy(xc, yc)),
        power_W=src.peak_radiance_W_m2_sr * ret.area_m2 * total * dA,
        subsample=subsample,
    )


def thin_lens_stand_in(inst: Instrument) -> Instrument:
    """The thin lens that traces the geometric part of the render of a double pass: ``inst`` without
    its prescription (the thin lens of the camera's focal length and entrance pupil, derived from
    it), its CCD at focus (the defocus is in the double pass's wavefront) and vignetting off (both
    passes' clipping is in the double pass's amplitude)."""
    effects = dataclasses.replace(inst.effects, vignetting=False)
    return dataclasses.replace(inst, objective=None, camera=inst.camera.at_focus(), effects=effects)


@dataclass(frozen=True)
class DoublePassDraws:
    """What the render of a double pass draws (:func:`double_pass_draws`).

    far_field
        the double pass's far field, tabulated in CCD pixels about its own origin.
    offset_px
        ``(dx, dy)``, px: what moves each sample of the stand-in's trace (:func:`thin_lens_stand_in`)
        so that the draws' mean lands on the double pass's centre of light: that centre, less the
        thin lens's image of the chief return, less the draws' own mean
        (:meth:`~avubench.scenes.farfield.FarField.mean_px`). The table supplies only the shape.
    power_scale
        the double pass's power over the stand-in's (:func:`thin_lens_power_W`): what scales its frame.
    pupil
        the double pass's pupil function (:func:`double_pass_pupil`).
    """

    far_field: FarField
    offset_px: tuple[float, float]
    power_scale: float
    pupil: DoublePass


@lru_cache(maxsize=4)
def double_pass_draws(inst: Instrument, gimbal: GimbalAngles) -> DoublePassDraws:
    """The draws of the render of ``inst`` (a prescription) at gimbal readings ``gimbal`` (rad)
    (:class:`DoublePassDraws`). Kept for the last few bench states: nothing a frame's seed or
    sample count changes goes into it."""
    dp = double_pass_pupil(inst, layout(inst, gimbal))
    ff = pupil_far_field(dp.field, dp.unit_px, dp.flux, dp.reach_units, dp.subsample)
    thin = thin_lens_stand_in(inst)
    image = predict_spot(thin.geometry, gimbal, thin.camera, thin.reticle_m).spot_px
    mx, my = ff.mean_px()
    offset = (dp.centre_px[0] - image[0] - mx, dp.centre_px[1] - image[1] - my)
    power = dp.power_W / thin_lens_power_W(thin, layout(thin, gimbal), (image[0], image[1]))
    return DoublePassDraws(ff, (float(offset[0]), float(offset[1])), power, dp)


def thin_lens_power_W(
    inst: Instrument, lay: Layout, image_px: tuple[float, float], n_grid: int = 256
) -> float:
    """The power (W) the thin lens of ``inst`` (no prescription) returns onto its CCD from the
    reticle at the readings of ``lay``, the mirror a perfect plane: the irradiance at the reticle
    centre's image ``image_px`` (px) times the reticle's image area ``A_ret (z_i/f)²``.

    The irradiance by the render's own rule (:class:`~avubench.scenes.ccd.ThinLensCCD`,
    :class:`~avubench.scenes.source.CollimatedSource`): the mean of ``weight · L`` over an
    ``n_grid``-point square grid within the pupil, each reverse ray reflected by the mirror's plane
    within its aperture. What the double pass's power is set against (:func:`render_frame
    <avubench.scenes.render.render_frame>`): the thin lens's beam carries its own profile (``cos⁴``
    across the pupil), which the return's shear moves by a few per cent off the axis."""
    cam, src = inst.camera, CollimatedSource.of(inst, lay)
    R, f, zi = lay.pupil_radius_m, cam.focal_length_m, cam.image_distance_m
    px, py = cam.pixel_to_ccd_xy(*image_px)
    u = ((np.arange(n_grid) + 0.5) / n_grid * 2.0 - 1.0) * R
    gx, gy = np.meshgrid(u, u)
    inside = gx * gx + gy * gy <= R * R
    ax, ay = gx[inside], gy[inside]
    tx, ty = object_slope(px, py, ax, ay, f, zi)
    norm = np.sqrt(tx * tx + ty * ty + 1.0)
    hit, back, on, _ = _mirror(lay, (ax, ay, 0.0 * ax), (tx / norm, ty / norm, 1.0 / norm))
    o, d = (SimpleNamespace(x=v[0], y=v[1], z=v[2]) for v in (hit, back))
    L = np.where(on, src.radiance(NUMPY, o, d), 0.0)
    irradiance = float(np.mean(irradiance_weight(tx, ty, zi, R) * L))
    return irradiance * inst.source.reticle.area_m2 * (zi / f) ** 2
