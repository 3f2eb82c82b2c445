"""Text from outside input, made safe for where it goes: a terminal, a spreadsheet, a plot.

Launch labels, extra columns, serial numbers and an ``exec:`` program's messages are written by
someone else. Before such text reaches

- a terminal: :func:`printable` escapes control characters (ANSI escape sequences, GS1
  ``\\x1d``, carriage returns …) as ``\\xNN`` / ``\\uNNNN``;
- a CSV file a spreadsheet opens: :func:`spreadsheet_cell` prefixes ``'`` to a text cell that
  begins with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return (a formula there would run);
  numbers, and text that reads as a number (``-12.5``), are left as they are;
- matplotlib: :data:`PLAIN_TEXT_RC`, the rc setting under which every label is plain text
  (no mathtext: ``$$`` or ``$\\undefinedcmd$`` are drawn as written);
- a sentence: :func:`sentence` ends it with one full stop (an operator ``Иванов И.И.`` is not
  followed by a second);
- a CSS string (a printed page's running header): :func:`css_string` quotes it, every character
  but letters and digits escaped.
"""

from __future__ import annotations

import unicodedata
from typing import Any

__all__ = ["FORMULA_START", "PLAIN_TEXT_RC", "css_string", "printable", "sentence", "spreadsheet_cell"]

#: A CSV cell's first characters that make a spreadsheet evaluate it (OWASP's list).
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
#: matplotlib rc under which text is never parsed as mathtext.
PLAIN_TEXT_RC = {"text.parse_math": False}


def _escaped(ch: str) -> str:
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def printable(text: str) -> str:
    """``text`` with its control characters (Unicode category C*: C0, C1, DEL, bidi overrides …)
    escaped as ``\\xNN`` / ``\\uNNNN``: for a plain ``print`` to the terminal."""
    if text.isascii() and text.isprintable():  # the common case, no character to look at
        return text
    return "".join(_escaped(c) if unicodedata.category(c).startswith("C") else c for c in text)


def _reads_as_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def spreadsheet_cell(value: Any) -> Any:
    """A CSV cell as a spreadsheet may safely open it (module docstring); non-text values unchanged."""
    if isinstance(value, str) and value.startswith(FORMULA_START) and not _reads_as_number(value):
        return "'" + value
    return value


#: A sentence that ends with one of these needs no full stop after it.
_SENTENCE_END = (".", "!", "?", "…")


def sentence(text: str) -> str:
    """``text`` ending with one full stop: one is added unless it ends with ``.``, ``!``, ``?`` or ``…``
    (``"Operator: Иванов И.И."`` stays as it is)."""
    text = text.rstrip()
    return text if not text or text.endswith(_SENTENCE_END) else text + "."


def css_string(text: str) -> str:
    """``text`` as a quoted CSS string (``content: …``): letters and digits as they are, every other
    character as its ``\\HHHHHH`` escape (spaces too: CSS takes a space after an escape as its end),
    so no quote, backslash, newline or ``</style>`` can end the string or the style."""
    return '"' + "".join(c if c.isalnum() else f"\\{ord(c):06x}" for c in text) + '"'
