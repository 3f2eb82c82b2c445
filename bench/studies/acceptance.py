"""The acceptance test of a replayed calibration: the bench's ``[acceptance]`` against the statistics.

The test passes when every check holds (docs/REPLAY.md):

- every launch's mean α (γ), exact solver, lies within ``alpha_tolerance_arcsec``
  (``gamma_tolerance_arcsec``) of ``reference_alpha_arcsec`` (``reference_gamma_arcsec``; 0: the
  nominal mounting);
- σ within a launch and σ from launch to launch (exact solver, α and γ) are at most
  ``within_sigma_limit_arcsec`` and ``between_sigma_limit_arcsec``;
- every launch has at least ``min_good_frames`` good rows.

A σ that cannot be computed (one launch; launches of one frame) is not judged: a note says so.
Angles in arcsec.
"""

from __future__ import annotations

import datetime as dt
import html
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from avubench.bench.config import Acceptance
from avubench.bench.studies.launch import LaunchStatistics

__all__ = ["Verdict", "judge", "parse_test_date"]


@dataclass(frozen=True)
class Verdict:
    """``"pass"`` or ``"fail"``, the reasons of a fail (one line each), and notes on what was not judged."""

    verdict: str
    reasons: tuple[str, ...]
    notes: tuple[str, ...]

    @property
    def passed(self) -> bool:
        """Whether the test passed."""
        return self.verdict == "pass"

    def html(self) -> str:
        """The verdict as an HTML block: PASS or FAIL, its reasons and notes."""
        colour = "#1a7f37" if self.passed else "#c62828"
        items = "".join(f"<li>{html.escape(r)}</li>" for r in self.reasons)
        notes = "".join(f"<li>{html.escape(n)}</li>" for n in self.notes)
        return (
            f"<div class='verdict' style='border:3px solid {colour};padding:.5em 1em;margin:1em 0'>"
            f"<h2 style='color:{colour};margin:.2em 0'>Verdict: {self.verdict.upper()}</h2>"
            + (f"<ul>{items}</ul>" if items else "<p>every check of [acceptance] holds.</p>")
            + (f"<p>Not judged:</p><ul>{notes}</ul>" if notes else "")
            + "</div>"
        )

    def to_json(self) -> dict[str, Any]:
        """``verdict``, ``reasons``, ``notes``."""
        return {"verdict": self.verdict, "reasons": list(self.reasons), "notes": list(self.notes)}


def parse_test_date(text: str, where: str = "acceptance.test_date") -> dt.datetime | None:
    """``acceptance.test_date`` as an aware datetime (UTC where it names no zone), ``None`` for an
    empty one (the replay's time); anything but ISO 8601 (``2025-01-15``, ``2025-01-15T09:30``,
    ``2025-01-15T09:30:00+03:00``, ``20250115``) raises :class:`ValueError` in one line. Dates
    written as ``15.01.2025`` or ``01/02/2025`` are refused, not guessed: day and month would be."""
    text = (text or "").strip()
    if not text:
        return None
    try:
        when = dt.datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(
            f"{where} {text[:40]!r} is not an ISO 8601 date (e.g. 2025-01-15 or 2025-01-15T09:30:00+03:00)"
        ) from None
    return when if when.tzinfo is not None else when.replace(tzinfo=dt.UTC)


def judge(stats: LaunchStatistics, good_rows: Mapping[Any, int], acc: Acceptance) -> Verdict:
    """The verdict on ``stats`` (exact solver) and each launch's count of good rows (module docstring)."""
    reasons: list[str] = []
    notes: list[str] = []
    for launch, n in good_rows.items():
        if n < acc.min_good_frames:
            reasons.append(f"launch {launch}: {n} good rows, fewer than the {acc.min_good_frames} it needs")
    refs = {"alpha": acc.reference_alpha_arcsec, "gamma": acc.reference_gamma_arcsec}
    tols = {"alpha": acc.alpha_tolerance_arcsec, "gamma": acc.gamma_tolerance_arcsec}
    for m in stats.means:
        for ang, sym in (("alpha", "α"), ("gamma", "γ")):
            off = getattr(m, f"{ang}_arcsec") - refs[ang]
            if not abs(off) <= tols[ang]:
                reasons.append(
                    f"launch {m.launch}: mean {sym} {getattr(m, f'{ang}_arcsec'):.3f}″ is {off:+.3f}″ from"
                    f" the reference {refs[ang]:g}″ (tolerance ±{tols[ang]:g}″)"
                )
    limits = {"within": acc.within_sigma_limit_arcsec, "between": acc.between_sigma_limit_arcsec}
    words = {"within": "σ within a launch", "between": "σ from launch to launch"}
    for kind, limit in limits.items():
        for ang, sym in (("alpha", "α"), ("gamma", "γ")):
            sigma = getattr(stats["exact"][ang], f"{kind}_arcsec")
            if math.isnan(sigma):
                notes.append(f"{words[kind]} of {sym} not judged: too few launches or frames to compute it")
            elif sigma > limit:
                reasons.append(f"{words[kind]} of {sym} {sigma:.3f}″ is above the limit {limit:g}″")
    return Verdict("fail" if reasons else "pass", tuple(reasons), tuple(notes))
