"""The source's spectrum: its relative spectral power S(λ), wavelengths drawn from it, and averages over it.

Wavelengths in nanometres throughout (the bench's ``source.wavelength_nm``, the glass catalogue's
argument). A :class:`Spectrum` is one of

- ``"mono"``: a single line at its reference wavelength ``reference_nm`` (every wavelength drawn is
  it; an average is the value there);
- ``"gaussian"``: a Gaussian line of full width at half maximum ``fwhm_nm`` about ``reference_nm``,
  truncated at :data:`GAUSSIAN_SIGMAS` standard deviations (drawn by the normal's inverse CDF);
- ``"table"``: a piecewise-linear :class:`Curve` of relative power over increasing wavelengths
  (drawn by the inverse of its exact piecewise-quadratic CDF); ``reference_nm`` is then the bench's
  design wavelength, the one the lens's paraxial figures and the thin lens's Airy scale are taken at.

:func:`read_curve` reads a two-column CSV (``nm, value``) as untrusted input: at most
:data:`MAX_CSV_BYTES`, UTF-8, a header row and ``#`` comments allowed, finite non-negative values
(at most 1 for a quantum efficiency), wavelengths strictly increasing within :data:`RANGE_NM`;
every refusal is one line naming the file and the row (:class:`SpectrumError`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib.resources import files
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "GAUSSIAN_SIGMAS",
    "KINDS",
    "MAX_CSV_BYTES",
    "RANGE_NM",
    "RED_LED",
    "Curve",
    "Spectrum",
    "SpectrumError",
    "read_curve",
    "shipped_spectrum",
]

#: The kinds of spectrum (``source.spectrum``).
KINDS = ("mono", "gaussian", "table")
#: Wavelengths a spectrum or a curve may hold, nm (the bench's ``source.wavelength_nm`` range).
RANGE_NM = (200.0, 2000.0)
#: The largest CSV file read, bytes (a table of a few thousand rows is a few tens of kB).
MAX_CSV_BYTES = 1 << 20
#: A Gaussian line is truncated at ± this many standard deviations (6e-5 of its power left out).
GAUSSIAN_SIGMAS = 4.0
#: The shipped example spectrum (``optics/data/spectra/``): a typical red LED.
RED_LED = "red-led"
#: Quadrature cells per table segment (four times as many across a Gaussian), and Gauss–Legendre
#: points per cell, for :meth:`Spectrum.average`.
_QUADRATURE = 16
_GAUSS_POINTS = 4
_FWHM_PER_SIGMA = 2.0 * math.sqrt(2.0 * math.log(2.0))

Array = NDArray[np.float64]


class SpectrumError(ValueError):
    """A spectrum or curve file, or value, that cannot be used; its message is one line."""


@dataclass(frozen=True)
class Curve:
    """A piecewise-linear function of wavelength: ``values`` (dimensionless) at the increasing
    ``nm`` (nm); ``name`` says where it came from (a file's path) for messages."""

    nm: tuple[float, ...]
    values: tuple[float, ...]
    name: str = ""

    @property
    def range_nm(self) -> tuple[float, float]:
        """The first and last wavelength, nm."""
        return self.nm[0], self.nm[-1]

    def at(self, nm: Any) -> Any:
        """The value at ``nm`` (nm, a float or a numpy array), linear between rows; outside the rows
        refused (:class:`SpectrumError`), since a curve says nothing there."""
        w = np.asarray(nm, dtype=np.float64)
        lo, hi = self.range_nm
        if w.size and (w.min() < lo or w.max() > hi):
            raise SpectrumError(
                f"{self.name}: {w.min():g}–{w.max():g} nm asked, the curve holds {lo:g}–{hi:g} nm only"
            )
        out = np.interp(w, self.nm, self.values)
        return float(out) if np.ndim(nm) == 0 else out


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def read_curve(path: str | Path, what: str, *, at_most: float | None = None) -> Curve:
    """The two-column CSV ``nm, value`` at ``path`` as a :class:`Curve` (module docstring's rules).

    ``what`` names the quantity in messages (``"relative power"``, ``"quantum efficiency"``);
    ``at_most``: the largest value allowed (1 for a quantum efficiency), None for none."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_CSV_BYTES:
            raise SpectrumError(f"'{p}': {size} bytes, more than the {MAX_CSV_BYTES} a table may have")
        text = p.read_bytes().decode("utf-8-sig")
    except OSError as e:
        raise SpectrumError(f"cannot read '{p}': {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise SpectrumError(f"'{p}' is not UTF-8 text") from None
    nm: list[float] = []
    values: list[float] = []
    first = True
    for row, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        cells = [c.strip() for c in body.split(",")]
        numbers = [_number(c) for c in cells]
        header, first = first and any(v is None for v in numbers), False
        if header:
            continue  # the first row may name the columns
        where = f"'{p}', row {row}"
        if len(cells) != 2 or numbers[0] is None or numbers[1] is None:
            raise SpectrumError(f"{where}: expected two numbers 'nm, {what}'; got {body!r}")
        w, v = numbers[0], numbers[1]
        if not (math.isfinite(w) and RANGE_NM[0] <= w <= RANGE_NM[1]):
            raise SpectrumError(f"{where}: wavelength {w:g} nm outside {RANGE_NM[0]:g}–{RANGE_NM[1]:g} nm")
        if nm and w <= nm[-1]:
            raise SpectrumError(f"{where}: wavelength {w:g} nm not above the row before's {nm[-1]:g} nm")
        if not (math.isfinite(v) and v >= 0.0 and (at_most is None or v <= at_most)):
            bound = f"0 ≤ {what} ≤ {at_most:g}" if at_most is not None else f"a finite {what} ≥ 0"
            raise SpectrumError(f"{where}: {what} {v!r} is not allowed; allowed: {bound}")
        nm.append(w)
        values.append(v)
    if len(nm) < 2:
        raise SpectrumError(f"'{p}': {len(nm)} rows of 'nm, {what}'; a table needs at least 2")
    if max(values) <= 0.0:
        raise SpectrumError(f"'{p}': every {what} is 0")
    return Curve(tuple(nm), tuple(values), str(p))


def shipped_spectrum(name: str = RED_LED) -> Path:
    """The path of a shipped spectrum table (``optics/data/spectra/<name>.csv``)."""
    return Path(str(files("avubench.optics").joinpath(f"data/spectra/{name}.csv")))


@dataclass(frozen=True)
class Spectrum:
    """The source's relative spectral power (module docstring), wavelengths in nm.

    kind
        one of :data:`KINDS`.
    reference_nm
        the design wavelength (nm): the line's (mono), the Gaussian's centre, or the bench's
        wavelength a table is drawn beside (the lens's figures, the Airy scale, are taken there).
    fwhm_nm
        the Gaussian's full width at half maximum (nm); 0 for the others.
    table
        the table's relative power (``"table"``), else None.
    """

    kind: str
    reference_nm: float
    fwhm_nm: float = 0.0
    table: Curve | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise SpectrumError(f"spectrum kind {self.kind!r}; allowed: {', '.join(KINDS)}")
        if (self.kind == "table") != (self.table is not None):
            raise SpectrumError("a table spectrum, and only it, takes a table")
        if self.kind == "gaussian" and not self.fwhm_nm > 0.0:
            raise SpectrumError(f"a Gaussian spectrum's fwhm_nm must be > 0; got {self.fwhm_nm!r}")
        lo, hi = self.range_nm
        if lo < RANGE_NM[0] or hi > RANGE_NM[1]:
            raise SpectrumError(
                f"the spectrum spans {lo:g}–{hi:g} nm, outside {RANGE_NM[0]:g}–{RANGE_NM[1]:g} nm"
            )

    @classmethod
    def mono(cls, nm: float) -> Spectrum:
        """A single line at ``nm`` (nm)."""
        return cls("mono", float(nm))

    @property
    def is_mono(self) -> bool:
        """Whether every wavelength is :attr:`reference_nm`."""
        return self.kind == "mono"

    @property
    def sigma_nm(self) -> float:
        """The Gaussian's standard deviation, nm (0 for the others)."""
        return self.fwhm_nm / _FWHM_PER_SIGMA

    @property
    def range_nm(self) -> tuple[float, float]:
        """The shortest and longest wavelength drawn, nm."""
        if self.table is not None:
            return self.table.range_nm
        half = GAUSSIAN_SIGMAS * self.sigma_nm
        return self.reference_nm - half, self.reference_nm + half

    def sample(self, u: Any) -> Array:
        """Wavelengths (nm) at the uniform numbers ``u`` (0 ≤ u < 1, a numpy array) by the inverse CDF:
        the same ``u``, the same wavelengths."""
        u = np.asarray(u, dtype=np.float64)
        if self.kind == "mono":
            return np.full(u.shape, self.reference_nm)
        if self.kind == "gaussian":
            from scipy.special import ndtr, ndtri

            lo = ndtr(-GAUSSIAN_SIGMAS)
            return self.reference_nm + self.sigma_nm * ndtri(lo + u * (1.0 - 2.0 * lo))
        return _table_inverse_cdf(self.table, u)  # type: ignore[arg-type]

    def _nodes(self) -> tuple[Array, Array]:
        """Quadrature nodes (nm) and weights of ``∫ S(λ) f(λ) dλ / ∫ S`` (weights sum to 1): each table
        segment (or the Gaussian's range) cut into cells, :data:`_GAUSS_POINTS`-point Gauss–Legendre in
        each (exact where ``S·f`` is a polynomial of degree < 8 on a cell)."""
        t, g = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
        t, g = 0.5 * (t + 1.0), 0.5 * g  # on 0 … 1
        if self.table is not None:
            nm, p = np.asarray(self.table.nm), np.asarray(self.table.values)
            cells = _QUADRATURE
        else:
            nm = np.asarray(self.range_nm)
            cells = 4 * _QUADRATURE
        edges = np.concatenate([np.linspace(a, b, cells + 1)[:-1] for a, b in pairwise(nm)] + [nm[-1:]])
        h = np.diff(edges)
        x = (edges[:-1, None] + h[:, None] * t).ravel()
        w = (h[:, None] * g).ravel()
        if self.table is not None:
            w = w * np.interp(x, nm, p)  # S is linear on a segment: exact at the nodes
        else:
            w = w * np.exp(-0.5 * ((x - self.reference_nm) / self.sigma_nm) ** 2)
        return x, w / w.sum()

    def average(self, f: Callable[[Array], Array]) -> float:
        """``∫ S(λ) f(λ) dλ / ∫ S(λ) dλ`` of ``f`` (a function of an array of nm); for ``"mono"``
        exactly ``f(reference_nm)``."""
        if self.kind == "mono":
            return float(f(np.asarray(self.reference_nm)))
        x, w = self._nodes()
        return float(w @ f(x))

    def bands(self, k: int) -> tuple[Array, Array]:
        """``k`` wavelengths (nm) and their weights (sum 1): the spectrum's range cut into ``k`` bands of
        equal width, each band's power-weighted mean wavelength and its share of the power (bands
        without power left out); for ``"mono"`` the line, weight 1."""
        if k < 1:
            raise SpectrumError(f"bands: k must be ≥ 1; got {k}")
        if self.kind == "mono":
            return np.array([self.reference_nm]), np.ones(1)
        x, w = self._nodes()
        lo, hi = self.range_nm
        band = np.minimum(((x - lo) / (hi - lo) * k).astype(int), k - 1)
        share = np.bincount(band, weights=w, minlength=k)
        mean = np.bincount(band, weights=w * x, minlength=k)
        lit = share > 0.0
        return mean[lit] / share[lit], share[lit] / share[lit].sum()


def _table_inverse_cdf(table: Curve, u: Array) -> Array:
    """The inverse CDF of the piecewise-linear density ``table`` at ``u``: on a segment of width ``h``
    from power ``p0`` to ``p1`` the CDF rises by ``p0 t + s t²/2`` (``s = (p1 − p0)/h``), solved for
    ``t`` in the form stable for any ``p0`` and ``s``: ``t = 2c/(p0 + √(p0² + 2 s c))``."""
    nm, p = np.asarray(table.nm), np.asarray(table.values)
    h = np.diff(nm)
    mass = 0.5 * (p[:-1] + p[1:]) * h
    cdf = np.concatenate(([0.0], np.cumsum(mass)))
    target = u * cdf[-1]
    # The last segment whose CDF starts at or below the target: never one without power, as 0 ≤ u < 1.
    seg = np.clip(np.searchsorted(cdf, target, side="right") - 1, 0, len(h) - 1)
    c = target - cdf[seg]
    p0, s = p[seg], (p[seg + 1] - p[seg]) / h[seg]
    root = np.sqrt(np.maximum(p0 * p0 + 2.0 * s * c, 0.0))
    t = 2.0 * c / np.maximum(p0 + root, np.finfo(float).tiny)
    return nm[seg] + np.clip(t, 0.0, h[seg])
