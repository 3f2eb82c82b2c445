"""An instrument's calibrations over its life: many replays' α, γ on a Shewhart chart (docs/REPLAY.md).

:func:`run_history` reads ``replay.json`` from each replay folder, orders them by their test
date, parsed (``instrument.test_date``, ISO 8601, :func:`bench.studies.acceptance.parse_test_date`;
an empty one is the replay's time, ``replayed_at``, or for an older replay.json without it the
file's modification time; equal dates keep the folders' order), and puts each replay's α, γ (the mean
of its launch means, exact solver) on an individuals control chart (Shewhart):

- centre line: the mean of the points; σ: the average moving range over d₂ = 1.128;
- control limits: centre ± 3σ;
- drift is flagged where a point lies beyond the limits, or where the last 8 points (or more)
  lie on one side of the centre line (the Western Electric run rule).

The moving range and the run rule are taken in that date order. A date that is not ISO 8601
(``15.01.2025``, ``yesterday``) is refused in one line, not guessed. All replays must be of one
instrument (one serial number; replays without one are accepted).
:meth:`HistoryResult.save` writes ``history.json`` and ``history.png``. Angles in arcsec.
"""

from __future__ import annotations

import datetime as dt
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.output.result import Result
from avubench.bench.output.table import Column, Table
from avubench.bench.studies.acceptance import parse_test_date

__all__ = ["ControlChart", "HistoryResult", "control_chart", "run_history"]

#: d₂ of a moving range of 2 (the individuals chart's σ = MR̄ / d₂).
D2 = 1.128
#: Points in a row on one side of the centre that flag a drift (Western Electric rule 4).
RUN = 8


@dataclass(frozen=True)
class ControlChart:
    """One angle's individuals chart: centre, σ, limits (arcsec) and the points that break a rule."""

    values: tuple[float, ...]
    centre: float
    sigma: float
    lower: float
    upper: float
    beyond: tuple[int, ...]
    run: tuple[int, ...]

    @property
    def drift(self) -> bool:
        """Whether a point lies beyond the limits or a run lies on one side."""
        return bool(self.beyond or self.run)

    def to_json(self) -> dict[str, Any]:
        """The chart's numbers and flags."""
        return {
            "values_arcsec": list(self.values),
            "centre_arcsec": self.centre,
            "sigma_arcsec": self.sigma,
            "lower_limit_arcsec": self.lower,
            "upper_limit_arcsec": self.upper,
            "beyond_limits": list(self.beyond),
            "run_on_one_side": list(self.run),
            "drift": self.drift,
        }


def control_chart(values: list[float]) -> ControlChart:
    """The Shewhart individuals chart of ``values`` (module docstring); σ is 0 for one point."""
    v = np.asarray(values, dtype=float)
    centre = float(np.mean(v))
    sigma = float(np.mean(np.abs(np.diff(v))) / D2) if len(v) > 1 else 0.0
    lo, hi = centre - 3.0 * sigma, centre + 3.0 * sigma
    beyond = tuple(int(i) for i in np.flatnonzero((v < lo) | (v > hi))) if sigma > 0 else ()
    side = np.sign(v - centre)
    run: list[int] = []
    start = 0
    for i in range(1, len(v) + 1):
        if i == len(v) or side[i] != side[start] or side[i] == 0:
            if side[start] != 0 and i - start >= RUN:
                run += range(start, i)
            start = i
    return ControlChart(tuple(float(x) for x in v), centre, sigma, lo, hi, beyond, tuple(run))


@dataclass(frozen=True)
class HistoryResult(Result):
    """The replays in date order (folder, date, verdict, α, γ) and the two angles' charts."""

    entries: tuple[dict[str, Any], ...]
    alpha: ControlChart
    gamma: ControlChart
    serial_number: str

    @property
    def drift(self) -> bool:
        """Whether either chart flags a drift."""
        return self.alpha.drift or self.gamma.drift

    def to_json(self) -> dict[str, Any]:
        """``history.json``."""
        return {
            "serial_number": self.serial_number,
            "replays": list(self.entries),
            "alpha": self.alpha.to_json(),
            "gamma": self.gamma.to_json(),
            "drift": self.drift,
            "chart": f"Shewhart individuals, centre ± 3·MR̄/{D2}; run rule: {RUN} points on one side",
        }

    def table(self) -> Table:
        """The replays with their α, γ and flags."""
        flagged = {
            "alpha": set(self.alpha.beyond) | set(self.alpha.run),
            "gamma": set(self.gamma.beyond) | set(self.gamma.run),
        }
        rows = [
            (
                e["date"],
                e["folder"],
                e["verdict"],
                e["alpha_arcsec"],
                e["gamma_arcsec"],
                ", ".join(a for a in ("alpha", "gamma") if i in flagged[a]) or "",
            )
            for i, e in enumerate(self.entries)
        ]
        cols = (
            Column("date"),
            Column("replay"),
            Column("verdict"),
            Column("α", "arcsec"),
            Column("γ", "arcsec"),
            Column("out of control"),
        )
        note = (
            f"α limits {self.alpha.lower:.3f}…{self.alpha.upper:.3f}″, γ limits {self.gamma.lower:.3f}…"
            f"{self.gamma.upper:.3f}″ (centre ± 3σ, σ from the moving range)"
        )
        return Table(f"history of {self.serial_number or 'the instrument'}", cols, tuple(rows), note)

    def tables(self) -> list[Table]:
        """:meth:`table`."""
        return [self.table()]

    def files(self) -> dict[str, Any]:
        """``history.png`` (the two charts) and ``history.json``."""
        from avubench.bench.output.files import json_text

        return {"history.png": self.plot_png(), "history.json": json_text(self.to_json()) + "\n"}

    def plot_png(self) -> bytes:
        """α and γ per replay on their control charts, as PNG bytes."""
        from avubench.bench.output.plots import png
        from avubench.bench.output.report import pyplot

        plt = pyplot()
        plt = pyplot()
        fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
        x = np.arange(len(self.entries))
        for ax, chart, sym in zip(axes, (self.alpha, self.gamma), ("α", "γ"), strict=True):
            ax.plot(x, chart.values, "o-", ms=4, lw=0.8)
            bad = sorted(set(chart.beyond) | set(chart.run))
            ax.plot(
                x[bad],
                np.asarray(chart.values)[bad],
                "o",
                ms=7,
                mfc="none",
                color="C3",
                label="out of control",
            )
            ax.axhline(chart.centre, color="k", lw=0.8)
            for lim in (chart.lower, chart.upper):
                ax.axhline(lim, color="C3", ls="--", lw=0.8)
            ax.set_ylabel(f"{sym}, arcsec")
            ax.legend(fontsize=7)
        axes[1].set_xticks(
            x, [e["date"] or str(i) for i, e in enumerate(self.entries)], rotation=30, fontsize=7
        )
        axes[0].set_title("α, γ per replay (exact solver) with Shewhart limits (dashed: centre ± 3σ)")
        return png(fig, "history.png")[1]


def _entry(folder: Path, order: int) -> dict[str, Any]:
    path = folder / "replay.json"
    try:
        rep = json.loads(path.read_text(encoding="utf-8"))
        means = rep["launch_means"]
        inst = rep.get("instrument", {})
        alpha = float(np.mean([m["alpha_arcsec"] for m in means]))
        gamma = float(np.mean([m["gamma_arcsec"] for m in means]))
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{path}: not a replay's replay.json ({type(e).__name__}: {e})") from None
    if not (math.isfinite(alpha) and math.isfinite(gamma)):
        raise ValueError(f"{path}: its launch means are not finite")
    text = inst.get("test_date") or ""
    if not isinstance(text, str):
        raise ValueError(f"{path}: instrument.test_date must be text; got {text!r}")
    when = parse_test_date(text, f"{path}: instrument.test_date")
    source = "test_date"
    if when is None:
        stamp = rep.get("replayed_at") or ""
        when = parse_test_date(stamp, f"{path}: replayed_at") if isinstance(stamp, str) else None
        source = "replayed_at"
        if when is None:
            when = dt.datetime.fromtimestamp(path.stat().st_mtime, dt.UTC)
            source = "replay.json's modification time"
        text = when.isoformat(timespec="seconds")
    return {
        "folder": str(folder),
        "date": text,
        "date_source": source,
        "when": when,
        "order": order,
        "serial_number": inst.get("serial_number") or "",
        "verdict": rep.get("verdict", ""),
        "alpha_arcsec": alpha,
        "gamma_arcsec": gamma,
    }


def run_history(folders: list[str | Path]) -> HistoryResult:
    """The history of the replays in ``folders`` (module docstring); nothing is written
    (:meth:`HistoryResult.save`: ``history.json``, ``history.png``)."""

    entries = [_entry(Path(f), i) for i, f in enumerate(folders)]
    serials = {e["serial_number"] for e in entries if e["serial_number"]}
    if len(serials) > 1:
        raise ValueError(
            f"the replays are of different instruments: serial numbers {', '.join(sorted(serials))}"
        )
    entries.sort(key=lambda e: (e["when"], e["order"]))
    for e in entries:
        e["date_utc"] = e.pop("when").astimezone(dt.UTC).isoformat(timespec="seconds")
    return HistoryResult(
        tuple(entries),
        control_chart([e["alpha_arcsec"] for e in entries]),
        control_chart([e["gamma_arcsec"] for e in entries]),
        serials.pop() if serials else "",
    )
