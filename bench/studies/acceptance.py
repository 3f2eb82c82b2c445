"""The acceptance test of a replayed calibration: the bench's ``[acceptance]`` against the statistics.

The test passes when every check holds (docs/REPLAY.md):

- every launch's mean α (γ), exact solver, lies within ``alpha_tolerance_arcsec``
  (``gamma_tolerance_arcsec``) of ``reference_alpha_arcsec`` (``reference_gamma_arcsec``; 0: the
  nominal mounting);
- σ within a launch and σ from launch to launch (exact solver, α and γ) are at most
  ``within_sigma_limit_arcsec`` and ``between_sigma_limit_arcsec``;
- every launch has at least ``min_good_frames`` good rows;
- the result α̂ (γ̂), exact solver, against the tolerance by ``decision_rule``: ``simple``,
  |α̂ − reference| ≤ tolerance; ``guarded`` (ILAC-G8:09/2019 §4.2.2, a guard band of the expanded
  uncertainty U): pass only where |α̂ − reference| + U ≤ tolerance, fail where
  |α̂ − reference| − U > tolerance, ``conditional`` between (the measurement cannot tell).

The verdict is ``fail`` if a check fails, else ``conditional`` if the guarded rule cannot decide,
else ``pass``. A σ that cannot be computed (one launch; launches of one frame), or a U that is
unknown (one launch), is not judged: a note says so (the guarded rule is then conditional).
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

__all__ = ["DECISION_RULES", "Verdict", "judge", "parse_test_date"]

#: Each ``acceptance.decision_rule`` in words, as the protocol states it (module docstring).
DECISION_RULES = {
    "simple": "simple acceptance: the result passes where |α̂ − reference| ≤ tolerance (and so for γ̂),"
    " its uncertainty U stated beside it but not taken off the tolerance",
    "guarded": "guarded acceptance (ILAC-G8:09/2019 §4.2.2, a guard band of U): the result passes where"
    " |α̂ − reference| + U ≤ tolerance, fails where |α̂ − reference| − U > tolerance, and is conditional"
    " between (and so for γ̂)",
}


@dataclass(frozen=True)
class Verdict:
    """``"pass"``, ``"fail"`` or ``"conditional"``, the reasons of a fail or a conditional (one line
    each), notes on what was not judged, and the decision rule."""

    verdict: str
    reasons: tuple[str, ...]
    notes: tuple[str, ...]
    decision_rule: str = "simple"

    @property
    def passed(self) -> bool:
        """Whether the test passed."""
        return self.verdict == "pass"

    def html(self) -> str:
        """The verdict as an HTML block: PASS or FAIL, its reasons and notes."""
        colour = {"pass": "#1a7f37", "conditional": "#b26a00"}.get(self.verdict, "#c62828")
        items = "".join(f"<li>{html.escape(r)}</li>" for r in self.reasons)
        notes = "".join(f"<li>{html.escape(n)}</li>" for n in self.notes)
        return (
            f"<div class='verdict' style='border:3px solid {colour};padding:.5em 1em;margin:1em 0'>"
            f"<h2 style='color:{colour};margin:.2em 0'>Verdict: {self.verdict.upper()}</h2>"
            + (f"<ul>{items}</ul>" if items else "<p>every check of [acceptance] holds.</p>")
            + (f"<p>Not judged:</p><ul>{notes}</ul>" if notes else "")
            + f"<p>Decision rule: {html.escape(DECISION_RULES.get(self.decision_rule, self.decision_rule))};"
            " besides, every launch's mean within the tolerance, both σ within their limits and enough"
            " good rows in every launch (docs/REPLAY.md).</p>" + "</div>"
        )

    def to_json(self) -> dict[str, Any]:
        """``verdict``, ``reasons``, ``notes``, ``decision_rule``."""
        return {
            "verdict": self.verdict,
            "reasons": list(self.reasons),
            "notes": list(self.notes),
            "decision_rule": self.decision_rule,
        }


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


def judge(
    stats: LaunchStatistics, good_rows: Mapping[Any, int], acc: Acceptance, result: Any = None
) -> Verdict:
    """The verdict on ``stats`` (exact solver), each launch's count of good rows and the ``result``
    α̂, γ̂ ± U (:class:`avubench.bench.studies.uncertainty.MountingResult`, exact solver; ``None``:
    not judged) by ``acc.decision_rule`` (module docstring)."""
    reasons: list[str] = []
    notes: list[str] = []
    undecided: list[str] = []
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
    rule = acc.decision_rule
    for ang, sym in (("alpha", "α"), ("gamma", "γ")):
        if result is None:
            break
        e, value = getattr(result, ang), result.values_arcsec[0 if ang == "alpha" else 1]
        off = abs(value - refs[ang])
        said = (  # signed, as a launch mean's line is
            f"{sym}̂ {value:.3f}″ is {value - refs[ang]:+.3f}″ from the reference {refs[ang]:g}″"
            f" (tolerance ±{tols[ang]:g}″"
        )
        if rule == "simple":
            if not off <= tols[ang]:
                reasons.append(said + ")")
        elif e is None:
            undecided.append(f"{said}): its U is unknown ({result.note}), so the guarded rule cannot decide")
        elif off - e.U > tols[ang]:
            reasons.append(said + f", U {e.U:.3f}″: outside even with U)")
        elif off + e.U > tols[ang]:
            undecided.append(said + f", U {e.U:.3f}″: within it, but not by U; conditional)")
    verdict = "fail" if reasons else ("conditional" if undecided else "pass")
    return Verdict(verdict, tuple(reasons + undecided), tuple(notes), rule)
