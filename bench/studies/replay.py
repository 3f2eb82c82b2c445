"""The stand replay: a launch folder's frames (or reported spots) through the campaign's pipeline.

:func:`run_replay` reads a launch folder (:mod:`bench.studies.launch_folder`), measures every
row as a campaign measures its frames (the spot looked for where the stand expects it from
what it knows, :func:`avubench.pipeline.measure.known_spot` at the row's readings; α, γ by both
solvers at the readings and the passport), leaves out the rows it cannot use with the reason,
and computes the campaign's statistics (:func:`bench.studies.launch.launch_statistics`) with
"error" meaning *against the reference* of ``[acceptance]`` (there is no truth), then the
verdict (:mod:`bench.studies.acceptance`). It writes nothing; :meth:`ReplayResult.save` writes
into a folder:

- ``replay.json`` (the campaign's schema, ``launch_means`` included, plus the verdict, the
  bad rows, the flagged launches and the inputs' SHA-256);
- ``frames.csv`` (every good row, the input's own columns kept), ``residuals.csv`` (each frame's
  α, γ minus its launch's mean, per solver), ``bad_rows.csv``;
- ``report.html`` (the campaign's report and the verdict) and ``protocol.html`` (a printable
  calibration certificate, :meth:`ReplayResult.protocol_html`; ``protocol.pdf`` too where headless
  Chromium is installed);
- with ``simulate``: ``simulated/``, a campaign of the same protocol on the same bench, whose
  distributions the report shows beside the measured ones.

Angles in arcsec; readings in deg in the files.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import hashlib
import html
import math
from collections import Counter
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from avubench import __version__
from avubench.bench.config import BenchConfig
from avubench.bench.output.progress import Progress, counter
from avubench.bench.output.result import Result
from avubench.bench.output.table import Column, Table
from avubench.bench.output.text import sentence
from avubench.bench.studies.acceptance import Verdict, judge
from avubench.bench.studies.campaign import CampaignResult
from avubench.bench.studies.launch import LaunchStatistics, launch_statistics
from avubench.bench.studies.launch_folder import (
    LAUNCH_CSV,
    MAX_ROWS,
    BadRow,
    LaunchRow,
    read_launch_rows,
)
from avubench.bench.studies.uncertainty import (
    MountingResult,
    mounting_results,
    uncertainty_json,
    uncertainty_tables,
)
from avubench.optics.geometry import GimbalAngles
from avubench.optics.units import to_arcsec
from avubench.pipeline.images import ImageError, RawLayout, load_image
from avubench.pipeline.plugins import Plugin

__all__ = ["REPLAY_FILES", "ReplayResult", "measure_row", "residual_rows", "run_replay", "sha256_of"]

#: Our columns in a replay's rows; an input column of the same name is kept as ``input_NAME``.
SOLVERS = ("paper", "exact")
#: Rows left out that a report lists one by one; beyond it, a summary by reason (all in bad_rows.csv).
PAGE_ROWS = 50
#: The bench keys the protocol states as what the stand knows of the instrument.
INSTRUMENT_KEYS = (
    "mounting.nominal_A_deg",
    "mounting.nominal_h_deg",
    "mounting.nominal_beta_deg",
    "mirror.ke_A_arcsec",
    "mirror.ke_h_arcsec",
    "gimbal.rho_psi_arcsec",
    "gimbal.rho_theta_arcsec",
    "camera.focal_length_mm",
    "camera.pixel_pitch_um",
    "camera.width_px",
    "camera.height_px",
)
#: A key's unit as the protocol writes it.
_UNIT_WORDS = {"um": "µm", "1": ""}


def _now() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


#: The files of a replay's folder by role (``replay.json``'s ``files``; ``protocol_pdf`` is added
#: where Chromium printed it).
REPLAY_FILES = {
    "json": "replay.json",
    "frames": "frames.csv",
    "residuals": "residuals.csv",
    "bad_rows": "bad_rows.csv",
    "report": "report.html",
    "protocol": "protocol.html",
}


def sha256_of(path: str | Path) -> str:
    """The SHA-256 of a file's bytes, hex (:func:`avubench.bench.output.files.sha256_file`)."""
    from avubench.bench.output.files import sha256_file

    return sha256_file(path)


@dataclass(frozen=True)
class ReplayResult(Result):
    """A replay: the statistics, the good rows, the bad ones, the verdict, the inputs, the machine;
    with ``simulate``, the campaign of the same protocol (``simulated``); ``outputs``: its files by
    role (:data:`REPLAY_FILES`)."""

    statistics: LaunchStatistics
    rows: tuple[dict[str, Any], ...]
    bad_rows: tuple[BadRow, ...]
    good_rows: dict[Any, int]
    verdict: Verdict
    bench: BenchConfig
    inputs: dict[str, str]
    machine: str
    simulated: CampaignResult | None = None
    outputs: dict[str, str] = field(default_factory=lambda: dict(REPLAY_FILES))
    #: Where the acceptance criteria came from: ``{"path", "sha256", "overrides"}``
    #: (:func:`avubench.bench.studies.launch_folder.replay_bench`); empty: the bench's own.
    acceptance_source: dict[str, Any] = field(default_factory=dict)
    #: When the replay ran (ISO 8601, UTC): the test date where ``acceptance.test_date`` is empty.
    replayed_at: str = field(default_factory=_now)
    #: α̂, γ̂ with their GUM uncertainty by solver, Type B from the user's bench
    #: (:mod:`avubench.bench.studies.uncertainty`).
    results: dict[str, MountingResult] = field(default_factory=dict)
    #: The centroid method's name (a built-in's, or a plugin's).
    method: str = "mle"
    #: The first good frame's spot for the reports ((title, PNG bytes) pairs; none where the head
    #: reported spots), :meth:`spot_preview`.
    previews: tuple[tuple[str, bytes], ...] = ()

    @property
    def flagged_launches(self) -> list[dict[str, Any]]:
        """The launches with fewer good rows than ``acceptance.min_good_frames``."""
        need = self.bench.acceptance.min_good_frames
        return [{"launch": k, "good_rows": n} for k, n in self.good_rows.items() if n < need]

    def to_json(self) -> dict[str, Any]:
        """``replay.json``: the campaign's keys, then the verdict, rows, inputs and instrument."""
        acc = self.bench.acceptance
        out = {**self.statistics.to_json(), **uncertainty_json(self.results), "machine": self.machine}
        out |= self.verdict.to_json()
        out |= {
            "rows_read": len(self.rows) + len(self.bad_rows),
            "excluded_rows": len(self.bad_rows),
            "bad_rows": [b.to_json() for b in self.bad_rows],
            "good_rows": [{"launch": k, "good_rows": n} for k, n in self.good_rows.items()],
            "flagged_launches": self.flagged_launches,
            "acceptance": vars(acc).copy(),
            "acceptance_source": self.acceptance_source or {"path": self.bench.origin, "sha256": None},
            "replayed_at": self.replayed_at,
            "instrument": self.instrument(),
            "software": {"name": "avubench", "version": __version__},
            "centroid_method": self.method,
            "inputs_sha256": self.inputs,
            "files": self.outputs,
        }
        if self.simulated is not None:
            out["simulated"] = self.simulated.statistics.to_json()
        return out

    def tables(self) -> list[Table]:
        """The statistics, the launch means, the rows left out (if any) and the simulated campaign's."""
        out = [self.statistics.table(), *uncertainty_tables(self.results), self.means_table()]
        if self.bad_rows:
            out.append(self.bad_rows_table())
        if self.simulated is not None:
            out.append(self.simulated.statistics.table().with_title("simulated campaign, same protocol"))
        return out

    def files(self) -> dict[str, Any]:
        """The folder's files (module docstring) but ``protocol.pdf``, which :meth:`finish` prints."""
        from avubench.bench.output.files import json_text
        from avubench.bench.output.tables_io import csv_text

        names = self.outputs
        figures = self.figures()
        out: dict[str, Any] = {
            names["frames"]: csv_text(list(self.rows)),
            names["residuals"]: csv_text(residual_rows(list(self.rows))),
            names["bad_rows"]: csv_text(
                [b.to_json() for b in self.bad_rows], ("line", "launch", "reason", "detail")
            ),
            names["report"]: self.report_html(figures),
            names["protocol"]: self.protocol_html(figures),
            names["json"]: json_text(self.to_json()) + "\n",
        }
        if self.simulated is not None:
            out["simulated"] = self.simulated.files()
        return out

    def finish(self, stage: Path) -> dict[str, Any]:
        """``protocol.pdf``, where headless Chromium prints the protocol page in ``stage``; then
        ``replay.json`` anew, naming it."""
        import dataclasses

        from avubench.bench.output.files import json_text
        from avubench.bench.output.protocol import print_pdf

        page = stage / self.outputs["protocol"]
        if not print_pdf(page, page.with_suffix(".pdf")):
            return {}
        printed = dataclasses.replace(
            self, outputs={**self.outputs, "protocol_pdf": page.with_suffix(".pdf").name}
        )
        return {self.outputs["json"]: json_text(printed.to_json()) + "\n"}

    def figures(self) -> list[tuple[str, str]]:
        """The replay's plots (title, PNG data URI): the campaign's (against the reference), and with a
        simulation the within-launch residuals (frame minus its launch's mean, exact solver) measured
        beside simulated (:func:`avubench.bench.studies.launch_plots.side_by_side_hist`)."""
        from avubench.bench.output.report import figure_uri, pyplot
        from avubench.bench.studies.launch_plots import launch_figures, side_by_side_hist

        figs = launch_figures(self.rows, "reference", "reference")
        if self.simulated is None:
            return figs
        plt = pyplot()
        measured, simulated = residual_rows(list(self.rows)), residual_rows(
            [r | {"line": i, "frame": "", "expected_x_px": 0.0, "expected_y_px": 0.0}
             for i, r in enumerate(self.simulated.rows)]
        )  # fmt: skip
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
        for ax, (ang, sym) in zip(axes, (("alpha", "α"), ("gamma", "γ")), strict=True):
            col = f"exact_{ang}_residual_arcsec"
            series = {"measured": [r[col] for r in measured], "simulated": [r[col] for r in simulated]}
            side_by_side_hist(ax, series, density=True)
            ax.set_xlabel(f"{sym} − its launch's mean, arcsec (exact)")
            ax.set_ylabel("density, per arcsec")
        figs.append(("simulated beside measured: frames about their launch's mean", figure_uri(fig)))
        return figs

    def report_html(self, figures: list[tuple[str, str]] | None = None) -> str:
        """The replay's report: the verdict, the campaign's table and plots (``figures``, default
        :meth:`figures`), the launch means, the rows left out, the first good frame's spot, and a
        simulation's statistics beside."""
        from avubench.bench.output.report import html_table, img_html, page_html, previews_html

        stats = self.statistics
        figs = self.figures() if figures is None else figures
        parts = [
            f"<h1>avubench replay</h1><p>{stats.launches} launches, {stats.frames} good rows, "
            f"{len(self.bad_rows)} left out; bias: {html.escape(self.bias_words())}; "
            f"1 у.е. = {stats.ue_arcsec:g}″; machine: {html.escape(self.machine)}</p>",
            self.verdict.html(),
            *(html_table(t) for t in uncertainty_tables(self.results)),
            html_table(stats.table(), "Stability, у.е."),
            html_table(self.means_table()),
        ]
        if self.simulated is not None:
            t = self.simulated.statistics.table()
            parts.append(html_table(t, "Simulated campaign, same protocol and bench, у.е."))
        if self.bad_rows:
            parts.append(html_table(self.bad_rows_table()))
        parts.append(previews_html("The spot", self.previews))
        parts += [img_html(title, uri) for title, uri in figs]
        return page_html("avubench replay", parts)

    def protocol_html(self, figures: list[tuple[str, str]] | None = None) -> str:
        """The printable calibration protocol, a certificate (:mod:`avubench.bench.output.protocol`):
        the result α̂, γ̂ ± U (k, coverage), the verdict and its decision rule, the paperwork (serial
        number, date, operator, software and its version, centroid method, solver, bench file), the
        uncertainty budget, the criteria, the instrument's parameters by meaning and unit, the inputs'
        SHA-256, the statistics (bias said in words), the launch means, the rows left out, the spot,
        the plots (``figures``, default :meth:`figures`), and the operator's and reviewer's
        signatures; the serial number and the page numbers on every printed page."""
        from avubench.bench.output.protocol import printable_html
        from avubench.bench.output.report import html_table, img_html, previews_html

        acc = self.bench.acceptance
        serial = acc.serial_number or "(no serial number given)"
        head = f"Calibration protocol: ПО АВУ {serial}"
        parts = [
            f"<h1>{html.escape(head)}</h1>",
            "<p>Autocollimation calibration of the mounting α, γ of the star-sighting head on its "
            "gyro-stabilised platform, from the stand's frames (avubench replay).</p>",
        ]
        if "exact" in self.results:
            said = html.escape(sentence(self.results["exact"].statement()))
            parts.append(f"<p class='result'><b>Result:</b> {said}</p>")
        parts += [
            self.verdict.html(),
            html_table(self.paperwork_table(), "Test"),
            *(html_table(t) for t in uncertainty_tables(self.results)),
            html_table(self.acceptance_table(), "Acceptance criteria (exact solver)"),
            html_table(self.instrument_table(), "Instrument (what the stand knows)"),
            f"<div class='hashes'>{html_table(self.inputs_table(), 'Inputs')}</div>",
            html_table(
                self.statistics.table(),
                "Stability, у.е.",
                f"<p>Bias: {html.escape(sentence(self.bias_words()))}</p>",
            ),
            html_table(self.means_table(), "Launch means against the tolerances"),
        ]
        if self.bad_rows:
            parts.append(html_table(self.bad_rows_table()))
        parts.append(previews_html("The spot", self.previews))
        parts += [img_html(title, uri) for title, uri in (self.figures() if figures is None else figures)]
        parts.append(self.signatures_html())
        running = f"{head} · {self.test_date()}"
        return printable_html(f"protocol {serial}", parts, running, f"avubench {__version__}")

    def test_date(self) -> str:
        """The test's date: ``acceptance.test_date``, or the replay's time (UTC) where none is given."""
        acc = self.bench.acceptance
        return acc.test_date or datetime.fromisoformat(self.replayed_at).strftime("%Y-%m-%d %H:%M UTC")

    def bias_words(self) -> str:
        """What "bias" means in a replay's tables, in words."""
        acc = self.bench.acceptance
        return (
            "the mean over the frames of α (γ), minus the reference of [acceptance] "
            f"(α {acc.reference_alpha_arcsec:g}″, γ {acc.reference_gamma_arcsec:g}″): the offset from the "
            "reference, not an error against a truth, which a stand does not know"
        )

    def paperwork_table(self) -> Table:
        """The test's paperwork: serial number, date, operator, software and version, centroid method,
        solver, bench file, machine."""
        acc = self.bench.acceptance
        date = self.test_date() + ("" if acc.test_date else " (the replay's time: no acceptance.test_date)")
        rows = [
            ("instrument (ПО АВУ), serial number", acc.serial_number or "not given"),
            ("test date", date),
            ("operator", acc.operator or "not given"),
            ("software", f"avubench {__version__}"),
            ("centroid method", self.method),
            ("solver", "exact (the result and the verdict); the paper's solver beside it"),
            ("bench file (its SHA-256 under Inputs)", self.bench.origin),
            ("machine", self.machine),
        ]
        return Table.of("test", ("", "value"), rows)

    def signatures_html(self) -> str:
        """The signature block: the operator's and the reviewer's name, role, signature and date."""
        name = html.escape(self.bench.acceptance.operator or "")
        rows = (("operator", "ran the test", name), ("reviewer", "checked this protocol", ""))
        cells = ("<td class='t'>{}</td>" * 3 + "<td></td><td></td>").format
        body = "".join(f"<tr>{cells(who, role, n)}</tr>" for who, role, n in rows)
        head = "".join(f"<th>{h}</th>" for h in ("", "role", "name", "signature", "date"))
        return (
            "<div class='signatures'><h2>Signatures</h2>"
            f"<table style='width:100%'><tr>{head}</tr>{body}</table></div>"
        )

    def instrument(self) -> dict[str, Any]:
        """What the stand knows of the instrument: serial, nominal mounting, passport, bores, camera
        (:data:`INSTRUMENT_KEYS`, each under its key's name)."""
        b, acc = self.bench, self.bench.acceptance
        return {
            "serial_number": acc.serial_number,
            "operator": acc.operator,
            "test_date": acc.test_date or self.replayed_at,
            "test_date_is_replay_time": not acc.test_date,
            "bench": b.origin,
            **{key.partition(".")[2]: b.value(key) for key in INSTRUMENT_KEYS},
        }

    def means_table(self, page: int | None = None) -> Table:
        """Each launch's good rows and mean α, γ (exact solver) against the reference, arcsec; with
        ``page``, the first ``page`` launches only (the terminal's), the rest counted in the note."""
        acc = self.bench.acceptance
        rows = [
            (
                str(m.launch),
                self.good_rows.get(m.launch, 0),
                m.alpha_arcsec,
                m.gamma_arcsec,
                m.alpha_arcsec - acc.reference_alpha_arcsec,
                m.gamma_arcsec - acc.reference_gamma_arcsec,
            )
            for m in self.statistics.means[:page]
        ]
        cols = (
            Column("launch"),
            Column("good rows"),
            Column("mean α", "arcsec"),
            Column("mean γ", "arcsec"),
            Column("α − reference", "arcsec"),
            Column("γ − reference", "arcsec"),
        )
        note = (
            f"exact solver; reference α {acc.reference_alpha_arcsec:g}″, γ {acc.reference_gamma_arcsec:g}″,"
            f" tolerance ±{acc.alpha_tolerance_arcsec:g}″, ±{acc.gamma_tolerance_arcsec:g}″"
        )
        if len(rows) < len(self.statistics.means):
            note += f"; the first {len(rows)} of {len(self.statistics.means)} launches (all in replay.json)"
        return Table("launch means", cols, tuple(rows), note)

    def bad_rows_table(self, page: int = PAGE_ROWS) -> Table:
        """The rows left out: line of launch.csv, launch, reason, detail; beyond ``page`` rows,
        the first ``page`` and a note with the count of each reason (all of them in bad_rows.csv)."""
        rows = tuple((b.line, b.launch, b.reason, b.detail) for b in self.bad_rows[:page])
        note = ""
        if len(self.bad_rows) > page:
            counts = Counter(b.reason for b in self.bad_rows).most_common()
            note = (
                f"the first {page} of {len(self.bad_rows)}; by reason: "
                + ", ".join(f"{w} {n}" for w, n in counts)
                + "; every one in bad_rows.csv"
            )
        title = f"rows left out ({len(self.bad_rows)})"
        return Table.of(title, ("line", "launch", "reason", "detail"), rows, note)

    def bad_rows_summary(self) -> Table:
        """The rows left out by reason: how many, and the first line of each (for the terminal)."""
        first: dict[str, int] = {}
        for b in self.bad_rows:
            first.setdefault(b.reason, b.line)
        counts = Counter(b.reason for b in self.bad_rows)
        rows = [(w, n, first[w]) for w, n in counts.most_common()]
        return Table.of(f"rows left out ({len(self.bad_rows)}; in bad_rows.csv)",
                        ("reason", "rows", "first line"), rows)  # fmt: skip

    def instrument_table(self) -> Table:
        """:data:`INSTRUMENT_KEYS` by their meaning, value and unit (the schema's), and the angle of one
        pixel (the pixel pitch over the focal length)."""
        specs = {f"{sec}.{k}": spec for sec, keys in self.bench.specs().items() for k, spec in keys.items()}
        rows: list[tuple[Any, ...]] = []
        for key in INSTRUMENT_KEYS:
            spec = specs[key]
            rows.append((spec.doc, f"{self.bench.value(key):g}", _UNIT_WORDS.get(spec.unit, spec.unit)))
        pixel = to_arcsec(self.bench.instrument().camera.pixel_angle_rad)
        rows.append(("angle of one pixel (pixel pitch / focal length)", f"{pixel:.4g}", "arcsec"))
        return Table.of("instrument", ("quantity", "value", "unit"), rows)

    def acceptance_table(self) -> Table:
        """The ``[acceptance]`` criteria the verdict was reached by (arcsec, rows)."""
        a = self.bench.acceptance
        rows = [
            ("launch mean α within", f"{a.reference_alpha_arcsec:g} ± {a.alpha_tolerance_arcsec:g}″"),
            ("launch mean γ within", f"{a.reference_gamma_arcsec:g} ± {a.gamma_tolerance_arcsec:g}″"),
            ("σ within a launch, α and γ, at most", f"{a.within_sigma_limit_arcsec:g}″"),
            ("σ launch to launch, α and γ, at most", f"{a.between_sigma_limit_arcsec:g}″"),
            ("good rows per launch, at least", str(a.min_good_frames)),
        ]
        return Table.of("acceptance criteria (exact solver)", ("criterion", "limit"), rows)

    def inputs_table(self) -> Table:
        """The inputs and their SHA-256, the acceptance criteria's file among them."""
        rows = list(self.inputs.items())
        if self.acceptance_source:
            src = self.acceptance_source
            sets = f" and --set {' '.join(src['overrides'])}" if src.get("overrides") else ""
            rows.append((f"acceptance criteria: {src['path']}{sets}", src["sha256"]))
        return Table.of("inputs, SHA-256", ("input", "SHA-256"), rows)

    def spot_preview(self, row: dict[str, Any], image: np.ndarray) -> tuple[tuple[str, bytes], ...]:
        """Row ``row``'s frame, ``image`` (``img[row, col]``, the very pixels measured), about its
        analytic spot (where the readings put it), the measured centroid marked
        (:func:`avubench.bench.output.preview.spot_crop_png`)."""
        from avubench.bench.output.preview import spot_crop_png

        img = np.asarray(image, dtype=np.float64)
        spots = {"main": (row["expected_x_px"], row["expected_y_px"]), "measured": (row["x_px"], row["y_px"])}
        title = f"DN frame, line {row['line']} of launch.csv"
        pixel = to_arcsec(self.bench.instrument().camera.pixel_angle_rad)
        png = spot_crop_png(img - float(np.median(img)), spots, pixel, title)
        return ((f"{title}: {row['frame']} (the median taken off as the bias)", png),)


def _wrap_arcsec(rad: float) -> float:
    """An angle difference (rad) wrapped to (−180°, 180°], arcsec."""
    return to_arcsec(math.remainder(rad, 2.0 * math.pi))


def _reading_offset_arcsec(g: GimbalAngles, design: GimbalAngles) -> float:
    return max(abs(_wrap_arcsec(getattr(g, k) - getattr(design, k))) for k in ("phi", "psi", "theta"))


def measure_row(
    bench: BenchConfig,
    folder: Path,
    row: LaunchRow,
    method: str | Plugin = "mle",
    raw: RawLayout | None = None,
    on_image: Any = None,
) -> dict[str, Any] | BadRow:
    """One row measured as a campaign measures its frame (module docstring), or why it cannot be;
    ``on_image`` (a callable, optional) is handed the frame's pixels as they were measured."""
    from avubench.pipeline.measure import known_spot, measure
    from avubench.pipeline.solve import solve_spot

    def bad(reason: str, detail: str) -> BadRow:
        return BadRow(row.line, str(row.launch), reason, detail)

    shift_off = bench.pipeline.correct_return_shift
    off = _reading_offset_arcsec(row.readings, bench.design_gimbal())
    top = bench.replay.max_reading_offset_arcsec
    if off > top:
        return bad("reading_out_of_range", f"readings {off:.1f}″ from the design attitude (at most {top:g}″)")
    known = bench.instrument(row.readings)
    expected = known_spot(known)
    w, h = known.camera.width_px, known.camera.height_px
    if not (-0.5 <= expected[0] <= w - 0.5 and -0.5 <= expected[1] <= h - 0.5):
        return bad(
            "reading_out_of_range",
            f"the readings put the spot off the CCD at {expected[0]:.1f}, {expected[1]:.1f} px",
        )
    flags, digest = "", ""
    if row.frame is not None:
        path = folder / row.frame
        try:
            found = path.is_file()
        except OSError as e:  # a name too long for the system (ENAMETOOLONG), …
            return bad("missing_frame", f"{row.frame[:60]}…: {e.strerror or e}")
        if not found:
            return bad("missing_frame", f"no file {row.frame}")
        try:
            img = load_image(path, raw)
            # The protocol signs the bytes measured: the SHA-256 the screen took before, read again
            # now the pixels are in memory (a file rewritten in between is not measured).
            digest = sha256_of(path)
        except ImageError as e:
            return bad("unreadable_image", str(e))
        except OSError as e:
            return bad("changed_frame", f"{row.frame}: unreadable once read ({e.strerror or e})")
        if row.sha256 and digest != row.sha256:
            return bad(
                "changed_frame",
                f"{row.frame}: its bytes changed while the replay read it "
                f"(SHA-256 {row.sha256[:12]}… when screened, {digest[:12]}… once read)",
            )
        if img.data.shape != (h, w):
            return bad(
                "unreadable_image",
                f"{row.frame}: {img.data.shape[1]}×{img.data.shape[0]} px, the camera is {w}×{h}",
            )
        meas = measure(img.data, known, method, expected, correct_return_shift=shift_off)
        if on_image is not None:
            on_image(img.data)
        flags = ",".join(meas.flags)
        if meas.solution is None or meas.centroid is None:
            return bad("no_spot", f"no spot measured (flags: {flags or 'none'})")
        sol, spot = meas.solution, (meas.centroid.x, meas.centroid.y)
    else:
        assert row.spot_px is not None
        try:
            sol = solve_spot(known, row.spot_px, correct_return_shift=shift_off)
        except ValueError as e:
            return bad("no_spot", str(e))
        spot = row.spot_px
    acc = bench.acceptance
    ref = {"alpha": acc.reference_alpha_arcsec, "gamma": acc.reference_gamma_arcsec}
    out: dict[str, Any] = {
        "line": row.line,
        "launch": row.launch,
        "segment": row.segment,
        "t_s": row.t_s,
        "frame": row.frame or "",
        "frame_sha256": digest,
        "flags": flags,
        "x_px": float(spot[0]),
        "y_px": float(spot[1]),
        "expected_x_px": float(expected[0]),
        "expected_y_px": float(expected[1]),
        "reference_alpha_arcsec": ref["alpha"],
        "reference_gamma_arcsec": ref["gamma"],
    }
    for name in SOLVERS:
        s = sol.solutions[name]
        for ang in ("alpha", "gamma"):
            v = getattr(s, f"{ang}_arcsec")
            out[f"{name}_{ang}_arcsec"], out[f"{name}_{ang}_error_arcsec"] = v, v - ref[ang]
    for k, v in row.values.items():
        out[k if k not in out and k not in ("frame",) else f"input_{k}"] = v
    return out


def residual_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each frame's α, γ minus its launch's mean, per solver, arcsec (``residuals.csv``)."""
    means: dict[tuple[Any, str], float] = {}
    for k in {r["launch"] for r in rows}:
        mine = [r for r in rows if r["launch"] == k]
        for name in SOLVERS:
            for ang in ("alpha", "gamma"):
                col = f"{name}_{ang}_arcsec"
                means[(k, col)] = float(np.mean([r[col] for r in mine]))
    out = []
    for r in rows:
        rec = {
            c: r[c]
            for c in (
                "line",
                "launch",
                "segment",
                "t_s",
                "frame",
                "x_px",
                "y_px",
                "expected_x_px",
                "expected_y_px",
            )
        }
        for name in SOLVERS:
            for ang in ("alpha", "gamma"):
                col = f"{name}_{ang}_arcsec"
                rec[col] = r[col]
                rec[f"{name}_{ang}_residual_arcsec"] = r[col] - means[(r["launch"], col)]
        out.append(rec)
    return out


def _sort_key(r: dict[str, Any]) -> tuple[Any, ...]:
    seg = r["segment"]
    return (r["launch"], (0, seg, "") if isinstance(seg, int) else (1, 0, str(seg)), r["t_s"], r["line"])


def run_replay(
    bench: BenchConfig,
    folder: str | Path,
    method: str | Plugin = "mle",
    simulate: bool = False,
    progress: Progress | None = None,
    max_rows: int = MAX_ROWS,
    acceptance_source: dict[str, Any] | None = None,
) -> ReplayResult:
    """Replay the launch folder ``folder`` on ``bench`` (what the stand knows); nothing is written
    (:meth:`ReplayResult.save`).

    ``simulate``: also run a campaign of the same protocol (no budget) on the bench. Bad input (no
    launch.csv, missing columns, more than ``max_rows`` rows, no good row at all) raises
    :class:`ValueError`, as does ``pipeline.flat_field = "sensor"`` (the simulator's pattern is not
    the stand's sensor's). ``progress`` hears of each row (stage ``"replay"``). ``acceptance_source``:
    where the criteria came from (:class:`ReplayResult`)."""
    from avubench.bench.output.machine import machine_description
    from avubench.bench.studies.campaign import run_campaign

    src = Path(folder)
    if bench.pipeline.flat_field != "none":
        raise ValueError(
            f"pipeline.flat_field = {bench.pipeline.flat_field!r} is the sensor model's pattern, not the "
            'stand\'s: replay a launch with pipeline.flat_field = "none"'
        )
    parsed, _ = read_launch_rows(src, max_rows)
    rp = bench.replay
    raw = RawLayout(
        bench.resolved("replay.raw_width_px"),
        bench.resolved("replay.raw_height_px"),
        rp.raw_dtype,
        rp.raw_byteorder,
        rp.raw_offset_bytes,
    )
    step = counter(progress, "replay", len(parsed))
    rows, bad = [], []
    # The preview's frame: the first good row's (in the rows' order), its pixels as they were
    # measured, not read from the folder again.
    shown: tuple[dict[str, Any], Any] | None = None
    measured: list[Any] = []
    for r in parsed:
        measured.clear()
        res = measure_row(bench, src, r, method, raw, measured.append) if isinstance(r, LaunchRow) else r
        (bad if isinstance(res, BadRow) else rows).append(res)
        if isinstance(res, dict) and measured and (shown is None or _sort_key(res) < _sort_key(shown[0])):
            shown = (res, measured[0])
        step()
    if not rows:
        why = Counter(b.reason for b in bad).most_common()
        raise ValueError(
            f"{src / LAUNCH_CSV}: no usable row ({', '.join(f'{n} {w}' for w, n in why) or 'empty'})"
        )
    rows.sort(key=_sort_key)
    counts = Counter(r["launch"] for r in rows)
    good = {k: counts.get(k, 0) for k in sorted({r.launch for r in parsed if isinstance(r, LaunchRow)})}
    stats = launch_statistics(rows, bench.campaign.ue_arcsec)
    results = mounting_results(rows, bench)
    verdict = judge(stats, good, bench.acceptance, results["exact"])
    inputs = {LAUNCH_CSV: sha256_of(src / LAUNCH_CSV)}
    if Path(bench.origin).is_file():
        inputs[Path(bench.origin).name] = sha256_of(bench.origin)
    frames = [
        f"{r['frame_sha256']}  {r['frame']}" for r in sorted(rows, key=lambda r: r["frame"]) if r["frame"]
    ]
    if frames:
        inputs[f"frames ({len(frames)}, SHA-256 of their sorted 'hash  path' lines)"] = hashlib.sha256(
            "\n".join(frames).encode("utf-8")
        ).hexdigest()
    sim = run_campaign(bench, len(good), method, progress=progress) if simulate else None
    result = ReplayResult(
        stats,
        tuple(rows),
        tuple(bad),
        good,
        verdict,
        bench,
        inputs,
        machine_description(),
        sim,
        acceptance_source=acceptance_source or {},
        results=results,
        method=method if isinstance(method, str) else method.name,
    )
    return dataclasses.replace(result, previews=result.spot_preview(*shown) if shown else ())
