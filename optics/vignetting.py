"""The fraction of the collimated beam that comes back into the pupil: the geometric overlap.

The beam leaves the entrance pupil (a disk of radius R about ``pupil_O``, in the lens plane
whose normal is ``axis_O``) along ``s_O``, travels to the flat mirror (centre ``mirror_O``,
unit normal ``normal_O``, in-plane axes ``mirror_x_O``, ``mirror_y_O``; a disk of radius, or a
square of half-side, ``half_size_m``), reflects, and returns to the lens plane. Light survives
where the pupil point, its mirror point and its return point all lie inside their apertures.

The beam is not uniform across the pupil: the reticle point ``r`` (in the focal plane, f
behind the lens) of uniform radiance lights the pupil point ``a`` with irradiance
``∝ cos⁴θ = f⁴ / (|a − r|² + f²)²`` (:func:`avubench.optics.thinlens.obliquity4` of the slope
``(a − r)/f``), an 11 % fall from centre to edge at f/2; the fraction is of that power, and the
render carries the same profile along each ray (:func:`avubench.optics.thinlens.beam_radiance`),
so its flux and its spot's shift are these. Frame O, metres, unit vectors; evaluated on a
regular grid over the pupil.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from avubench.optics.thinlens import obliquity4

__all__ = ["returned_footprint", "returned_fraction", "returned_pupil"]

Vec = NDArray[np.float64]


def _pupil_axes(axis_O: Vec, pupil_x_O: Vec) -> tuple[Vec, Vec, Vec]:
    """``(axis, ex, ey)``: the lens plane's unit normal, and its in-plane axes (``pupil_x_O`` made
    normal to the axis, then ``axis × ex``), frame O."""
    axis = axis_O / np.linalg.norm(axis_O)
    ex = pupil_x_O - np.dot(pupil_x_O, axis) * axis
    ex /= np.linalg.norm(ex)
    return axis, ex, np.cross(axis, ex)


def _on_mirror(
    mx: NDArray[np.float64], my: NDArray[np.float64], half_size_m: float, shape: str
) -> NDArray[np.bool_]:
    """Whether mirror-plane points ``(mx, my)`` (m, along its in-plane axes from its centre) lie in
    its aperture: a disk of radius, or a square of half-side, ``half_size_m``."""
    if shape == "disk":
        return mx * mx + my * my <= half_size_m**2
    return (np.abs(mx) <= half_size_m) & (np.abs(my) <= half_size_m)


def returned_footprint(
    pupil_O: Vec,
    axis_O: Vec,
    pupil_x_O: Vec,
    pupil_radius_m: float,
    s_O: Vec,
    mirror_O: Vec,
    normal_O: Vec,
    mirror_x_O: Vec,
    mirror_y_O: Vec,
    half_size_m: float,
    shape: str = "disk",
    focal_length_m: float | None = None,
    reticle_m: tuple[float, float] = (0.0, 0.0),
    n_grid: int = 1201,
    clip: bool = True,
) -> tuple[float, float, float]:
    """``(fraction, x_m, y_m)``: the share (0–1) of the beam's power that re-enters the pupil (see
    the module docstring), and the power-weighted mean of where it re-enters, metres, along the
    pupil's axes ``pupil_x_O`` and ``axis_O × pupil_x_O`` (NaN when nothing returns).

    ``focal_length_m`` and ``reticle_m`` (pupil axes, metres) set the cos⁴ profile of the beam;
    without a focal length the beam is taken as uniform. Without ``clip`` nothing clips the
    return (``effects.vignetting`` off): every pupil point is lit, by the beam leaving the lens
    plane (inside the pupil or not) where the mirror sends it from, and the fraction is 1.
    """
    axis, ex, ey = _pupil_axes(axis_O, pupil_x_O)
    u = np.linspace(-1.0, 1.0, n_grid) * pupil_radius_m
    gx, gy = np.meshgrid(u, u)
    inside = gx * gx + gy * gy <= pupil_radius_m**2
    n = normal_O / np.linalg.norm(normal_O)
    back = s_O - 2.0 * np.dot(s_O, n) * n

    def returned(pts: Vec) -> tuple[Vec, NDArray[np.float64], NDArray[np.float64]]:
        """Each leaving point's mirror point (frame O) and re-entry point (pupil axes, m)."""
        t = np.dot(mirror_O - pts, n) / np.dot(s_O, n)
        hit = pts + t[:, None] * s_O
        t2 = np.dot(pupil_O - hit, axis) / np.dot(back, axis)
        ret = hit + t2[:, None] * back - pupil_O
        return hit, ret @ ex, ret @ ey

    lx, ly = gx[inside], gy[inside]  # the leaving points, pupil axes
    if not clip:  # the grid holds the re-entry points: the flat mirror shifts the beam by (hx, hy)
        _, hx, hy = returned(pupil_O[None, :])
        lx, ly = lx - hx[0], ly - hy[0]
    hit, rx, ry = returned(pupil_O + lx[:, None] * ex + ly[:, None] * ey)
    if focal_length_m is None:
        weight = np.ones(len(lx))
    else:
        weight = obliquity4((lx - reticle_m[0]) / focal_length_m, (ly - reticle_m[1]) / focal_length_m)
    if clip:
        rel = hit - mirror_O
        back_in = _on_mirror(rel @ mirror_x_O, rel @ mirror_y_O, half_size_m, shape)
        back_in &= rx * rx + ry * ry <= pupil_radius_m**2
    else:
        back_in = np.ones(len(lx), dtype=bool)
    w = weight[back_in]
    total = float(w.sum())
    if total == 0.0:
        return 0.0, float("nan"), float("nan")
    fraction = total / float(weight.sum()) if clip else 1.0
    return fraction, float(w @ rx[back_in]) / total, float(w @ ry[back_in]) / total


def returned_fraction(*args: object, **kwargs: object) -> float:
    """Fraction (0–1) of the beam's power that re-enters the pupil: :func:`returned_footprint`'s first
    value, with its arguments."""
    return returned_footprint(*args, **kwargs)[0]  # type: ignore[arg-type]


def returned_pupil(
    pupil_O: Vec,
    axis_O: Vec,
    pupil_x_O: Vec,
    pupil_radius_m: float,
    s_O: Vec,
    mirror_O: Vec,
    normal_O: Vec,
    mirror_x_O: Vec,
    mirror_y_O: Vec,
    half_size_m: float,
    shape: str = "disk",
    n_grid: int = 256,
    subsample: int = 4,
    focal_length_m: float | None = None,
    reticle_m: tuple[float, float] = (0.0, 0.0),
) -> NDArray[np.float64]:
    """The lit share (0–1) of each cell of an ``n_grid`` × ``n_grid`` grid over the pupil's square
    ``[−R, R]²``: the pupil points where the returned beam re-enters (row ``j`` along
    ``axis_O × pupil_x_O``, column ``i`` along ``pupil_x_O``, cell centres at
    ``(i − (n − 1)/2)·2R/n``). Arguments as :func:`returned_footprint`'s.

    Each cell is ``subsample`` × ``subsample`` points, traced backwards: from the return point
    against the returned beam to the mirror (inside its aperture?), reflected, along ``−s_O`` to
    the lens plane (the point the ray left from: inside the pupil?). A cell's share is the
    fraction of its points lit: the clipped edge resolved to ``2R/(n·subsample)``. With
    ``focal_length_m``, each lit point counts by the beam's cos⁴ profile where it left the pupil
    (about ``reticle_m``, as :func:`returned_footprint` weights it): the cell's mean irradiance,
    relative to the beam's peak.
    """
    axis, ex, ey = _pupil_axes(axis_O, pupil_x_O)
    m = n_grid * subsample
    u = ((np.arange(m) + 0.5) / m * 2.0 - 1.0) * pupil_radius_m
    gx, gy = np.meshgrid(u, u)
    n = normal_O / np.linalg.norm(normal_O)
    back = s_O - 2.0 * np.dot(s_O, n) * n
    # Return point a + t·(−back) on the mirror's plane, then + t2·(−s) back on the lens plane.
    t = (np.dot(mirror_O - pupil_O, n) - (gx * np.dot(ex, n) + gy * np.dot(ey, n))) / -np.dot(back, n)
    hit_x = gx * np.dot(ex, mirror_x_O) + gy * np.dot(ey, mirror_x_O) - t * np.dot(back, mirror_x_O)
    hit_y = gx * np.dot(ex, mirror_y_O) + gy * np.dot(ey, mirror_y_O) - t * np.dot(back, mirror_y_O)
    off = pupil_O - mirror_O
    mx, my = hit_x + np.dot(off, mirror_x_O), hit_y + np.dot(off, mirror_y_O)
    on_mirror = _on_mirror(mx, my, half_size_m, shape)
    # Along −s from the mirror point to the lens plane: the total offset in the plane is
    # −t·back − t2·s with t2 = −t·(back·axis)/(s·axis) (both legs end on the plane).
    t2 = -t * np.dot(back, axis) / np.dot(s_O, axis)
    ox = gx - t * np.dot(back, ex) - t2 * np.dot(s_O, ex)
    oy = gy - t * np.dot(back, ey) - t2 * np.dot(s_O, ey)
    lit = (gx * gx + gy * gy <= pupil_radius_m**2) & on_mirror & (ox * ox + oy * oy <= pupil_radius_m**2)
    share = lit.astype(np.float64)
    if focal_length_m is not None:
        share *= obliquity4((ox - reticle_m[0]) / focal_length_m, (oy - reticle_m[1]) / focal_length_m)
    return share.reshape(n_grid, subsample, n_grid, subsample).mean(axis=(1, 3))
