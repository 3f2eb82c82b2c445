"""Simulated launches: the paper's trial protocol, frame by frame (METHOD.md §8).

A launch is ``campaign.segments`` segments of ``frames_per_segment`` frames, one every
``frame_period_s``; segment k sits at the design autocollimation attitude offset by
``segment_offset_arcsec`` on φ and ψ, at the angle 2πk/segments (one segment: at the design
attitude). Draws, all from ``numpy.random.default_rng([campaign.seed, launch])``:

- per instrument (one Monte Carlo trial; :func:`instrument_draw`, its own stream, shared by all
  the instrument's launches): the error of the mirror's passport angles (σ
  ``passport_sigma_arcsec``, ``passport_h_sigma_arcsec``: the mirror's true normal differs from
  the passport that the solvers use), the knowledge error of the bores ρψ, ρθ (σ
  ``bore_knowledge_arcsec``: the truth differs from the gimbal section), and the angle sensors'
  zero offsets, scale errors and harmonic errors per axis;
- per launch: a re-stabilisation offset of the platform (σ ``restab_arcsec`` per axis), a
  thermal change of the actual mounting α, γ (σ ``thermal_arcsec``, ``thermal_gamma_arcsec``);
- per segment: a platform drift rate (σ ``drift_arcsec_per_s`` per axis);
- per frame: stabilisation jitter (σ ``jitter_arcsec`` per axis), angle-sensor noise (σ
  ``sensor_noise_arcsec``, ψ: ``sensor_noise_psi_arcsec``) and quantisation
  (``sensor_quantum_arcsec``) of the readings, the mounting's wander on its seats (σ
  ``wander_alpha_arcsec``, ``wander_gamma_arcsec``: the truth moves), source flicker (σ
  ``flicker_percent`` of the power), and the frame's own seed for the render and the detector.

An absent per-axis key means "as its shared key" (:meth:`~avubench.bench.config.Bench.resolved`).

Each frame is rendered at the platform's true angles with the true mounting and mirror, turned
into DN by the detector, and measured by the pipeline, which solves α, γ from the gimbal
*readings* and the *passport*, as the real method must. Angles in the records in arcseconds.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from avubench.bench.config import BenchConfig
from avubench.bench.output.table import Column, Table, interval_text
from avubench.optics.geometry import GimbalAngles
from avubench.optics.units import ARCSEC, to_arcsec
from avubench.pipeline.plugins import Plugin

__all__ = [
    "PAPER_TABLE",
    "AngleStatistics",
    "FrameDraw",
    "InstrumentDraw",
    "LaunchMean",
    "LaunchRun",
    "LaunchStatistics",
    "instrument_draw",
    "launch_means",
    "launch_statistics",
    "plan_launch",
    "run_frame",
    "run_frames",
    "run_launch",
    "truth_bench",
    "truth_values",
]

#: The paper's figures (METHOD.md §8), у.е.: instrument (or channel) → statistic → value.
PAPER_TABLE = {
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
    rho_psi_error_arcsec: float = 0.0
    rho_theta_error_arcsec: float = 0.0
    instrument: int = 0


def _quantise(v: float, q: float) -> float:
    return round(v / q) * q if q > 0 else v


@dataclass(frozen=True)
class InstrumentDraw:
    """What is fixed for one instrument (one Monte Carlo trial), shared by all its launches, arcsec.

    ``passport``: (A_KE, h_KE) true minus passport; ``bore``: (ρψ, ρθ) true minus the gimbal
    section's; per gimbal axis (φ, ψ, θ): the angle sensors' ``zero`` offsets, ``scale`` errors
    (dimensionless), ``harmonic`` amplitudes and ``phase`` (rad) of the harmonic error."""

    instrument: int
    passport: tuple[float, float]
    bore: tuple[float, float]
    zero: tuple[float, float, float]
    scale: tuple[float, float, float]
    harmonic: tuple[float, float, float]
    phase: tuple[float, float, float]

    def reading_error(self, true: GimbalAngles, order: int) -> tuple[float, float, float]:
        """The fixed part of the sensors' reading error at the true angles ``true`` (rad), rad."""
        angles = (true.phi, true.psi, true.theta)
        return tuple(
            z * ARCSEC + s * a + h * ARCSEC * math.sin(order * a + p)
            for a, z, s, h, p in zip(angles, self.zero, self.scale, self.harmonic, self.phase, strict=True)
        )  # type: ignore[return-value]


def instrument_draw(bench: BenchConfig, instrument: int = 0) -> InstrumentDraw:
    """The fixed errors of instrument number ``instrument``, from
    ``default_rng([campaign.seed, 2**32 − 1, instrument])`` (a stream no launch uses)."""
    c = bench.campaign
    rng = np.random.default_rng([c.seed, 0xFFFFFFFF, instrument])

    def three(sigma: float) -> tuple[float, float, float]:
        a, b, d = rng.normal(0.0, sigma, 3)
        return float(a), float(b), float(d)

    passport = (
        float(rng.normal(0.0, c.passport_sigma_arcsec)),
        float(rng.normal(0.0, bench.resolved("campaign.passport_h_sigma_arcsec"))),
    )
    bore_a, bore_b, _ = three(c.bore_knowledge_arcsec)
    zero = three(c.sensor_zero_arcsec)
    scale = tuple(v * 1e-6 for v in three(c.sensor_scale_ppm))
    harmonic = three(c.sensor_harmonic_arcsec)
    phase = tuple(float(v) for v in rng.uniform(0.0, 2 * math.pi, 3))
    return InstrumentDraw(instrument, passport, (bore_a, bore_b), zero, scale, harmonic, phase)  # type: ignore[arg-type]


def plan_launch(bench: BenchConfig, launch: int, instrument: int = 0) -> list[FrameDraw]:
    """The frames of launch number ``launch`` of instrument number ``instrument`` (module docstring),
    from ``default_rng([campaign.seed, launch])`` (instrument 0) or ``[seed, launch, instrument]``."""
    c, m, k = bench.campaign, bench.mounting, bench.mirror
    fixed = instrument_draw(bench, instrument)
    rng = np.random.default_rng([c.seed, launch] + ([instrument] if instrument else []))
    restab = rng.normal(0.0, c.restab_arcsec, 3) * ARCSEC
    thermal = [
        float(rng.normal(0.0, c.thermal_arcsec)),
        float(rng.normal(0.0, bench.resolved("campaign.thermal_gamma_arcsec"))),
    ]
    rng.normal(0.0, 1.0, 2)  # where the per-launch passport error was drawn: kept, so seeds stay as they were
    noise_psi = bench.resolved("campaign.sensor_noise_psi_arcsec")
    noise_sigma = np.array([c.sensor_noise_arcsec, noise_psi, c.sensor_noise_arcsec])
    wander_sigma = np.array([c.wander_alpha_arcsec, c.wander_gamma_arcsec])
    design = bench.design_gimbal()
    q = c.sensor_quantum_arcsec * ARCSEC
    ke_A, ke_h = k.ke_A_arcsec + fixed.passport[0], k.ke_h_arcsec + fixed.passport[1]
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
            noise = rng.normal(0.0, 1.0, 3) * noise_sigma * ARCSEC
            sys_err = fixed.reading_error(true, c.sensor_harmonic_order)
            read = GimbalAngles(
                _quantise(true.phi + noise[0] + sys_err[0], q),
                _quantise(true.psi + noise[1] + sys_err[1], q),
                _quantise(true.theta + noise[2] + sys_err[2], q),
            )
            flicker = max(0.0, 1.0 + float(rng.normal(0.0, c.flicker_percent / 100.0)))
            seed = int(rng.integers(0, 2**31 - 1))
            # drawn only when on, so that a bench without wander keeps its seeds as they were
            wander = rng.normal(0.0, 1.0, 2) * wander_sigma if wander_sigma.any() else np.zeros(2)
            alpha = m.alpha_arcsec + thermal[0] + float(wander[0])
            gamma = m.gamma_arcsec + thermal[1] + float(wander[1])
            draws.append(FrameDraw(launch, seg, f, t, true, read, flicker, alpha, gamma, ke_A, ke_h, seed,
                                   fixed.bore[0], fixed.bore[1], instrument))  # fmt: skip
    return draws


def truth_values(bench: BenchConfig, d: FrameDraw) -> dict[str, float]:
    """The bench values (``section.key`` → value) that make ``bench`` what it really is during ``d``."""
    return {
        "mounting.alpha_arcsec": d.alpha_arcsec,
        "mounting.gamma_arcsec": d.gamma_arcsec,
        "mirror.ke_A_arcsec": d.ke_A_arcsec,
        "mirror.ke_h_arcsec": d.ke_h_arcsec,
        "source.power_nw": bench.source.power_nw * d.flicker,
        "gimbal.rho_psi_arcsec": bench.gimbal.rho_psi_arcsec + d.rho_psi_error_arcsec,
        "gimbal.rho_theta_arcsec": bench.gimbal.rho_theta_arcsec + d.rho_theta_error_arcsec,
    }


def truth_bench(bench: BenchConfig, d: FrameDraw) -> BenchConfig:
    """The bench as it really is during frame ``d``: mounting, mirror and source power."""
    return bench.with_values(truth_values(bench, d))


@dataclass(frozen=True)
class LaunchRun:
    """One launch's frames run (:func:`run_launch`): a row per frame (:func:`run_frame`) and, where
    asked, the first frame's PNG previews ((title, PNG bytes) pairs,
    :func:`avubench.bench.output.preview.spot_previews`)."""

    rows: list[dict[str, Any]]
    previews: tuple[tuple[str, bytes], ...] = ()


def run_launch(
    bench: BenchConfig,
    draws: list[FrameDraw],
    method: str | Plugin = "mle",
    save_to: str | None = None,
    previews: bool = False,
) -> LaunchRun:
    """:func:`run_frame` of each of ``draws``, in order (a launch: one task); with ``save_to``, each
    frame's DN is also written under that folder (:func:`avubench.bench.studies.launch_folder.save_frame`);
    with ``previews``, the first frame's spot (:func:`avubench.bench.output.preview.spot_previews`:
    the analytic spot and the measured centroid marked) from the render the row was measured on
    (no second render)."""
    on_frame = None
    if save_to is not None:
        from avubench.bench.studies.launch_folder import save_frame

        on_frame = functools.partial(save_frame, save_to)
    seen: list[tuple[Any, np.ndarray]] = []
    hooks = [(lambda f, dn: seen.append((f, dn))) if previews and k == 0 else None for k in range(len(draws))]
    rows = [run_frame(bench, d, method, on_frame, hook) for d, hook in zip(draws, hooks, strict=True)]
    shown: list[tuple[str, bytes]] = []
    if seen:
        from avubench.bench.output.preview import spot_previews

        frame, dn = seen[0]
        spots = frame.spots | {"measured": (rows[0]["x_px"], rows[0]["y_px"])}
        shown = spot_previews(
            frame.irradiance, dn, spots, to_arcsec(bench.instrument().camera.pixel_angle_rad)
        )
    return LaunchRun(rows, tuple(shown))


def run_frames(
    bench: BenchConfig, draws: list[FrameDraw], method: str | Plugin = "mle", save_to: str | None = None
) -> list[dict[str, Any]]:
    """The rows of :func:`run_launch` (no previews)."""
    return run_launch(bench, draws, method, save_to).rows


def run_frame(
    bench: BenchConfig,
    d: FrameDraw,
    method: str | Plugin = "mle",
    on_frame: Callable[[FrameDraw, np.ndarray], None] | None = None,
    on_render: Callable[[Any, np.ndarray], None] | None = None,
) -> dict[str, Any]:
    """Render, detect and measure frame ``d``; α, γ by both solvers against the launch's truth.

    ``on_frame`` is handed the draw and the detector's DN frame (uint16, ``img[row, col]``) before
    it is measured (``campaign --save-frames``); ``on_render`` the rendered frame
    (:class:`avubench.scenes.render.RenderedFrame`) and that DN frame, before ``on_frame``."""
    from avubench.bench.studies.flat import frame_flat
    from avubench.pipeline.measure import known_spot, measure
    from avubench.scenes.detector import detect_frame
    from avubench.scenes.render import render_frame

    tb = truth_bench(bench, d)
    truth = tb.instrument(d.true_gimbal)
    frame = render_frame(truth, tb.render_settings(), seed=d.seed)
    dn = detect_frame(truth, frame.irradiance, d.seed).dn
    if on_render is not None:
        on_render(frame, dn.copy())
    if on_frame is not None:
        on_frame(d, dn)
    # The pipeline knows only the passport bench and the readings: it looks for the spot where
    # they put it, not where the truth does.
    known = bench.instrument(d.readings)
    meas = measure(
        dn,
        known,
        method,
        known_spot(known),
        correct_return_shift=bench.pipeline.correct_return_shift,
        flat=frame_flat(bench, known, dn.shape),
    )
    row: dict[str, Any] = {
        "instrument": d.instrument, "launch": d.launch, "segment": d.segment, "frame": d.frame,
        "t_s": d.t_s, "seed": d.seed,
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


def _launch_key(r: dict[str, Any]) -> tuple[Any, Any]:
    return (r.get("instrument", 0), r["launch"])


def launch_means(rows: list[dict[str, Any]], column: str) -> np.ndarray:
    """Each launch's mean of ``column`` over its frames (NaN frames left out), in (instrument,
    launch) order (NaN for a launch with none)."""
    launches = sorted({_launch_key(r) for r in rows})
    out = []
    for k in launches:
        v = np.array([r[column] for r in rows if _launch_key(r) == k], dtype=float)
        out.append(float(np.mean(v[np.isfinite(v)])) if np.isfinite(v).any() else math.nan)
    return np.array(out)


@dataclass(frozen=True)
class AngleStatistics:
    """One solver's statistics of one angle: σ within a launch, σ launch to launch, bias; arcsec and у.е."""

    within_arcsec: float
    between_arcsec: float
    bias_arcsec: float
    ue_arcsec: float
    within_segment_arcsec: float = math.nan
    #: The σ's degrees of freedom: frames − launches, launches − 1, segments − launches (NaN: none).
    within_dof: float = math.nan
    between_dof: float = math.nan
    within_segment_dof: float = math.nan

    def ci95_arcsec(self, kind: str) -> list[float] | None:
        """The 95 % interval of σ ``kind`` (``"within"``, ``"between"``, ``"within_segment"``), arcsec,
        by χ² with its dof (:func:`avubench.bench.statistics.sigma_ci95`); ``None`` where it has none.
        The χ² interval takes the frames (segments, launches) as independent draws."""
        from avubench.bench.statistics import sigma_ci95

        sigma, dof = getattr(self, f"{kind}_arcsec"), getattr(self, f"{kind}_dof")
        if not (math.isfinite(sigma) and math.isfinite(dof) and dof > 0):
            return None
        ci = sigma_ci95(sigma, dof)
        return [ci.lo, ci.hi]

    @property
    def within_segment_ue(self) -> float:
        """σ within a launch at segment level (the spread of its segments' means), у.е."""
        return self.within_segment_arcsec / self.ue_arcsec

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
            "within_segment_arcsec": self.within_segment_arcsec,
            "within_segment_ue": self.within_segment_ue,
            "within_ci95_arcsec": self.ci95_arcsec("within"),
            "between_ci95_arcsec": self.ci95_arcsec("between"),
            "within_segment_ci95_arcsec": self.ci95_arcsec("within_segment"),
            "within_dof": _dof(self.within_dof),
            "between_dof": _dof(self.between_dof),
            "within_segment_dof": _dof(self.within_segment_dof),
        }


def _dof(v: float) -> int | None:
    return int(v) if math.isfinite(v) else None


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
        """``launches``, ``frames``, ``ue_arcsec``, one object per solver, and the paper's table
        (``paper_table_ue``; ``seed_table_ue``, the same, is its older name), and which σ within a
        launch is the paper's kind (``paper_like_within``; ``seed_like_within`` its older name)."""
        return {
            "launches": self.launches,
            "frames": self.frames,
            "ue_arcsec": self.ue_arcsec,
            **{s: {a: v.to_json() for a, v in by.items()} for s, by in self.solvers.items()},
            "seed_table_ue": PAPER_TABLE,
            "paper_table_ue": PAPER_TABLE,
            "seed_like_within": "within",
            "paper_like_within": "within",
            "paper_table_inside": self.paper_table_inside(),
            "launch_means": [m.to_json() for m in self.means],
        }

    def table_toml(self, frames_per_launch: int, name: str = "campaign") -> str:
        """The measured σ table (exact solver, у.е.) in the input format of ``avubench fit-table``
        (``table.toml``, :func:`avubench.bench.studies.fit_table.read_table`): ``ue_arcsec``, the
        protocol's counts, one ``[[instrument]]``; the segment-level σ within a launch beside it
        (``within_segment_*``, which fit-table does not read)."""
        ex = self["exact"]
        lines = [
            "# avubench campaign: the measured σ table, exact solver, у.е. (avubench fit-table reads it)",
            f"ue_arcsec = {self.ue_arcsec!r}",
            f"launches = {self.launches}",
            f"frames_per_launch = {frames_per_launch}",
            "",
            "[[instrument]]",
            f"name = {json.dumps(name, ensure_ascii=False)}",
        ]
        for kind in ("within", "between", "within_segment"):
            for ang in ("alpha", "gamma"):
                v = getattr(ex[ang], f"{kind}_ue")
                lines.append(f"{kind}_{ang} = {v!r}" if v == v else f"# {kind}_{ang}: not defined here")
        return "\n".join(lines) + "\n"

    def table(self) -> Table:
        """σ within a launch, σ launch to launch and bias per solver and angle, beside the paper's, у.е."""
        rows: list[tuple[Any, ...]] = []
        ue = self.ue_arcsec
        for name in ("paper", "exact"):
            for ang in ("alpha", "gamma"):
                st = self.solvers[name][ang]
                w, ws, b = (
                    interval_text(st.ci95_arcsec(k), ue) for k in ("within", "within_segment", "between")
                )
                rows.append(
                    (f"{name} {ang}", st.within_ue, w, st.within_segment_ue, ws, st.between_ue, b, st.bias_ue)
                )
        inside = self.paper_table_inside()
        for inst, v in PAPER_TABLE.items():
            for ang, sym in (("alpha", "α"), ("gamma", "γ")):
                said = {k: {True: "inside exact's", False: "outside exact's", None: "—"}[inside[inst][ang][k]]
                        for k in ("within", "between")}  # fmt: skip
                rows.append((f"paper, instrument {inst}: {sym}", v[f"within_{ang}"], said["within"], math.nan,
                             "—", v[f"between_{ang}"], said["between"], math.nan))  # fmt: skip
        note = "95 % intervals by χ² with the σ's degrees of freedom (frames, launches taken as independent)."
        if self.launches < 5:
            note += f" With {self.launches} launches the launch-to-launch σ is weakly determined."
        return Table.of(
            f"{self.launches} launches, {self.frames} frames (1 у.е. = {self.ue_arcsec:g}″)",
            (
                "",
                Column("σ within a launch (frames; paper-like)", "у.е."),
                Column("its 95 % interval", "у.е."),
                Column("σ within a launch (segments)", "у.е."),
                Column("its 95 % interval", "у.е."),
                Column("σ launch to launch", "у.е."),
                Column("its 95 % interval", "у.е."),
                Column("bias", "у.е."),
            ),
            rows,
            note=note,
        )

    def paper_table_inside(self) -> dict[str, dict[str, dict[str, bool | None]]]:
        """Whether each cell of the paper's table lies inside this campaign's 95 % interval of the
        same σ (exact solver): instrument → angle → ``"within"``/``"between"`` → bool (``None``: no
        interval)."""
        out: dict[str, dict[str, dict[str, bool | None]]] = {}
        for inst, v in PAPER_TABLE.items():
            out[inst] = {}
            for ang in ("alpha", "gamma"):
                st = self.solvers["exact"][ang]
                cell: dict[str, bool | None] = {}
                for kind in ("within", "between"):
                    ci = st.ci95_arcsec(kind)
                    ref = v[f"{kind}_{ang}"] * self.ue_arcsec
                    cell[kind] = None if ci is None else bool(ci[0] <= ref <= ci[1])
                out[inst][ang] = cell
        return out


def _segment_spread(rows: list[dict[str, Any]], column: str) -> tuple[float, float]:
    """The RMS over launches of the sample σ of each launch's segment means of ``column`` (NaN
    frames left out), and its degrees of freedom, Σ (segments − 1) over the launches; both NaN
    with fewer than two segments."""
    var, dof = [], 0
    for k in sorted({_launch_key(r) for r in rows}):
        segs: dict[Any, list[float]] = {}
        for r in rows:
            if _launch_key(r) == k and math.isfinite(r[column]):
                segs.setdefault(r.get("segment", 0), []).append(r[column])
        if len(segs) > 1:
            var.append(float(np.var([np.mean(v) for v in segs.values()], ddof=1)))
            dof += len(segs) - 1
    if not var:
        return math.nan, math.nan
    return float(np.sqrt(np.mean(var))), float(dof)


def launch_statistics(rows: list[dict[str, Any]], ue_arcsec: float) -> LaunchStatistics:
    """σ within a launch and from launch to launch, and the bias against truth, per solver.

    Within (paper-like, the one the tables and ``table.toml`` use): the RMS over launches of each
    launch's standard deviation of its frames' estimates. Within at segment level: the RMS over
    launches of the standard deviation of each launch's segment means.
    Launch to launch: the standard deviation of the launches' mean estimates (it includes the
    real launch-to-launch change of the mounting, as the paper's figure does). Bias: the mean over
    launches of (launch mean − launch truth). Arcseconds, and in у.е. of ``ue_arcsec``.
    """
    launches = sorted({_launch_key(r) for r in rows})
    solvers: dict[str, dict[str, AngleStatistics]] = {}
    for name in ("paper", "exact"):
        stats = {}
        for ang in ("alpha", "gamma"):
            per = [
                np.array([r[f"{name}_{ang}_arcsec"] for r in rows if _launch_key(r) == k]) for k in launches
            ]
            err = [
                np.array([r[f"{name}_{ang}_error_arcsec"] for r in rows if _launch_key(r) == k])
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
            spread, spread_dof = _segment_spread(rows, f"{name}_{ang}_arcsec")
            within_dof = float(sum(np.isfinite(p).sum() - 1 for p in per))
            stats[ang] = AngleStatistics(
                within, between, bias, ue_arcsec, spread,
                within_dof=within_dof if math.isfinite(within) else math.nan,
                between_dof=float(np.isfinite(means).sum() - 1) if math.isfinite(between) else math.nan,
                within_segment_dof=spread_dof,
            )  # fmt: skip
        solvers[name] = stats
    alphas, gammas = launch_means(rows, "exact_alpha_arcsec"), launch_means(rows, "exact_gamma_arcsec")
    means = tuple(
        LaunchMean(k[1], float(a), float(g)) for k, a, g in zip(launches, alphas, gammas, strict=True)
    )
    return LaunchStatistics(len(launches), len(rows), ue_arcsec, solvers, means)
