"""Centroid methods on a spot's cutout: positions, uncertainties and flags.

Every method takes a :class:`Cutout` — a block of the image in counts (photo-electrons when
the gain is known), its position in the frame, the background level and the background
pixels' noise — and
returns a :class:`Centroid` in frame pixel positions (METHOD.md §7: column, row, integer at
pixel centres). Uncertainties are 1σ, px, from the propagated pixel noise (shot noise of
signal and background, plus read noise): moments by linear propagation, the fits from their
Fisher information.

- ``com``: centre of mass of the background-subtracted cutout;
- ``tcom``: centre of mass of the pixels above ``background + k·σ``, weighted by their excess;
- ``iwcog``: iteratively weighted centre of gravity, a Gaussian weight of the spot's own width
  re-centred until it moves less than 1e-6 px;
- ``gauss``: least-squares fit of the pixel-integrated Gaussian (:mod:`pipeline.psf`);
- ``mle``: Poisson maximum-likelihood fit of the same model to the background-subtracted
  counts, the background's noise σ folded in by the shifted-Poisson approximation
  (counts − background + σ² ~ Poisson(μ + σ²)), started from the moments and maximised by
  Newton's method in NumPy (the exact Hessian of the likelihood, Levenberg–Marquardt damping by
  the Fisher information, the bounds σ > 0.1 px, N > 0 kept by an active set) to the maximum
  itself (the gradient within 1e-5 of the parameters' own σ); it reaches the Cramér–Rao bound
  (:mod:`pipeline.crb`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from avubench.pipeline.method_names import METHOD_NAMES
from avubench.pipeline.psf import gaussian_pixels, gaussian_pixels_derivatives, gaussian_pixels_grad

__all__ = ["METHODS", "Centroid", "Cutout", "centroid"]


@dataclass(frozen=True)
class Cutout:
    """A block ``data[row, col]`` (counts) whose ``[0, 0]`` is pixel ``(x0, y0)`` of the frame.

    ``background``: counts per pixel under the spot; ``noise``: σ of a background pixel, counts
    (read noise and the background's own shot noise together).
    """

    data: NDArray[np.float64]
    x0: int
    y0: int
    background: float
    noise: float = 0.0

    def grid(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Frame pixel positions ``(x, y)`` of the cutout's pixels: a row ``x[0, col]`` and a column
        ``y[row, 0]``, which broadcast to every pixel (a separable model is evaluated once a column
        and once a row, each pixel's figure the same float as on the whole grid)."""
        h, w = self.data.shape
        return np.arange(w, dtype=np.float64)[None, :] + float(self.x0), np.arange(h, dtype=np.float64)[
            :, None
        ] + float(self.y0)

    def variance(self) -> NDArray[np.float64]:
        """Per-pixel noise variance: the spot's (non-negative) counts plus the background's σ²."""
        return np.maximum(self.data - self.background, 0.0) + self.noise**2


@dataclass(frozen=True)
class Centroid:
    """A measured spot position ``(x, y)``, px, its 1σ uncertainties, and how it went."""

    method: str
    x: float
    y: float
    sigma_x: float
    sigma_y: float
    flags: tuple[str, ...] = ()
    extra: dict[str, float] = field(default_factory=dict)


def _moments(c: Cutout, w: NDArray[np.float64], method: str, flags: tuple[str, ...] = ()) -> Centroid:
    """Weighted centre of mass, ``w`` the weight of each pixel, and its propagated σ."""
    x, y = c.grid()
    total = float(w.sum())
    if not total > 0.0:
        return Centroid(method, math.nan, math.nan, math.nan, math.nan, (*flags, "no_signal"))
    mx, my = float((w * x).sum() / total), float((w * y).sum() / total)
    var = c.variance()
    sx = math.sqrt(float(((x - mx) ** 2 * var * (w != 0)).sum())) / total
    sy = math.sqrt(float(((y - my) ** 2 * var * (w != 0)).sum())) / total
    return Centroid(method, mx, my, sx, sy, flags)


def com(c: Cutout) -> Centroid:
    """Centre of mass of the background-subtracted cutout."""
    return _moments(c, c.data - c.background, "com")


def tcom(c: Cutout, k: float = 3.0) -> Centroid:
    """Centre of mass of the pixels above ``background + k·σ_pixel``, weighted by their excess."""
    thr = c.background + k * c.noise
    return _moments(c, np.maximum(c.data - thr, 0.0), "tcom")


def _width(c: Cutout) -> float:
    """The spot's rms width (px) from its second moments, at least 0.3 px."""
    x, y = c.grid()
    w = np.maximum(c.data - c.background, 0.0)
    t = w.sum()
    if t <= 0:
        return 1.0
    mx, my = (w * x).sum() / t, (w * y).sum() / t
    return max(0.3, math.sqrt(float((w * ((x - mx) ** 2 + (y - my) ** 2)).sum() / t) / 2.0))


def iwcog(c: Cutout, max_iter: int = 100) -> Centroid:
    """Iteratively weighted centre of gravity (Gaussian weight of the spot's width)."""
    x, y = c.grid()
    s = _width(c)
    start = com(c)
    mx, my = start.x, start.y
    signal = c.data - c.background
    flags: tuple[str, ...] = ("no_convergence",)
    for _ in range(max_iter):
        w = signal * np.exp(-((x - mx) ** 2 + (y - my) ** 2) / (2 * s * s))
        r = _moments(c, w, "iwcog")
        if not math.isfinite(r.x):
            return r
        moved = math.hypot(r.x - mx, r.y - my)
        mx, my = r.x, r.y
        if moved < 1e-6:
            flags = ()
            break
    return Centroid("iwcog", mx, my, r.sigma_x, r.sigma_y, flags)


def _start(c: Cutout) -> NDArray[np.float64]:
    m = com(c)
    x0 = m.x if math.isfinite(m.x) else c.x0 + c.data.shape[1] / 2
    y0 = m.y if math.isfinite(m.y) else c.y0 + c.data.shape[0] / 2
    N = max(float((c.data - c.background).sum()), 1.0)
    return np.array([x0, y0, _width(c), N, c.background])


def _bounds(c: Cutout) -> tuple[list[float], list[float]]:
    h, w = c.data.shape
    lo = [c.x0 - 0.5, c.y0 - 0.5, 0.1, 1e-9, c.background - 10 * (c.noise + 1)]
    hi = [c.x0 + w - 0.5, c.y0 + h - 0.5, max(h, w), np.inf, np.inf]
    return lo, hi


def _fisher_sigmas(c: Cutout, p: NDArray[np.float64]) -> tuple[float, float]:
    """σ of x0, y0 from the Fisher information at fitted parameters ``p`` (background-subtracted)."""
    x, y = c.grid()
    mu = gaussian_pixels(x, y, *p)
    g = gaussian_pixels_grad(x, y, *p[:4])
    J = np.stack([g[n].ravel() for n in ("x0", "y0", "sigma", "N", "b")])
    info = (J / (np.maximum(mu.ravel(), 0.0) + c.noise**2)) @ J.T
    try:
        cov = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        return math.nan, math.nan
    return math.sqrt(max(cov[0, 0], 0.0)), math.sqrt(max(cov[1, 1], 0.0))


def gauss(c: Cutout) -> Centroid:
    """Least-squares fit of the pixel-integrated Gaussian (position, width, flux, background)."""
    x, y = c.grid()
    d = c.data.ravel()

    def resid(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return gaussian_pixels(x, y, *p).ravel() - d

    def jac(p: NDArray[np.float64]) -> NDArray[np.float64]:
        g = gaussian_pixels_grad(x, y, *p[:4])
        return np.stack([g[n].ravel() for n in ("x0", "y0", "sigma", "N", "b")], axis=1)

    fit = least_squares(resid, _start(c), jac=jac, bounds=_bounds(c), xtol=1e-12, ftol=1e-12, gtol=1e-12)
    flags = () if fit.success else ("no_convergence",)
    J = fit.jac
    dof = max(1, d.size - 5)
    s2 = float((fit.fun**2).sum()) / dof
    try:
        cov = np.linalg.inv(J.T @ J) * s2
        sx, sy = math.sqrt(max(cov[0, 0], 0.0)), math.sqrt(max(cov[1, 1], 0.0))
    except np.linalg.LinAlgError:
        sx = sy = math.nan
    p = fit.x
    return Centroid(
        "gauss", float(p[0]), float(p[1]), sx, sy, flags, {"sigma_px": float(p[2]), "flux": float(p[3])}
    )


_NAMES = ("x0", "y0", "sigma", "N", "b")


def _poisson_terms(
    x: NDArray[np.float64], y: NDArray[np.float64], d: NDArray[np.float64], r2: float, p: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The shifted-Poisson negative log-likelihood ``Σ μ' − d·ln μ'`` (``μ' = μ + r2``, ``d`` the
    shifted counts) at ``p`` = (x0 px, y0 px, σ px, N counts, b counts), its gradient, its Hessian
    and its Fisher information (the expected Hessian, 5 × 5), from one separable evaluation of the
    model and its derivatives."""
    model, g, h = gaussian_pixels_derivatives(x, y, *p)
    mu = np.maximum(model.ravel() + r2, 1e-12)
    J = np.stack([g[n].ravel() for n in _NAMES])
    w = 1.0 - d / mu
    hess = (J * (d / (mu * mu))) @ J.T
    for (a, b), v in h.items():
        i, j = _NAMES.index(a), _NAMES.index(b)
        hess[i, j] += float(w @ v.ravel())
        hess[j, i] = hess[i, j]
    return float((mu - d * np.log(mu)).sum()), J @ w, hess, (J / mu) @ J.T


#: A likelihood's rounding, relative: its sum over a cutout's pixels carries about this many ulps.
_ROUNDING = 64 * np.finfo(np.float64).eps


def _log_background_terms(
    x: NDArray[np.float64], y: NDArray[np.float64], d: NDArray[np.float64], r2: float, q: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """:func:`_poisson_terms` with the background in log: ``q`` = (x0, y0, σ, N, u), the background
    ``b = e^u − r2`` (so ``b + r2``, the shifted model's floor, stays positive). The chain rule with
    ``s = e^u``: ``∂/∂u = s ∂/∂b``, ``∂²/∂u² = s² ∂²/∂b² + s ∂/∂b``. Where a frame has neither noise
    nor background, the floor ``b + r2`` starts near 0 and the likelihood is a log barrier in it:
    Newton's steps in ``b`` only double it, one step each; in ``u`` they go straight to its optimum."""
    s = math.exp(float(q[4]))
    p = q.copy()
    p[4] = s - r2
    f, g, h, info = _poisson_terms(x, y, d, r2, p)
    scale = np.array([1.0, 1.0, 1.0, 1.0, s])
    hess = h * np.outer(scale, scale)
    hess[4, 4] += s * g[4]
    return f, g * scale, hess, info * np.outer(scale, scale)


def _newton(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    d: NDArray[np.float64],
    r2: float,
    p: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    max_iter: int = 200,
    terms: Callable[..., tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]] = (
        _poisson_terms
    ),
) -> tuple[NDArray[np.float64], bool]:
    """Minimise ``terms``' likelihood (:func:`_poisson_terms`, or another parametrisation of it with
    the same first four parameters) from ``p`` inside the box ``[lo, hi]``: the fitted parameters and
    whether they converged.

    Levenberg–Marquardt on Newton's step: each step solves ``(H + λ·diag F) δ = −∇`` (``H`` the
    Hessian, ``F`` the Fisher information) on the parameters that are free (one on its bound whose
    gradient pushes it out stays there); it moves the centre at most one spot width (σ, at least
    ½ px) and σ and N at most by half, and is clipped to the box. A step that lowers the likelihood
    is taken and λ falls tenfold; one that does not (or that climbs) is refused and λ rises tenfold.
    Converged when the gradient, measured by the Fisher information (``∇·F⁻¹·∇``), is below 1e-10
    (every parameter within about 1e-5 of its own σ of the maximum) or below the likelihood's own
    rounding (:data:`_ROUNDING` of it: a bright spot's likelihood, millions, is not resolved to
    1e-10), each followed by one undamped Newton step; and when no step lowers the
    likelihood any more, even at λ = 1e16 (its rounding reached: a spot much narrower than a
    pixel, whose position inside the pixel the likelihood barely sees, ends so); not converged
    after ``max_iter`` steps."""
    f, grad, hess, info = terms(x, y, d, r2, p)
    lam = 1e-3
    for _ in range(max_iter):
        free = ~(((p <= lo) & (grad > 0.0)) | ((p >= hi) & (grad < 0.0)))
        sub = np.ix_(free, free)
        gf = grad[free]
        try:
            measure = float(gf @ np.linalg.solve(info[sub], gf))
        except np.linalg.LinAlgError:
            measure = math.inf
        # Converged below 1e-10, or where a Newton step would lower the likelihood by less than its
        # own rounding (``measure`` is twice that decrease): no step could be told better any more.
        if measure < max(1e-10, _ROUNDING * abs(f)):
            # One more undamped step (Newton's convergence is quadratic): the maximum to rounding.
            step = np.linalg.solve(hess[sub], -gf) if np.all(np.linalg.eigvalsh(hess[sub]) > 0) else 0.0
            trial = p.copy()
            trial[free] += step
            trial = np.clip(trial, lo, hi)
            return (trial if terms(x, y, d, r2, trial)[0] <= f else p), True
        while True:
            try:
                step = np.linalg.solve(hess[sub] + lam * np.diag(np.diag(info[sub])), -gf)
            except np.linalg.LinAlgError:
                step = None
            if step is not None and float(gf @ step) < 0.0:
                delta = np.zeros_like(p)
                delta[free] = step
                limit = np.array([max(p[2], 0.5), max(p[2], 0.5), 0.5 * p[2], 0.5 * p[3], np.inf])
                trial = np.clip(
                    p + delta * min(1.0, float(np.min(limit / np.maximum(np.abs(delta), 1e-300)))), lo, hi
                )
                f_t, grad_t, hess_t, info_t = terms(x, y, d, r2, trial)
                if f_t < f:
                    p, f, grad, hess, info = trial, f_t, grad_t, hess_t, info_t
                    lam = max(lam / 10.0, 1e-12)
                    break
            lam *= 10.0
            if lam > 1e16:
                return p, True
    return p, False


def mle(c: Cutout) -> Centroid:
    """Poisson maximum-likelihood fit of the pixel-integrated Gaussian (shifted Poisson for read noise).

    Started from the moments (:func:`com`, the second-moment width, the summed counts), fitted by
    :func:`_newton`; flagged ``no_convergence`` when it did not converge."""
    x, y = c.grid()
    r2 = max(c.noise**2, 1e-12)
    d = np.maximum(c.data - c.background + r2, 0.0).ravel()
    p0 = _start(c)
    p0[4] = 0.0  # the fitted background is what is left after subtracting c.background
    lo, hi = _bounds(c)
    # The background in log (:func:`_log_background_terms`): its floor b + r2 at least 1e-9, and
    # below the cutout's whole signal (no pixel's background can exceed it).
    lo[4], hi[4] = math.log(1e-9), math.log(max(float(d.sum()), 1.0) + 1e-9)
    lo_a, hi_a = np.array(lo), np.array(hi)
    q0 = p0.copy()
    q0[4] = math.log(max(p0[4] + r2, 1e-9))
    q, converged = _newton(x, y, d, r2, np.clip(q0, lo_a, hi_a), lo_a, hi_a, terms=_log_background_terms)
    p = q.copy()
    p[4] = math.exp(float(q[4])) - r2
    flags = () if converged else ("no_convergence",)
    sx, sy = _fisher_sigmas(c, p)  # the variance model ignores c.background: p is above it
    return Centroid(
        "mle", float(p[0]), float(p[1]), sx, sy, flags, {"sigma_px": float(p[2]), "flux": float(p[3])}
    )


#: The methods by name.
METHODS: dict[str, Callable[[Cutout], Centroid]] = {
    "com": com,
    "tcom": tcom,
    "iwcog": iwcog,
    "gauss": gauss,
    "mle": mle,
}
assert tuple(METHODS) == METHOD_NAMES, "pipeline/method_names.py lists the built-in methods in this order"


def centroid(c: Cutout, method: str = "mle") -> Centroid:
    """The centroid of ``c`` by ``method`` (one of :data:`METHODS`)."""
    if method not in METHODS:
        raise ValueError(f"centroid method must be one of {', '.join(METHODS)}; got {method!r}")
    return METHODS[method](c)
