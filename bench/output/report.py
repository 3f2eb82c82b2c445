"""Self-contained HTML reports: tables, and plots embedded as PNG data.

- :func:`campaign_report` (``avubench campaign``): the statistics beside the seed's table, a
  rendered spot, α and γ over the frames of each launch, the distributions of their errors, and
  the error budget with its sensitivities (:mod:`avubench.bench.studies.budget`);
- :func:`replay_report` (``avubench replay``): the verdict, the campaign's table and plots against
  the reference, the launch means, the rows left out, and simulated beside measured;
- :func:`compare_report` (``avubench compare``): the autocollimation method beside the legacy
  stand, errors as a table and side by side as distributions, β included.

Every table is the study's own :class:`~avubench.bench.output.table.Table`, the one the terminal
prints (:func:`html_table`). Everything is inside the one file (no external scripts, styles or
images). Angles in arcsec, or у.е. where the tables say so.
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from avubench.bench.output.files import atomic_path
from avubench.bench.output.table import Table
from avubench.bench.output.text import PLAIN_TEXT_RC

if TYPE_CHECKING:
    from avubench.bench.studies.acceptance import Verdict
    from avubench.bench.studies.budget import BudgetResult
    from avubench.bench.studies.campaign import CampaignResult
    from avubench.bench.studies.compare import CompareResult
    from avubench.bench.studies.replay import ReplayResult
    from avubench.bench.studies.selfcal import SelfcalResult

__all__ = [
    "budget_section",
    "campaign_report",
    "compare_report",
    "html_page",
    "html_table",
    "img_html",
    "launch_figures",
    "pyplot",
    "replay_report",
    "scorecard_report",
    "selfcal_report",
    "verdict_html",
]

_STYLE = (
    "body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
    "td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eee}"
    "td:first-child,th:first-child,td.t{text-align:left}img{max-width:100%}"
)


def _data_uri(png: bytes) -> str:
    """PNG bytes as a data URI, for an image embedded in a self-contained page."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _png(fig: Any) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return _data_uri(buf.getvalue())


def html_table(table: Table, heading: str | None = None, intro: str = "") -> str:
    """``table`` as HTML under an ``h2`` of ``heading`` (default its title), after the HTML
    paragraph ``intro``, with its note below it."""

    def cell(v: Any) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "<td>—</td>"
        if isinstance(v, float):
            return f"<td>{v:.3g}</td>" if 0.0 < abs(v) < 1e-3 else f"<td>{v:.3f}</td>"
        return f"<td class='t'>{html.escape(str(v))}</td>"  # text reads from the left

    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.headers)
    body = "".join("<tr>" + "".join(cell(v) for v in r) + "</tr>" for r in table.rows)
    note = f"<p>{html.escape(table.note)}.</p>" if table.note else ""
    title = html.escape(table.title if heading is None else heading)
    return f"<h2>{title}</h2>{intro}<table><tr>{head}</tr>{body}</table>{note}"


def img_html(title: str, uri: str) -> str:
    """A plot (PNG data URI) under an ``h2`` of ``title``."""
    t = html.escape(title)
    return f"<h2>{t}</h2><img alt='{t}' src='{uri}'>"


def html_page(title: str, parts: list[str], path: str | Path, style: str = "") -> Path:
    """Write one self-contained page of ``parts`` (HTML fragments) atomically to ``path``, with
    ``style`` (CSS) after the house style."""
    text = "\n".join(
        [
            f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
            f"<style>{_STYLE}{style}</style></head><body>",
            *parts,
            "</body></html>",
        ]
    )
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (no display)."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update(PLAIN_TEXT_RC)  # labels from outside input: no mathtext
    import matplotlib.pyplot as plt

    return plt


def budget_section(budget: BudgetResult) -> list[str]:
    """The error budget as HTML fragments: its table, a bar plot, and the sensitivities."""
    plt = pyplot()
    pr = budget.protocol
    run = [e for e in budget.sources if e.run]
    intro = (
        f"<p>Monte Carlo: each source alone, then all together; {pr.runs} runs of "
        f"{pr.frames_per_run} frames ({pr.launches} launches × {pr.segments} segments × "
        f"{pr.frames_per_segment} frames), "
        f"every frame rendered and measured ({html.escape(pr.centroid_method)} centroid). "
        "A source's contribution is the RMS of its error minus the floor's on the same frames (same seeds); "
        "the floor and all-together rows give their RMS error. Linear σ: the sensitivities below times the "
        "source's σ. Arcseconds.</p>"
    )
    parts = [html_table(budget.table(), "Error budget", intro)]
    fig, ax = plt.subplots(figsize=(9, 0.35 * len(run) + 1.2))
    y = np.arange(len(run))
    for k, (ang, sym) in enumerate((("alpha", "α"), ("gamma", "γ"))):
        ax.barh(y + (k - 0.5) * 0.38, [e.headline["exact"][ang] for e in run], height=0.38, label=sym)
    ax.set_yticks(y, [e.label for e in run], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("arcsec (exact solver): contribution; RMS for the floor and all together")
    ax.legend(fontsize=8)
    parts.append(img_html("error budget, exact solver", _png(fig)))
    parts.append(html_table(budget.sensitivities.table()))
    return parts


def launch_figures(
    rows: Sequence[dict[str, Any]], reference: str = "true", label: str = "truth"
) -> list[tuple[str, str]]:
    """The campaign's plots of ``rows`` as (title, PNG data URI) pairs: α and γ frame by frame in
    each launch beside the ``{reference}_{angle}_arcsec`` column (dashed, ``label``), and the
    distributions of ``{solver}_{angle}_error_arcsec`` (the estimate minus it). Arcsec."""
    plt = pyplot()
    launches = sorted({r["launch"] for r in rows})
    figs = []
    for ang, sym in (("alpha", "α"), ("gamma", "γ")):
        fig, ax = plt.subplots(figsize=(9, 3.2))
        for k in launches:
            mine = [r for r in rows if r["launch"] == k]
            t = np.arange(len(mine))
            ax.plot(
                t, [r[f"exact_{ang}_arcsec"] for r in mine], ".-", ms=3, lw=0.7, label=f"launch {k}, exact"
            )
            ax.plot(t, [r[f"{reference}_{ang}_arcsec"] for r in mine], "k--", lw=0.7)
        ax.set_xlabel("frame of the launch (segments in order)")
        ax.set_ylabel(f"{sym}, arcsec")
        ax.set_title(f"{sym} solved frame by frame (dashed: {label})")
        ax.legend(fontsize=7, ncol=4)
        figs.append((f"{sym} over the launches", _png(fig)))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    for ax, (ang, sym) in zip(axes, (("alpha", "α"), ("gamma", "γ")), strict=True):
        for name in ("paper", "exact"):
            e = np.array([r[f"{name}_{ang}_error_arcsec"] for r in rows], dtype=float)
            ax.hist(e[np.isfinite(e)], bins=30, alpha=0.6, label=name)
        ax.set_xlabel(f"{sym} − {label}, arcsec")
        ax.legend(fontsize=8)
    figs.append((f"distributions of the estimate minus the {label}, per frame", _png(fig)))
    return figs


def campaign_report(
    path: str | Path, result: CampaignResult, spots: Sequence[tuple[str, bytes]] = ()
) -> Path:
    """Write the report of a campaign (:func:`avubench.bench.studies.campaign.run_campaign`) to
    ``path``, with spot previews ((title, PNG bytes) pairs)."""
    stats, rows, budget = result.statistics, result.rows, result.budget
    ue = stats.ue_arcsec
    parts = [
        f"<h1>avubench campaign</h1><p>{stats.launches} launches, {stats.frames} frames; "
        f"1 у.е. = {ue:g}″; machine: {html.escape(result.machine)}</p>",
        html_table(stats.table(), "Stability, у.е."),
    ]
    if spots:
        parts.append("<h2>The spot</h2>")
    for title, png in spots:
        uri = _data_uri(png)
        t = html.escape(title)
        parts.append(f"<figure style='display:inline-block'><img alt='{t}' src='{uri}' width='320'>"
                     f"<figcaption>{t}</figcaption></figure>")  # fmt: skip
    for title, uri in launch_figures(rows):
        parts.append(img_html(title, uri))
    if budget is not None:
        parts += budget_section(budget)
    return html_page("avubench campaign", parts, path)


def scorecard_report(
    path: str | Path, table: Table, plots: Sequence[Path], dataset: str, suite: dict[str, Any] | None
) -> Path:
    """Write a scorecard's page (:mod:`avubench.bench.studies.score`) to ``path``: the methods side by
    side (``table``) and its PNG ``plots``, embedded."""
    what = "no suite"
    if suite:
        what = f"benchmark suite {suite['name']} v{suite['version']}, seed {suite['seed']}"
    parts = [
        "<h1>avubench scorecard</h1>",
        f"<p>{html.escape(dataset)}: {html.escape(what)}. Errors are centroid minus the analytic spot of "
        "each frame's truth; α, γ: each frame's centroid through the exact solver at its readings; CRB: "
        "the Cramér–Rao bound of the same frames (Gaussian-equivalent, docs/PIPELINE.md).</p>",
        html_table(table, "Methods side by side"),
    ]
    for p in plots:
        uri = _data_uri(Path(p).read_bytes())
        parts.append(img_html(Path(p).stem.replace("score_", "").replace("_", " "), uri))
    return html_page("avubench scorecard", parts, path)


def verdict_html(verdict: Verdict) -> str:
    """The verdict as an HTML block: PASS or FAIL, its reasons and notes."""
    colour = "#1a7f37" if verdict.passed else "#c62828"
    items = "".join(f"<li>{html.escape(r)}</li>" for r in verdict.reasons)
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in verdict.notes)
    return (
        f"<div class='verdict' style='border:3px solid {colour};padding:.5em 1em;margin:1em 0'>"
        f"<h2 style='color:{colour};margin:.2em 0'>Verdict: {verdict.verdict.upper()}</h2>"
        + (f"<ul>{items}</ul>" if items else "<p>every check of [acceptance] holds.</p>")
        + (f"<p>Not judged:</p><ul>{notes}</ul>" if notes else "")
        + "</div>"
    )


def replay_figures(result: ReplayResult) -> list[tuple[str, str]]:
    """The replay's plots: the campaign's (against the reference), and with ``--simulate`` the
    within-launch residuals (frame minus its launch's mean, exact solver) measured beside simulated."""
    from avubench.bench.studies.replay import residual_rows

    figs = launch_figures(result.rows, "reference", "reference")
    if result.simulated is None:
        return figs
    plt = pyplot()
    measured, simulated = residual_rows(list(result.rows)), residual_rows(
        [r | {"line": i, "frame": "", "expected_x_px": 0.0, "expected_y_px": 0.0}
         for i, r in enumerate(result.simulated.rows)]
    )  # fmt: skip
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    for ax, (ang, sym) in zip(axes, (("alpha", "α"), ("gamma", "γ")), strict=True):
        col = f"exact_{ang}_residual_arcsec"
        for name, rs in (("measured", measured), ("simulated", simulated)):
            v = np.array([r[col] for r in rs], dtype=float)
            ax.hist(v[np.isfinite(v)], bins=30, alpha=0.6, density=True, label=f"{name} ({len(rs)} frames)")
        ax.set_xlabel(f"{sym} − its launch's mean, arcsec (exact)")
        ax.legend(fontsize=8)
    figs.append(("simulated beside measured: frames about their launch's mean", _png(fig)))
    return figs


def replay_report(path: str | Path, result: ReplayResult) -> list[tuple[str, str]]:
    """Write the replay's report (:func:`avubench.bench.studies.replay.run_replay`) to ``path``:
    the verdict, the campaign's table and plots, the launch means, the rows left out, and with a
    simulation its statistics beside; returns the plots (title, data URI) for the protocol."""
    stats = result.statistics
    figs = replay_figures(result)
    parts = [
        f"<h1>avubench replay</h1><p>{stats.launches} launches, {stats.frames} good rows, "
        f"{len(result.bad_rows)} left out; bias: against the reference of [acceptance]; "
        f"1 у.е. = {stats.ue_arcsec:g}″; machine: {html.escape(result.machine)}</p>",
        verdict_html(result.verdict),
        html_table(stats.table(), "Stability, у.е."),
        html_table(result.means_table()),
    ]
    if result.simulated is not None:
        t = result.simulated.statistics.table()
        parts.append(html_table(t, "Simulated campaign, same protocol and bench, у.е."))
    if result.bad_rows:
        parts.append(html_table(result.bad_rows_table()))
    parts += [img_html(title, uri) for title, uri in figs]
    html_page("avubench replay", parts, path)
    return figs


def compare_report(path: str | Path, result: CompareResult) -> Path:
    """Write the method comparison (:func:`avubench.bench.studies.compare.run_compare`) to ``path``:
    its table, and the errors of the autocollimation frames and launches and of the stand's draws
    side by side. Errors against truth, у.е."""
    from avubench.bench.studies.launch import launch_means

    plt = pyplot()
    ue = result.ue_arcsec
    auto_rows, stand_rows = result.rows, result.stand.rows
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
    for ax, (ang, sym) in zip(axes, (("alpha", "α"), ("gamma", "γ"), ("beta", "β")), strict=True):
        data, labels, colours = [], [], []
        if ang != "beta":
            frames = np.array([r[f"exact_{ang}_error_arcsec"] for r in auto_rows], dtype=float) / ue
            data += [
                frames[np.isfinite(frames)],
                launch_means(list(auto_rows), f"exact_{ang}_error_arcsec") / ue,
            ]
            labels += ["autocoll.\nframes", "autocoll.\nlaunches"]
            colours += ["C0", "C0"]
        else:
            ax.text(0.27, 0.5, "autocollimation:\nnot observable", transform=ax.transAxes, ha="center",
                    va="center", fontsize=8, color="C0")  # fmt: skip
        data.append(np.array([r[f"{ang}_error_arcsec"] for r in stand_rows], dtype=float) / ue)
        labels.append("legacy\nstand")
        colours.append("C1")
        pos = np.arange(len(data)) + (1 if ang == "beta" else 0)
        parts_ = ax.violinplot(data, positions=pos, showmedians=True, widths=0.8)
        for body, c in zip(parts_["bodies"], colours, strict=True):
            body.set_facecolor(c)
            body.set_alpha(0.6)
        for key in ("cmedians", "cmins", "cmaxes", "cbars"):
            parts_[key].set_color("k")
            parts_[key].set_linewidth(0.8)
        for k, (d, c) in enumerate(zip(data, colours, strict=True)):
            ax.plot(pos[k] + np.random.default_rng(k).uniform(-0.12, 0.12, len(d)), d, ".", ms=3, color=c)
        ax.set_xticks(pos, labels, fontsize=8)
        ax.set_xlim(-0.6, 2.6)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_title(f"{sym} error (own scale)")
    axes[0].set_ylabel(f"error against truth, у.е. (1 у.е. = {ue:g}″)")
    parts = [
        "<h1>avubench: autocollimation against the legacy stand</h1>",
        f"<p>The same ПО, camera and sensor. Autocollimation: {result.launches} launches of the seed's "
        f"protocol; the legacy stand: {result.stand.draws} draws of its simulators' alignment. "
        f"1 у.е. = {ue:g}″; machine: {html.escape(result.machine)}</p>",
        html_table(result.table(), "Errors against truth, у.е."),
        img_html("error distributions side by side", _png(fig)),
    ]
    return html_page("avubench compare", parts, path)


def _ellipse(ax: Any, mean: np.ndarray, cov: np.ndarray, k: float, **kw: Any) -> None:
    """The ``k``-σ ellipse of 2 × 2 covariance ``cov`` about ``mean`` on ``ax``."""
    lam, V = np.linalg.eigh(cov)
    t = np.linspace(0.0, 2.0 * math.pi, 100)
    pts = V @ (k * np.sqrt(np.clip(lam, 0.0, None))[:, None] * np.vstack([np.cos(t), np.sin(t)]))
    ax.plot(mean[0] + pts[0], mean[1] + pts[1], **kw)


def selfcal_report(path: str | Path, result: SelfcalResult) -> Path:
    """Write the self-calibration report (:func:`avubench.bench.studies.selfcal.run_selfcal`) to ``path``:
    the estimates beside the truth, the expected σ of the plan, the attitudes' spots on the CCD with
    their lit share, the frames' normalised residuals, and the covariance ellipses of the estimates."""
    from avubench.optics.selfcal import PARAMETERS

    plt = pyplot()
    plan, fit, rows = result.plan, result.fit, result.rows
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    ax = axes[0]
    xs = np.array([a.spot_px[0] for a in plan.attitudes])
    ys = np.array([a.spot_px[1] for a in plan.attitudes])
    sc = ax.scatter(xs, ys, c=[a.lit_fraction for a in plan.attitudes], cmap="viridis", vmin=0, vmax=1, s=60)
    fig.colorbar(sc, ax=ax, label="share of the beam returned")
    mx = np.array([r["x_px"] for r in rows], dtype=float)
    my = np.array([r["y_px"] for r in rows], dtype=float)
    ax.plot(mx, my, "k.", ms=2, label="measured spots")
    ax.set_xlabel("x_px (column)")
    ax.set_ylabel("y_px (row)")
    ax.invert_yaxis()
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    ax.set_title("attitudes: expected spots on the CCD")
    ax = axes[1]
    zx = np.array([r["normalised_x"] for r in rows], dtype=float)
    zy = np.array([r["normalised_y"] for r in rows], dtype=float)
    ax.plot(zx, ".", ms=3, label="whitened residual 1")
    ax.plot(zy, ".", ms=3, label="whitened residual 2")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("frame")
    ax.set_ylabel("residual / σ")
    ax.legend(fontsize=8)
    ax.set_title(f"residuals (χ²/dof = {fit.chi2_reduced:.3f})")
    parts = [
        "<h1>avubench: self-calibration</h1>",
        f"<p>{len(plan.attitudes)} attitudes × {plan.frames_per_attitude} frames, each rendered, read by "
        f"the detector and measured by the pipeline; {result.failed_frames} frames failed. "
        f"{html.escape(result.sensitivities)}. Machine: {html.escape(result.machine)}</p>",
        html_table(result.table(), "Estimates against truth"),
        html_table(plan.table(), "The plan's expected σ (before rendering)"),
        img_html("attitudes and residuals", _png(fig)),
    ]
    names = fit.names
    pairs = [(i, j) for i in range(len(names)) for j in range(i + 1, len(names))][:3]
    sigma = fit.sigma
    pairs = [(i, j) for i, j in pairs if sigma[names[i]] is not None and sigma[names[j]] is not None]
    if pairs:
        fig, axes = plt.subplots(1, len(pairs), figsize=(3.6 * len(pairs), 3.4), squeeze=False)
        for ax, (i, j) in zip(axes[0], pairs, strict=True):
            idx = [i, j]
            m = fit.values[idx]
            cov = fit.covariance[np.ix_(idx, idx)]
            for k, ls in ((1.0, "-"), (2.0, "--"), (3.0, ":")):
                _ellipse(ax, m, cov, k, color="C0", ls=ls, lw=1)
            ax.plot(*m, "C0o", ms=4, label="estimate")
            ax.plot(result.truth[names[i]], result.truth[names[j]], "rx", ms=8, label="truth")
            ax.set_xlabel(PARAMETERS[names[i]].key)
            ax.set_ylabel(PARAMETERS[names[j]].key)
            ax.legend(fontsize=7)
        parts.append(img_html("covariance ellipses (1, 2, 3 σ) about the estimates", _png(fig)))
    return html_page("avubench selfcal", parts, path)
