"""Statistics of results: intervals on means and σ's, paired comparisons, pulls, and GUM uncertainty.

The one place the studies take their statistics from; pure numpy and scipy, results as frozen
dataclasses with ``to_json()``. Every interval is two-sided at ``level`` (default 95 %), in the
unit of its input.

- :func:`mean_ci95`: the mean of ``n`` values with its Student-t interval
  ``x̄ ± t_{(1+level)/2, n−1} · s/√n`` (``s`` the sample standard deviation, ddof 1);
- :func:`sigma_ci95`: the interval of a standard deviation ``σ̂`` estimated with ``ν`` degrees of
  freedom, by χ²: ``[σ̂·√(ν/χ²_{(1+level)/2, ν}), σ̂·√(ν/χ²_{(1−level)/2, ν})]``, and
  :meth:`SigmaInterval.contains`, whether a reference σ lies inside it;
- :func:`paired_comparison`: two methods on the same frames: the mean of the per-frame
  differences of their squared errors (``a − b``: negative where ``a`` is the better) with its
  t interval, and the two-sided Wilcoxon signed-rank p-value (:func:`scipy.stats.wilcoxon` on the
  non-zero differences: Wilcoxon's own treatment of zeros). Identical inputs give a difference of
  exactly 0, a zero-width interval and p = 1, with no warning;
- :func:`pull_rms`: ``√mean((e/σ)²)`` of errors against their reported σ (1: honest σ's);
- GUM (JCGM 100:2008): :class:`Contribution` (a source's standard uncertainty ``u_i`` in its own
  unit, its sensitivity coefficient ``c_i``, its degrees of freedom ``ν_i``, ∞ for Type B known
  exactly), :func:`combined_uncertainty` ``u_c = √Σ (c_i u_i)²`` (§5.1.2, uncorrelated inputs),
  :func:`welch_satterthwaite` ``ν_eff = u_c⁴ / Σ (c_i u_i)⁴/ν_i`` (§G.4.1, eq. G.2b; not truncated:
  the coverage factor is taken at the fractional ν_eff), :func:`coverage_factor` ``k = t_{(1+p)/2,
  ν}`` (§G.3; the normal quantile, 1.960 at 95 %, for ν = ∞), and :func:`expanded`, the result
  ``{value, u, U = k·u_c, k, dof}`` (:class:`Expanded`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

__all__ = [
    "Contribution",
    "Expanded",
    "MeanInterval",
    "PairedComparison",
    "SigmaInterval",
    "combined_uncertainty",
    "coverage_factor",
    "expanded",
    "mean_ci95",
    "paired_comparison",
    "pull_rms",
    "sigma_ci95",
    "welch_satterthwaite",
    "wilson_interval",
]

LEVEL = 0.95


def _level(level: float) -> float:
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be between 0 and 1 (exclusive); got {level}")
    return level


def _finite(name: str, x: ArrayLike) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite numbers; {int(np.sum(~np.isfinite(a)))} are not")
    return a


@dataclass(frozen=True)
class MeanInterval:
    """A mean and its interval ``[lo, hi]`` (the input's unit) from ``n`` values; unpacks as
    ``mean, lo, hi``. Fewer than 2 values: the interval is NaN (no scatter to judge it by)."""

    mean: float
    lo: float
    hi: float
    n: int

    def __iter__(self):  # noqa: ANN204
        return iter((self.mean, self.lo, self.hi))

    def to_json(self) -> dict[str, Any]:
        """``{"mean", "ci95": [lo, hi], "n"}``."""
        return {"mean": self.mean, "ci95": [self.lo, self.hi], "n": self.n}


def mean_ci95(x: ArrayLike, level: float = LEVEL, axis: int = -1) -> MeanInterval:
    """The mean of ``x`` along ``axis`` and its Student-t interval at ``level`` (module docstring).

    A 1-D ``x`` gives floats; an N-D one arrays (the Monte Carlo checks' vectorised form).
    ``ValueError`` for a non-finite value or an empty ``x``.
    """
    a = _finite("x", x)
    n = a.shape[axis] if a.ndim else 1
    if a.size == 0 or n == 0:
        raise ValueError("x must hold at least one value")
    m = np.mean(a, axis=axis)
    if n < 2:
        half = np.full_like(m, np.nan)
    else:
        half = stats.t.ppf(0.5 + _level(level) / 2.0, n - 1) * np.std(a, axis=axis, ddof=1) / math.sqrt(n)
    lo, hi = m - half, m + half
    if np.ndim(m) == 0:
        return MeanInterval(float(m), float(lo), float(hi), int(n))
    return MeanInterval(m, lo, hi, int(n))  # type: ignore[arg-type]


@dataclass(frozen=True)
class SigmaInterval:
    """A standard deviation ``sigma`` estimated with ``dof`` degrees of freedom and its χ²
    interval ``[lo, hi]`` (the same unit); unpacks as ``lo, hi``."""

    sigma: float
    dof: float
    lo: float
    hi: float

    def __iter__(self):  # noqa: ANN204
        return iter((self.lo, self.hi))

    def contains(self, reference: float) -> bool:
        """Whether ``reference`` (the same unit) lies inside ``[lo, hi]``."""
        return bool(self.lo <= reference <= self.hi)

    def to_json(self) -> dict[str, Any]:
        """``{"sigma", "dof", "ci95": [lo, hi]}``."""
        return {"sigma": self.sigma, "dof": self.dof, "ci95": [self.lo, self.hi]}


def sigma_ci95(sigma: float, dof: float, level: float = LEVEL) -> SigmaInterval:
    """The χ² interval of ``sigma`` estimated with ``dof`` (> 0) degrees of freedom (module
    docstring); e.g. 1.24″ from 5 launches (4 dof): 0.74–3.56″."""
    if not dof > 0 or not math.isfinite(dof):
        raise ValueError(f"dof must be a finite number above 0; got {dof}")
    if not (math.isfinite(sigma) and sigma >= 0.0):
        raise ValueError(f"sigma must be a finite number ≥ 0; got {sigma}")
    p = _level(level)
    lo = sigma * math.sqrt(dof / stats.chi2.ppf(0.5 + p / 2.0, dof))
    hi = sigma * math.sqrt(dof / stats.chi2.ppf(0.5 - p / 2.0, dof))
    return SigmaInterval(float(sigma), float(dof), lo, hi)


@dataclass(frozen=True)
class PairedComparison:
    """Two methods ``a``, ``b`` on the same ``n`` frames: the mean of ``se_a − se_b`` (their
    squared errors, px²) with its interval ``[lo, hi]``, the Wilcoxon signed-rank p-value, and
    whether it is below ``alpha`` (``significant``)."""

    mean_difference: float
    lo: float
    hi: float
    p_value: float
    n: int
    significant: bool

    def to_json(self) -> dict[str, Any]:
        """``{"mean_difference", "ci95": [lo, hi], "p_value", "n", "significant"}``."""
        return {
            "mean_difference": self.mean_difference,
            "ci95": [self.lo, self.hi],
            "p_value": self.p_value,
            "n": self.n,
            "significant": self.significant,
        }


def paired_comparison(
    se_a: ArrayLike, se_b: ArrayLike, level: float = LEVEL, alpha: float = 0.05
) -> PairedComparison:
    """Method ``a`` against method ``b`` frame by frame (module docstring): ``se_a``, ``se_b`` their
    squared errors on the same frames, in the same order (any unit; px² in the scorecard)."""
    a, b = _finite("se_a", se_a).ravel(), _finite("se_b", se_b).ravel()
    if a.shape != b.shape or a.size == 0:
        raise ValueError(f"se_a and se_b must be the same frames, at least one; got {a.size} and {b.size}")
    d = a - b
    nonzero = d[d != 0.0]
    if nonzero.size == 0:  # the same errors on every frame: no difference, and nothing to test
        return PairedComparison(0.0, 0.0, 0.0, 1.0, int(d.size), False)
    m = mean_ci95(d, level)
    p = float(stats.wilcoxon(nonzero).pvalue)
    return PairedComparison(m.mean, m.lo, m.hi, p, int(d.size), p < alpha)


def pull_rms(errors: ArrayLike, sigmas: ArrayLike) -> float:
    """``√mean((e/σ)²)`` over the pairs with a finite error and a finite σ > 0 (the same unit);
    NaN where there are none (a method that reports no σ)."""
    e, s = np.asarray(errors, dtype=np.float64).ravel(), np.asarray(sigmas, dtype=np.float64).ravel()
    if e.shape != s.shape:
        raise ValueError(f"errors and sigmas must be the same length; got {e.size} and {s.size}")
    ok = np.isfinite(e) & np.isfinite(s) & (s > 0.0)
    if not ok.any():
        return math.nan
    return float(np.sqrt(np.mean((e[ok] / s[ok]) ** 2)))


def wilson_interval(k: int, n: int, level: float = LEVEL) -> tuple[float, float]:
    """The Wilson score interval of the proportion ``k / n`` at ``level`` (a coverage's, say: how
    often the truth fell within ±U in ``n`` trials), ``(lo, hi)`` in [0, 1]."""
    from scipy.stats import norm

    if not (0 <= k <= n and n > 0):
        raise ValueError(f"need 0 ≤ k ≤ n and n > 0; got k = {k}, n = {n}")
    z = float(norm.ppf(0.5 + _level(level) / 2.0))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Contribution:
    """One source of a GUM budget: its standard uncertainty ``u`` (its own unit), sensitivity
    coefficient ``sensitivity`` (result's unit per source's unit) and degrees of freedom ``dof``
    (∞: a Type-B uncertainty taken as exactly known; Type A: observations − 1)."""

    source: str
    u: float
    sensitivity: float = 1.0
    dof: float = math.inf
    type: str = "B"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.u) and self.u >= 0.0):
            raise ValueError(f"{self.source}: u must be a finite number ≥ 0; got {self.u}")
        if not math.isfinite(self.sensitivity):
            raise ValueError(f"{self.source}: sensitivity must be finite; got {self.sensitivity}")
        if not self.dof > 0:
            raise ValueError(f"{self.source}: dof must be above 0; got {self.dof}")
        if self.type not in ("A", "B"):
            raise ValueError(f"{self.source}: type must be 'A' or 'B'; got {self.type!r}")

    @property
    def contribution(self) -> float:
        """``|c_i|·u_i``, in the result's unit."""
        return abs(self.sensitivity) * self.u


def combined_uncertainty(contributions: Iterable[Contribution]) -> float:
    """``u_c = √Σ (c_i u_i)²`` of uncorrelated contributions (JCGM 100 §5.1.2), the result's unit."""
    return math.sqrt(sum(c.contribution**2 for c in contributions))


def welch_satterthwaite(contributions: Sequence[Contribution]) -> float:
    """The effective degrees of freedom ``u_c⁴ / Σ (c_i u_i)⁴/ν_i`` (JCGM 100 eq. G.2b); ∞ when
    every contribution's ν is ∞ (or every contribution is 0)."""
    uc = combined_uncertainty(contributions)
    denominator = sum(c.contribution**4 / c.dof for c in contributions if math.isfinite(c.dof))
    if denominator == 0.0 or uc == 0.0:
        return math.inf
    return uc**4 / denominator


def coverage_factor(dof: float, level: float = LEVEL) -> float:
    """``k = t_{(1+level)/2, dof}`` (JCGM 100 §G.3), the normal quantile for ``dof = ∞`` (1.960 at 95 %)."""
    p = 0.5 + _level(level) / 2.0
    if not dof > 0:
        raise ValueError(f"dof must be above 0; got {dof}")
    return float(stats.norm.ppf(p) if math.isinf(dof) else stats.t.ppf(p, dof))


@dataclass(frozen=True)
class Expanded:
    """A result with its GUM uncertainty: ``value``, combined standard uncertainty ``u``, expanded
    ``U = k·u`` at ``level``, coverage factor ``k`` and effective degrees of freedom ``dof``
    (∞: Type B only), all in the result's unit but ``k`` and ``dof``."""

    value: float
    u: float
    U: float
    k: float
    dof: float
    level: float = LEVEL

    def to_json(self) -> dict[str, Any]:
        """``{value, u, U, k, dof}``; an infinite ``dof`` is written ``null``."""
        return {
            "value": self.value,
            "u": self.u,
            "U": self.U,
            "k": self.k,
            "dof": self.dof if math.isfinite(self.dof) else None,
        }


def expanded(value: float, contributions: Sequence[Contribution], level: float = LEVEL) -> Expanded:
    """``value`` with the combined, effective-dof and expanded uncertainty of ``contributions``
    (module docstring)."""
    if not contributions:
        raise ValueError("contributions must name at least one source")
    uc = combined_uncertainty(contributions)
    dof = welch_satterthwaite(contributions)
    k = coverage_factor(dof, level)
    return Expanded(float(value), uc, k * uc, k, dof, level)
