"""Simulated launches: the seed's trial protocol, frame by frame (METHOD.md §8).

A launch is ``campaign.segments`` segments of ``frames_per_segment`` frames, one every
``frame_period_s``; segment k sits at the design autocollimation attitude offset by
``segment_offset_arcsec`` on φ and ψ, at the angle 2πk/segments (one segment: at the design
attitude). Draws, all from ``numpy.random.default_rng([campaign.seed, launch])``:

- per launch: a re-stabilisation offset of the platform (σ ``restab_arcsec`` per axis), a
  thermal change of the actual mounting α, γ (σ ``thermal_arcsec``), and an error of the
  mirror's passport angles (σ ``passport_sigma_arcsec``: the mirror's true normal differs from
  the passport that the solvers use);
- per segment: a platform drift rate (σ ``drift_arcsec_per_s`` per axis);
- per frame: stabilisation jitter (σ ``jitter_arcsec`` per axis), angle-sensor noise (σ
  ``sensor_noise_arcsec``) and quantisation (``sensor_quantum_arcsec``) of the readings, source
  flicker (σ ``flicker_percent`` of the power), and the frame's own seed for the render and the
  detector.

Each frame is rendered at the platform's true angles with the true mounting and mirror, turned
into DN by the detector, and measured by the pipeline, which solves α, γ from the gimbal
*readings* and the *passport*, as the real method must. Angles in the records in arcseconds.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.table import Column, Table
from avubench.optics.geometry import GimbalAngles
from avubench.optics.units import ARCSEC
from avubench.pipeline.plugins import Plugin

__all__ = [
    "SEED_TABLE",
    "AngleStatistics",
    "FrameDraw",
    "LaunchMean",
    "LaunchStatistics",
    "launch_means",
    "launch_statistics",
    "plan_launch",
    "run_frame",
    "run_frames",
    "truth_bench",
    "truth_values",
]

#: The seed's figures (METHOD.md §8), у.е.: instrument (or channel) → statistic → value.
SEED_TABLE = {
    "1": {"within_alpha": 0.82, "within_gamma": 0.314, "between_alpha": 1.59, "between_gamma": 1.9},
    "2": {"within_alpha": 1.3, "within_gamma": 1.1, "between_alpha": 1.9, "between_gamma": 1.7},
}


@dataclass(frozen=True)
class FrameDraw:
    """One frame of a launch: when, where the platform really is, what the sensors read, the truth."""

    launch: int
    segment: int
    frame: int
    t_s: float
    true_gimbal: GimbalAngles
    readings: GimbalAngles
    flicker: float
    alpha_arcsec: float
    gamma_arcsec: float
    ke_A_arcsec: float
    ke_h_arcsec: float
    seed: int


def _quantise(v: float, q: float) -> float:
    return round(v / q) * q if q > 0 else v


def plan_launch(bench: BenchConfig, launch: int) -> list[FrameDraw]:
    """The frames of launch number ``launch`` (module docstring)."""
    c, m, k = bench.campaign, bench.mounting, bench.mirror
    rng = np.random.default_rng([c.seed, launch])
    restab = rng.normal(0.0, c.restab_arcsec, 3) * ARCSEC
    thermal = [float(v) for v in rng.normal(0.0, c.thermal_arcsec, 2)]
    passport_err = [float(v) for v in rng.normal(0.0, c.passport_sigma_arcsec, 2)]
    design = bench.design_gimbal()
    q = c.sensor_quantum_arcsec * ARCSEC
    draws = []
    for seg in range(c.segments):
        if c.segments == 1:
            d_phi = d_psi = 0.0
        else:
            a = 2.0 * math.pi * seg / c.segments
            d_phi, d_psi = c.segment_offset_arcsec * math.cos(a), c.segment_offset_arcsec * math.sin(a)
        drift = rng.normal(0.0, c.drift_arcsec_per_s, 3) * ARCSEC
        base = design.offset(d_phi * ARCSEC + restab[0], d_psi * ARCSEC + restab[1], restab[2])
        for f in range(c.frames_per_segment):
            t = f * c.frame_period_s
            jit = rng.normal(0.0, c.jitter_arcsec, 3) * ARCSEC
            true = base.offset(*(drift * t + jit))
            noise = rng.normal(0.0, c.sensor_noise_arcsec, 3) * ARCSEC
            read = GimbalAngles(
                _quantise(true.phi + noise[0], q),
                _quantise(true.psi + noise[1], q),
                _quantise(true.theta + noise[2], q),
            )
            flicker = max(0.0, 1.0 + float(rng.normal(0.0, c.flicker_percent / 100.0)))
            seed = int(rng.integers(0, 2**31 - 1))
            alpha, gamma = m.alpha_arcsec + thermal[0], m.gamma_arcsec + thermal[1]
            ke_A, ke_h = k.ke_A_arcsec + passport_err[0], k.ke_h_arcsec + passport_err[1]
            draws.append(FrameDraw(launch, seg, f, t, true, read, flicker, alpha, gamma, ke_A, ke_h, seed))
    return draws


def truth_values(bench: BenchConfig, d: FrameDraw) -> dict[str, float]:
    """The bench values (``section.key`` → value) that make ``bench`` what it really is during ``d``."""
    return {
        "mounting.alpha_arcsec": d.alpha_arcsec,
        "mounting.gamma_arcsec": d.gamma_arcsec,
        "mirror.ke_A_arcsec": d.ke_A_arcsec,
        "mirror.ke_h_arcsec": d.ke_h_arcsec,
        "source.power_nw": bench.source.power_nw * d.flicker,
    }


def truth_bench(bench: BenchConfig, d: FrameDraw) -> BenchConfig:
    """The bench as it really is during frame ``d``: mounting, mirror and source power."""
    return bench.with_values(truth_values(bench, d))


def run_frames(
    bench: BenchConfig, draws: list[FrameDraw], method: str | Plugin = "mle", save_to: str | None = None
) -> list[dict[str, Any]]:
    """:func:`run_frame` of each of ``draws``, in order (a launch: one task); with ``save_to``, each
    frame's DN is also written under that folder (:func:`avubench.bench.studies.launch_folder.save_frame`)."""
    on_frame = None
    if save_to is not None:
        from avubench.bench.studies.launch_folder import save_frame

        on_frame = functools.partial(save_frame, save_to)
    return [run_frame(bench, d, method, on_frame) for d in draws]


def run_frame(
    bench: BenchConfig,
    d: FrameDraw,
    method: str | Plugin = "mle",
    on_frame: Callable[[FrameDraw, np.ndarray], None] | None = None,
) -> dict[str, Any]:
    """Render, detect and measure frame ``d``; α, γ by both solvers against the launch's truth.

    ``on_frame`` is handed the draw and the detector's DN frame (uint16, ``img[row, col]``) before
    it is measured (``campaign --save-frames``)."""
    from avubench.pipeline.measure import known_spot, measure
    from avubench.scenes.detector import detect_frame
    from avubench.scenes.render import render_frame

    tb = truth_bench(bench, d)
    truth = tb.instrument(d.true_gimbal)
    frame = render_frame(truth, tb.render_settings(), seed=d.seed)
    dn = detect_frame(truth, frame.irradiance, d.seed).dn
    if on_frame is not None:
        on_frame(d, dn)
    # The pipeline knows only the passport bench and the readings: it looks for the spot where
    # they put it, not where the truth does.
    known = bench.instrument(d.readings)
    meas = measure(dn, known, method, known_spot(known))
    row: dict[str, Any] = {
        "launch": d.launch, "segment": d.segment, "frame": d.frame, "t_s": d.t_s, "seed": d.seed,
        "true_alpha_arcsec": d.alpha_arcsec, "true_gamma_arcsec": d.gamma_arcsec,
        "flags": ",".join(meas.flags),
        "x_px": meas.centroid.x if meas.centroid else math.nan,
        "y_px": meas.centroid.y if meas.centroid else math.nan,
    }  # fmt: skip
    solutions = meas.solution.solutions if meas.solution else {}
    for name in ("paper", "exact"):
        sol = solutions.get(name)
        a, g = (sol.alpha_arcsec, sol.gamma_arcsec) if sol else (math.nan, math.nan)
        row[f"{name}_alpha_arcsec"], row[f"{name}_gamma_arcsec"] = a, g
        row[f"{name}_alpha_error_arcsec"] = a - d.alpha_arcsec
        row[f"{name}_gamma_error_arcsec"] = g - d.gamma_arcsec
    return row


def launch_means(rows: list[dict[str, Any]], column: str) -> np.ndarray:
    """Each launch's mean of ``column`` over its frames (NaN frames left out), in launch order
    (NaN for a launch with none)."""
    launches = sorted({r["launch"] for r in rows})
    out = []
    for k in launches:
        v = np.array([r[column] for r in rows if r["launch"] == k], dtype=float)
        out.append(float(np.mean(v[np.isfinite(v)])) if np.isfinite(v).any() else math.nan)
    return np.array(out)


@dataclass(frozen=True)
class AngleStatistics:
    """One solver's statistics of one angle: σ within a launch, σ launch to launch, bias; arcsec and у.е."""

    within_arcsec: float
    between_arcsec: float
    bias_arcsec: float
    ue_arcsec: float

    @property
    def within_ue(self) -> float:
        """σ within a launch, у.е."""
        return self.within_arcsec / self.ue_arcsec

    @property
    def between_ue(self) -> float:
        """σ launch to launch, у.е."""
        return self.between_arcsec / self.ue_arcsec

    @property
    def bias_ue(self) -> float:
        """Bias against truth, у.е."""
        return self.bias_arcsec / self.ue_arcsec

    def to_json(self) -> dict[str, float]:
        """``within_arcsec``, ``between_arcsec``, ``bias_arcsec`` and the same in у.е. (``*_ue``)."""
        return {
            "within_arcsec": self.within_arcsec,
            "between_arcsec": self.between_arcsec,
            "bias_arcsec": self.bias_arcsec,
            "within_ue": self.within_ue,
            "between_ue": self.between_ue,
            "bias_ue": self.bias_ue,
        }


@dataclass(frozen=True)
class LaunchMean:
    """One launch's mean α, γ over its frames (NaN frames left out), exact solver, arcsec."""

    launch: Any
    alpha_arcsec: float
    gamma_arcsec: float

    def to_json(self) -> dict[str, Any]:
        """``{"launch", "alpha_arcsec", "gamma_arcsec"}``."""
        return {"launch": self.launch, "alpha_arcsec": self.alpha_arcsec, "gamma_arcsec": self.gamma_arcsec}


@dataclass(frozen=True)
class LaunchStatistics:
    """The launches' statistics per solver (``"paper"``, ``"exact"``) and angle (``"alpha"``, ``"gamma"``),
    and each launch's mean (exact solver)."""

    launches: int
    frames: int
    ue_arcsec: float
    solvers: dict[str, dict[str, AngleStatistics]]
    means: tuple[LaunchMean, ...] = ()

    def __getitem__(self, solver: str) -> dict[str, AngleStatistics]:
        """The statistics of ``solver`` by angle."""
        return self.solvers[solver]

    def to_json(self) -> dict[str, Any]:
        """``launches``, ``frames``, ``ue_arcsec``, one object per solver, and the seed's table."""
        return {
            "launches": self.launches,
            "frames": self.frames,
            "ue_arcsec": self.ue_arcsec,
            **{s: {a: v.to_json() for a, v in by.items()} for s, by in self.solvers.items()},
            "seed_table_ue": SEED_TABLE,
            "launch_means": [m.to_json() for m in self.means],
        }

    def table(self) -> Table:
        """σ within a launch, σ launch to launch and bias per solver and angle, beside the seed's, у.е."""
        rows: list[tuple[Any, ...]] = []
        for name in ("paper", "exact"):
            for ang in ("alpha", "gamma"):
                st = self.solvers[name][ang]
                rows.append((f"{name} {ang}", st.within_ue, st.between_ue, st.bias_ue))
        for inst, v in SEED_TABLE.items():
            rows.append((f"seed, instrument {inst}: α", v["within_alpha"], v["between_alpha"], math.nan))
            rows.append((f"seed, instrument {inst}: γ", v["within_gamma"], v["between_gamma"], math.nan))
        return Table.of(
            f"{self.launches} launches, {self.frames} frames (1 у.е. = {self.ue_arcsec:g}″)",
            (
                "",
                Column("σ within a launch", "у.е."),
                Column("σ launch to launch", "у.е."),
                Column("bias", "у.е."),
            ),
            rows,
        )


def launch_statistics(rows: list[dict[str, Any]], ue_arcsec: float) -> LaunchStatistics:
    """σ within a launch and from launch to launch, and the bias against truth, per solver.

    Within: the RMS over launches of each launch's standard deviation of its frames' estimates.
    Launch to launch: the standard deviation of the launches' mean estimates (it includes the
    real launch-to-launch change of the mounting, as the seed's figure does). Bias: the mean over
    launches of (launch mean − launch truth). Arcseconds, and in у.е. of ``ue_arcsec``.
    """
    launches = sorted({r["launch"] for r in rows})
    solvers: dict[str, dict[str, AngleStatistics]] = {}
    for name in ("paper", "exact"):
        stats = {}
        for ang in ("alpha", "gamma"):
            per = [np.array([r[f"{name}_{ang}_arcsec"] for r in rows if r["launch"] == k]) for k in launches]
            err = [
                np.array([r[f"{name}_{ang}_error_arcsec"] for r in rows if r["launch"] == k])
                for k in launches
            ]
            within = (
                float(np.sqrt(np.nanmean([np.nanvar(p, ddof=1) for p in per])))
                if min(map(len, per)) > 1
                else math.nan
            )
            means = launch_means(rows, f"{name}_{ang}_arcsec")
            between = float(np.std(means, ddof=1)) if len(means) > 1 else math.nan
            bias = float(np.nanmean([np.nanmean(e) for e in err]))
            stats[ang] = AngleStatistics(within, between, bias, ue_arcsec)
        solvers[name] = stats
    alphas, gammas = launch_means(rows, "exact_alpha_arcsec"), launch_means(rows, "exact_gamma_arcsec")
    means = tuple(LaunchMean(k, float(a), float(g)) for k, a, g in zip(launches, alphas, gammas, strict=True))
    return LaunchStatistics(len(launches), len(rows), ue_arcsec, solvers, means)
