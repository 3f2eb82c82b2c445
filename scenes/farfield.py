"""Diffraction by the lit part of the pupil, where vignetting clips the return: its far field.

Where the returned beam is clipped (by the pupil on its sheared way back, by the mirror's edge),
light re-enters only part of the entrance pupil (:func:`avubench.scenes.lit.lit_pupil`) and
diffracts by that part, not by the full circle of :mod:`avubench.scenes.diffraction`. On the
CCD (a plane ``z_i`` behind the lens) its far field, normalised to unit flux (Parseval), is

    I(r) = |M̂(r / (λ z_i))|² / ((λ z_i)² A),    M̂(f) = ∫ m(ρ) exp(−2πi f·ρ) d²ρ,

``m`` the lit share over the pupil (area ``A = ∫ m``), ``ρ`` and ``r`` in metres along the same
axes (X_PO, Y_PO: the CCD's columns and rows, METHOD.md §7). The returned beam is not uniform
over it: it carries the cos⁴ profile with which the thin lens spread it where it left the pupil
(:func:`avubench.optics.thinlens.beam_radiance`), so given its irradiance ``e`` over the pupil
(:func:`avubench.scenes.lit.lit_pupil` with ``profile``), the field's amplitude is ``√e`` where
it is lit, ``m`` is ``√(m·e)`` cell by cell, and ``A = ∫ e`` (the flux, by Parseval). The mask is real, so
``I(−r) = I(r)``: the pattern moves no centroid, and every draw is taken twice, ``(dx, dy)`` and
``(−dx, −dy)``. In units of ``λ z_i / D`` (``unit_px`` CCD pixels, D the pupil's diameter) the
full circle gives the Airy pattern; a clipped one is wider across the clipped edge.

The table (:func:`far_field`). ``M̂`` on a K × K grid of cells by a matrix Fourier transform
(matrix products, no periodic wrap-around: the pupil grid's replicas lie ``N`` units away, far
beyond the table), cells ``1/q`` of a unit wide (``q ≥ 8``, and at most half a CCD pixel); the
mask's own cells average it over a box, whose transform is divided out. A draw lands uniformly
in its cell; a cell's mass is ``I`` at its centre times its area, less the blur that uniform
draw adds (``h²∇²I/24``, taken back to second order), kept within the circle of radius ``Θ``
(16 units, or less when K would exceed :data:`MAX_CELLS`). A guide table finds most draws'
cells without a search.

Beyond ``Θ``, the wings' share ``τ = 1 − Σ cells`` (the whole pattern's flux being 1 by
Parseval, whatever the table's reach) is drawn from the edge-diffraction asymptote: for an
aperture with edges the share beyond radius r falls as ``1/r`` (the circle's
``1 − EE = 2/(πv)``; a straight edge's streak alike), so the radius from ``P(> r) = τ Θ / r``,
untruncated, and the azimuth from the table's outermost ring, where the edges throw their
streaks. The rings beyond Θ are smoothed;
the flux and its fall are kept (``tests/scenes/test_farfield.py``: the full circle's encircled
energy to the Airy's within 6·10⁻⁴ from 0.3 to 100 units; docs/RENDER.md).

An aberrated pupil (:func:`pupil_far_field`): the pupil function ``P = a·exp(2πiW)`` of a
prescription's field point (:func:`avubench.optics.lens.pupil.pupil_function`: the amplitude of
the lit, Fresnel-weighted beam, ``W`` its wavefront in waves) in place of ``√(m·e)``, by the same
matrix Fourier transform (all K rows: ``I(−r) ≠ I(r)``), normalised by its flux ``∫ a²`` and
tabulated alike, out to the reach the wavefront's largest transverse aberration needs (cells of
``1/q`` unit, ``q`` ≤ 8 as :data:`MAX_CELLS` allows). Its cells are means of ``s × s`` points,
whose comb's transform is divided out in place of the box. The table keeps its own centroid
(coma's shift of the light): its draws are not paired (:attr:`FarField.point_symmetric`). So
that an unpaired draw's noise stays near a paired one's, the cells are drawn stratified (one
uniform number in each ``n``-th of ``[0, 1)``, in random order: the rows, and the columns within
them, each get their share to within one draw), and the wings in ± pairs (each its own ``r`` and
azimuth, the pair's second the first turned by a half turn: the 1/r wings, whose mean within a
frame an outer ring's lopsided azimuth would otherwise move, add no first moment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAX_CELLS", "FarField", "encircled", "far_field", "lost_share", "pupil_far_field"]

#: Widest table, cells along an axis.
MAX_CELLS = 512
#: The table's reach, units of ``λ z_i / D``, where K allows.
_REACH = 16
#: Guide entries per cell of the table: a draw searches only where its entry's interval spans
#: cells (at most one draw in this many of the table's lit cells' share).
_GUIDE = 8
#: Azimuth bins of the wings beyond the table.
_AZIMUTH_BINS = 360
#: Points across a cell that the circle crosses, for its share inside (:func:`encircled`).
_OVERLAP_POINTS = 16


@dataclass(frozen=True)
class FarField:
    """A lit pupil's far field, tabulated for draws (see the module docstring). CCD pixels.

    cdf
        cumulative cell masses, the K × K cells flattened row-major (rows along Y_PO, the CCD's
        rows); it ends at ``1 − tail_fraction``.
    cell_px
        a cell's width, px.
    tail_radius_px
        ``Θ``: beyond it the wings, ``P(> r) = τ Θ / r``.
    azimuth_cdf
        cumulative share of the wings' azimuth over :data:`_AZIMUTH_BINS` bins of ``[0, 2π)``,
        from the table's outermost ring.
    guide
        for ``j = 0 … G − 1`` (``G = len(guide) − 1``), the one cell that holds all of
        ``j/G ≤ u < (j + 1)/G`` (K² for the wings), or −1 where that interval spans cells
        (a draw searches then): most draws need no search.
    corner_x_px, corner_y_px
        each cell's lower corner (flattened as ``cdf``; a last entry 0 for the wings), px.
    point_symmetric
        True for a real mask's pattern (``I(−r) = I(r)``: the render draws it paired, ``±(dx, dy)``);
        False for a complex pupil's (:func:`pupil_far_field`), whose draws are taken as they come.
    radial_cdf
        the table's share within ``(i + 1)·cell_px`` of the centre, ``i = 0, 1, …`` (by cell centres).
    """

    cdf: NDArray[np.float64]
    cell_px: float
    tail_radius_px: float
    azimuth_cdf: NDArray[np.float64]
    guide: NDArray[np.int32]
    radial_cdf: NDArray[np.float64]
    corner_x_px: NDArray[np.float64]
    corner_y_px: NDArray[np.float64]
    point_symmetric: bool = True

    @property
    def tail_fraction(self) -> float:
        """``τ``: the share of the flux beyond :attr:`tail_radius_px`."""
        return 1.0 - float(self.cdf[-1])

    def radius_px(self, fraction: float) -> float:
        """The radius (px) of the circle that holds ``fraction`` (0–1) of the flux: from the table
        by its cells' centres, or beyond it from the wings' ``τ Θ / r``."""
        if fraction >= self.radial_cdf[-1]:
            wings = self.tail_radius_px * self.tail_fraction / max(1.0 - fraction, 1e-300)
            return max(self.tail_radius_px, wings)
        i = int(np.searchsorted(self.radial_cdf, fraction, side="left"))
        return (i + 1) * self.cell_px

    def cells(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Each cell's mass and centre ``(x, y)``, px (flattened as :attr:`cdf`; the wings left out)."""
        h = 0.5 * self.cell_px
        return np.diff(self.cdf, prepend=0.0), self.corner_x_px[:-1] + h, self.corner_y_px[:-1] + h

    def centroid_px(self, within_px: float | None = None) -> tuple[float, float]:
        """The table's centre of light ``(x, y)``, px from the origin, over the cells whose centres
        lie within ``within_px`` of it (default: the whole table; the wings are left out, their
        ``1/r`` fall having no mean): 0 for a point-symmetric pattern, coma's shift for an
        aberrated one."""
        mass, x, y = self.cells()
        if within_px is not None:
            mass = np.where(np.hypot(x, y) <= within_px, mass, 0.0)
        total = float(mass.sum())
        return float(mass @ x) / total, float(mass @ y) / total

    def mean_px(self) -> tuple[float, float]:
        """The mean ``(dx, dy)`` (px) of the draws (:meth:`deviations`): the cells' first moment (the
        wings are drawn in ± pairs for a pattern that is not point-symmetric, so they add none)."""
        mass, x, y = self.cells()
        return float(mass @ x), float(mass @ y)

    def encircled_energy(self, radius_px: float) -> float:
        """The share of the flux the draws put within ``radius_px`` (px) of the origin (the chief
        ray's image for a pupil function): the cells' by :func:`encircled` (the draws are uniform
        in a cell), and beyond :attr:`tail_radius_px` the wings' ``τ (1 − Θ / r)``."""
        mass, x, y = self.cells()
        inside = encircled(mass, x, y, self.cell_px, radius_px)
        if radius_px > self.tail_radius_px:
            inside += self.tail_fraction * (1.0 - self.tail_radius_px / radius_px)
        return inside

    def deviations(self, rng: np.random.Generator, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``n`` deviations ``(dx, dy)`` (px, along the CCD's columns and rows) drawn from the
        pattern: a cell by its mass and a point uniform in it, or in the wings beyond Θ. Where the
        table is not point-symmetric (its draws unpaired), the cells are drawn stratified and the
        wings in ± pairs (:meth:`mean_px`; module docstring)."""
        # Unpaired: stratified, one draw in each n-th of the cdf, in random order (module docstring).
        u = rng.random(n) if self.point_symmetric else (rng.permutation(n) + rng.random(n)) / n
        jitter = rng.random((2, n))
        cdf = self.cdf
        cell = self.guide[(u * (len(self.guide) - 1)).astype(np.int64)]
        open_ = np.flatnonzero(cell < 0)  # the guide's interval spans cells: search there
        cell[open_] = np.searchsorted(cdf, u[open_], side="right")
        jitter *= self.cell_px
        dx = self.corner_x_px[cell] + jitter[0]
        dy = self.corner_y_px[cell] + jitter[1]
        wings = cell == len(cdf)
        if wings.any():
            tau = self.tail_fraction
            w = np.minimum((u[wings] - cdf[-1]) / tau, 1.0 - 1e-16)
            r = self.tail_radius_px / (1.0 - w)
            j = jitter[:, wings] / self.cell_px
            b = np.searchsorted(self.azimuth_cdf, j[0] * self.azimuth_cdf[-1], side="right")
            # The bin's own share of the azimuth, by the second jitter (the first chose the bin).
            phi = (np.minimum(b, _AZIMUTH_BINS - 1) + j[1]) * (2.0 * np.pi / _AZIMUTH_BINS)
            wx, wy = r * np.cos(phi), r * np.sin(phi)
            if not self.point_symmetric:
                # The wings in ± pairs: their 1/r fall has no mean, and an outer ring's lopsided
                # azimuth would move the draws' centroid by the far wings (module docstring).
                h = len(wx) // 2
                wx[h : 2 * h], wy[h : 2 * h] = -wx[:h], -wy[:h]
            dx[wings], dy[wings] = wx, wy
        return dx, dy


def encircled(
    mass: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64], cell: float, radius: float
) -> float:
    """The mass within ``radius`` of the origin of square cells of side ``cell`` centred on ``(x, y)``,
    each spread uniformly over its square (one unit of length for all): a cell wholly inside counts
    whole, one the circle crosses by the share of :data:`_OVERLAP_POINTS`² points inside."""
    r = np.hypot(x, y)
    half_diagonal = cell / math.sqrt(2.0)
    inside = float(mass[r <= radius - half_diagonal].sum())
    crossed = np.flatnonzero(np.abs(r - radius) < half_diagonal)
    s = (np.arange(_OVERLAP_POINTS) + 0.5) / _OVERLAP_POINTS - 0.5
    ox, oy = (v.ravel() * cell for v in np.meshgrid(s, s))
    share = np.mean(np.hypot(x[crossed, None] + ox, y[crossed, None] + oy) <= radius, axis=1)
    return inside + float(mass[crossed] @ share)


def lost_share(mask: NDArray[np.floating]) -> float:
    """The share of the full pupil's area that a lit-share grid over the pupil's square misses:
    ``1 − Σ m · (2/N)² / π`` (the square spans ``[−1, 1]²`` pupil radii, N cells a side)."""
    n = mask.shape[0]
    return 1.0 - float(np.sum(mask, dtype=np.float64)) * (2.0 / n) ** 2 / math.pi


def far_field(
    mask: NDArray[np.floating], unit_px: float, irradiance: NDArray[np.floating] | None = None
) -> FarField:
    """The far field of the lit-share grid ``mask`` (N × N over the pupil's square of side D,
    rows along Y_PO, columns along X_PO: :func:`avubench.scenes.lit.lit_pupil`), tabulated in
    CCD pixels; ``unit_px = λ z_i / (D p)``, px. ``irradiance``: the returned beam's over the same
    cells (the lit share weighted by its profile, relative to its peak); without it, uniform."""
    m = np.asarray(mask, dtype=np.float64)
    n = m.shape[0]
    area = float(m.sum())
    if irradiance is not None:
        e = np.asarray(irradiance, dtype=np.float64)
        m, area = np.sqrt(m * e), float(e.sum())
    if area <= 0.0:
        raise ValueError("the lit pupil is empty: nothing returns to diffract")
    # Cells per unit: at least 8, and none wider than half a pixel (a power of two).
    q = 8
    while unit_px / q > 0.5:
        q *= 2
    k = min(MAX_CELLS, 2 * q * _REACH)
    rho, f = _axes(n, k, q)
    # M̂ = A m Aᵀ with A = exp(−2πi f ρ) = cos − i sin: the real mask by two real products first,
    # then only the rows f_y ≥ 0, the pattern being point-symmetric (I(−f) = I(f)).
    phase = 2.0 * np.pi * np.outer(f, rho)
    cos, sin = np.cos(phase), np.sin(phase)
    row = m @ cos.T - 1j * (m @ sin.T)  # Σ_x m(y, x) e^{−2πi f_x x}: (N, K)
    half = (cos[k // 2 :] - 1j * sin[k // 2 :]) @ row  # rows f_y > 0 (K even): (K/2, K)
    power = np.empty((k, k))
    power[k // 2 :] = half.real**2 + half.imag**2
    power[: k // 2] = power[k // 2 :][::-1, ::-1]  # f_y < 0: I(−f_y, −f_x) = I(f_y, f_x)
    return _tabulate(power, area, n, q, f, unit_px, point_symmetric=True, cell_transform=np.sinc(f / n))


def pupil_far_field(
    pupil: NDArray[np.complexfloating],
    unit_px: float,
    flux: float,
    reach_units: float = _REACH,
    subsample: int = 2,
) -> FarField:
    """The far field of a complex pupil function, tabulated in CCD pixels (its draws unpaired).

    pupil
        ``P = a·exp(2πiW)`` averaged over each cell of an N × N grid over the pupil's square of
        side D (rows along the image's y, columns along its x; ``a`` the amplitude, ``W`` the
        wavefront in waves): :func:`avubench.optics.lens.pupil.pupil_function`.
    unit_px
        ``λ z_i / D`` (``λ`` times the working F-number) in px.
    flux
        ``∫ a²`` over the pupil in cells (Σ of each cell's mean ``a²``): the power the far field
        carries, by Parseval; what the cells' averages lose to the grid goes to the wings.
    reach_units
        the table's half-width, units of ``λ z_i / D``: wider than the wavefront's largest
        transverse aberration (its slope, waves per D), so that the table holds the spot.
    subsample
        each cell's value is the mean of ``subsample²`` points: that comb's transform,
        ``sinc(f/N) / sinc(f/(sN))`` per axis, is divided out (as the box for a mask's cells).

    ``I(f) = |∫ P(ρ) exp(−2πi f·ρ) d²ρ|²``: light goes where ``f = ∇W`` (stationary phase). Not
    point-symmetric: every cell's mass is drawn as it is, and the table's centroid (coma's shift)
    with it; cells of ``1/q`` unit, ``q`` 8 where :data:`MAX_CELLS` allows the reach, fewer (but at
    most half a pixel wide where that fits) where it does not.
    """
    p = np.asarray(pupil, dtype=np.complex128)
    n = p.shape[0]
    if flux <= 0.0:
        raise ValueError("the pupil is dark: nothing passes to diffract")
    q = min(8.0, MAX_CELLS / (2.0 * reach_units))
    if unit_px / q > 0.5:  # cells of half a pixel: the reach shrinks, the rest goes to the wings
        q = 2.0 * unit_px
    k = min(MAX_CELLS, 2 * math.ceil(q * reach_units))
    rho, f = _axes(n, k, q)
    a = np.exp(-2j * np.pi * np.outer(f, rho))  # (K, N)
    full = a @ (p @ a.T)  # Σ_y Σ_x P(y, x) e^{−2πi (f_y y + f_x x)}: (K, K), rows f_y
    power = full.real**2 + full.imag**2
    comb = np.sinc(f / n) / np.sinc(f / (subsample * n))
    return _tabulate(power, flux, n, q, f, unit_px, point_symmetric=False, cell_transform=comb)


def _axes(n: int, k: int, q: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The pupil's cell centres (N, units of D) and the table's (K, units of 1/D, ``1/q`` apart)."""
    rho = (np.arange(n) - (n - 1) / 2.0) / n  # cell centres, units of D
    f = (np.arange(k) - (k - 1) / 2.0) / q  # units of 1/D
    return rho, f


def _tabulate(
    power: NDArray[np.float64],
    area: float,
    n: int,
    q: float,
    f: NDArray[np.float64],
    unit_px: float,
    *,
    point_symmetric: bool,
    cell_transform: NDArray[np.float64],
) -> FarField:
    """The table of ``power = |M̂|²`` on the K × K cells ``f`` (units of 1/D, ``1/q`` apart) of an
    N-cell pupil grid carrying ``area`` (cells), in CCD pixels of ``unit_px`` per unit;
    ``cell_transform``: along each axis, the transform of the average a cell's value is of the pupil."""
    k = len(f)
    # |M̂|² dρ⁴ df² / (A dρ²), dρ = 1/N, df = 1/q (in units of D): each cell's share of the flux.
    # A cell's lit share is the mask averaged over the cell: the true mask convolved with the
    # cell's box, whose transform sinc(π f/N) per axis is divided out here.
    box = cell_transform**2
    density = power / (n * n * q * q * area) / np.outer(box, box)
    # A draw lands uniformly in its cell: that blurs the pattern by the cell's box, which adds
    # h²∇²I/24 (h the cell). Each cell's mass takes it back beforehand, to second order: its
    # centre's value less 1/24 of the 5-point Laplacian (in cells), never below 0.
    padded = np.pad(density, 1)
    lap = padded[:-2, 1:-1] + padded[2:, 1:-1] + padded[1:-1, :-2] + padded[1:-1, 2:] - 4.0 * density
    mass = np.maximum(density - lap / 24.0, 0.0)
    fr = np.hypot(f[None, :], f[:, None])
    edge = k / (2.0 * q) - 1.0 / q  # the last cell centres wholly inside the square
    mass[fr > edge] = 0.0
    ring = (fr > 0.8 * edge) & (fr <= edge)
    fy, fx = np.broadcast_to(f[:, None], fr.shape), np.broadcast_to(f[None, :], fr.shape)
    az = np.mod(np.arctan2(fy[ring], fx[ring]), 2.0 * np.pi)
    hist = np.histogram(az, bins=_AZIMUTH_BINS, range=(0.0, 2.0 * np.pi), weights=mass[ring])[0]
    cdf = np.cumsum(mass.ravel())
    if cdf[-1] > 1.0:  # round-off of a table that holds (nearly) everything
        mass /= cdf[-1]
        cdf /= cdf[-1]
    radial = np.cumsum(np.bincount((fr * q).astype(np.int64).ravel(), weights=mass.ravel()))
    # The guide by counting: point j/G lies in cell i where cdf[i − 1] ≤ j/G < cdf[i]; past the
    # table's end, in the wings (index K²). Interval j is one cell's when j/G and (j + 1)/G are.
    g = _GUIDE * k * k
    first = np.ceil(np.concatenate([[0.0], cdf]) * g).astype(np.int64)
    counts = np.diff(np.minimum(np.append(first, g + 1), g + 1))
    at = np.repeat(np.arange(k * k + 1, dtype=np.int32), counts)
    guide = np.where(at[:-1] == at[1:], at[:-1], np.int32(-1)).astype(np.int32)
    guide = np.append(guide, np.int32(-1))
    corner = (f - 0.5 / q) * unit_px
    corner_x = np.append(np.broadcast_to(corner[None, :], (k, k)).ravel(), 0.0)
    corner_y = np.append(np.broadcast_to(corner[:, None], (k, k)).ravel(), 0.0)
    return FarField(
        cdf=cdf,
        cell_px=unit_px / q,
        tail_radius_px=(edge + 0.5 / q) * unit_px,
        azimuth_cdf=np.cumsum(hist),
        guide=guide,
        radial_cdf=radial,
        corner_x_px=corner_x,
        corner_y_px=corner_y,
        point_symmetric=point_symmetric,
    )
