"""The project's words in what a user reads (issue 22, "Words"), as one check the tests share.

- The source article is "the paper": "seed" is a random seed alone, so no "the seed's", "seed-like",
  "the seed quotes", "seed, instrument 1" (a table row) nor ``bench/seed_table.toml``; a key's
  possessive ("campaign.seed's") is a random seed's.
- "legacy" is the star-simulator stand alone: "the legacy stand", "the legacy star-simulator stand",
  the ``[legacy]`` section and its keys (``legacy.draws``), ``legacy_stand``; never a render path
  ("the legacy path": ``render.trace = "roi"`` is the region-of-interest path) nor a file format.
- ПО, КЭ, ГСП, ТГС are spelled in Cyrillic; their Latin spellings live only inside code names
  (``C_KE``, ``s_PO``, ``C_KE_GSP``, or a name set in backticks); no word mixes the two alphabets
  (a Cyrillic П with a Latin O looks like ПО and is not).
"""

from __future__ import annotations

import re

__all__ = ["DATA_URI", "RULES", "misworded"]

#: What each rule finds, and why it is wrong.
RULES = {
    "the article is 'the paper'": re.compile(
        r"(?<![.\w])seed(?:'s\b|s'|-like\b|[ \n]+(?:article|protocol|formula)\b|, instrument\b|_table\.toml)"
        r"|\bthe[ \n]+seed[ \n]+(?:quotes|gives|says|writes|prints|solves|never|does not|could not"
        r"|is ambiguous)",
        re.IGNORECASE,
    ),
    "'legacy' is the star-simulator stand": re.compile(
        r"(?<![\w.\[`\"'/])legacy(?![\w.\]`\"'/-])(?![ \n]+(?:star\b|stand\b|\(star))", re.IGNORECASE
    ),
    "ПО, КЭ, ГСП, ТГС in Cyrillic": re.compile(r"(?<![\w`])(?:PO|KE|GSP|TGS)(?![\w`])"),
    "one alphabet in a word": re.compile(r"[\u0400-\u04ff][A-Za-z]|[A-Za-z][\u0400-\u04ff]"),
}


#: Embedded data (a report's ``data:image/png;base64,…`` figures), left out: not words.
DATA_URI = re.compile(r"data:[\w/+.-]+;base64,[A-Za-z0-9+/=]+")


def misworded(text: str) -> list[str]:
    """Each place in ``text`` that breaks a rule of :data:`RULES`: ``"rule: …context…"``; empty if none.

    ``text`` is plain text, Markdown or HTML; its embedded base64 data is skipped."""
    text = DATA_URI.sub("data:…", text)
    found = []
    for rule, pattern in RULES.items():
        for m in pattern.finditer(text):
            context = text[max(0, m.start() - 30) : m.end() + 30].replace("\n", " ")
            found.append(f"{rule}: …{context}…")
    return found
