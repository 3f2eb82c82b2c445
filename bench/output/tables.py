"""Readable terminal tables for the CLI, with one number format for all of them.

Every text that reaches the terminal through them (titles, headers, cells, notes) passes
:func:`avubench.bench.output.text.printable`: control characters escaped, no rich markup.

:func:`print_table` prints a :class:`avubench.bench.output.table.Table`, the same object the
HTML report renders; :func:`print_rows` and :func:`print_kv` are its short forms.

The layout is rich's (``rich.table.Table(show_edge=False, pad_edge=False)``: a heavy rule under
the header, columns padded by one space, numeric columns right-aligned, text wrapped at word
boundaries when the table is wider than the console, a word too long for its column cut with
"…"), drawn here in plain Python so that a command that prints a table need not import rich
(``avubench bench show`` stays quick; ``tests/bench/test_tables_text.py`` compares the two).
Off a terminal (pipes and files) the console is 200 columns wide and nothing is styled; on one,
its width and bold titles and headers.
"""

from __future__ import annotations

import functools
import itertools
import re
import shutil
import sys
import unicodedata
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from avubench.bench.output.table import Table, fmt
from avubench.bench.output.text import printable

__all__ = ["fmt", "print_kv", "print_rows", "print_table", "table_lines"]

#: The console's width off a terminal: pipes and files never wrap a table at 80 columns.
PIPE_WIDTH = 200
_WORD = re.compile(r"\s*\S+\s*")
_TRAILING_SPACE = re.compile(r"\s+$")


@functools.lru_cache(maxsize=4096)
def _char_len(c: str) -> int:
    """One character's width on a terminal, in cells (0, 1, or 2 for wide East Asian ones)."""
    if unicodedata.combining(c) or unicodedata.category(c) in ("Cc", "Cf", "Mn", "Me"):
        return 0
    return 2 if unicodedata.east_asian_width(c) in ("W", "F") else 1


def _cells(text: str) -> int:
    """``text``'s width on a terminal, in cells (wide East Asian characters take two)."""
    return len(text) if text.isascii() else sum(map(_char_len, text))


def _fit(text: str, width: int) -> str:
    """``text`` cut or padded with spaces to ``width`` cells."""
    out, used = [], 0
    for c in text:
        n = _char_len(c)
        if used + n > width:
            break
        out.append(c)
        used += n
    return "".join(out) + " " * (width - used)


def _chop(text: str, width: int) -> list[str]:
    """``text`` cut into pieces of at most ``width`` cells."""
    pieces, piece, used = [], "", 0
    for c in text:
        n = _char_len(c)
        if used + n > width and piece:
            pieces.append(piece)
            piece, used = "", 0
        piece += c
        used += n
    return [*pieces, piece] if piece else pieces


def _breaks(text: str, width: int, fold: bool) -> list[int]:
    """Where ``text`` is broken to fit ``width`` cells: before each word that would overflow;
    a word longer than a line is folded (``fold``) or left whole to be cut."""
    out: list[int] = []
    offset = 0
    for m in _WORD.finditer(text):
        start, word = m.start(), m.group(0)
        length = _cells(word.rstrip())
        if width - offset >= length:
            offset += _cells(word)
        elif length > width:
            if fold:
                pieces = _chop(word, width)
                for i, piece in enumerate(pieces):
                    if start:
                        out.append(start)
                    if i == len(pieces) - 1:
                        offset = _cells(piece)
                    else:
                        start += len(piece)
            else:
                if start:
                    out.append(start)
                offset = _cells(word)
        elif offset and start:
            out.append(start)
            offset = _cells(word)
    return out


def _wrap(text: str, width: int, justify: str | None, fold: bool) -> list[str]:
    """``text``'s lines at ``width`` cells: broken at words, then aligned (``left``/``right``,
    padded to the width) or left as they are (``None``); a line still too long is cut (with "…"
    unless ``fold``)."""
    lines = []
    for line in text.split("\n"):
        at = [0, *_breaks(line, width, fold), len(line)]
        for piece in (line[a:b] for a, b in itertools.pairwise(at)):
            excess = len(piece) - width
            if excess > 0 and (space := _TRAILING_SPACE.search(piece)):
                piece = piece[: len(piece) - min(len(space.group(0)), excess)]
            if justify == "right":
                piece = piece.rstrip()
            if _cells(piece) > width:
                piece = _fit(piece, width) if fold else _fit(piece, width - 1) + "…"
            if justify == "left":
                piece += " " * (width - _cells(piece))
            elif justify == "right":
                piece = " " * (width - _cells(piece)) + piece
            lines.append(piece)
    return lines


def _shrink(total: int, ratios: list[int], maximums: list[int], values: list[int]) -> list[int]:
    """``values`` less ``total`` in all, shared by ``ratios``, each at most its maximum."""
    ratios = [r if m else 0 for r, m in zip(ratios, maximums, strict=True)]
    left_ratio, left = sum(ratios), total
    if not left_ratio:
        return values[:]
    out = []
    for r, m, v in zip(ratios, maximums, values, strict=True):
        if r and left_ratio > 0:
            d = min(m, round(r * left / left_ratio))
            out.append(v - d)
            left -= d
            left_ratio -= r
        else:
            out.append(v)
    return out


def _widths(columns: list[list[str]], pads: list[int], room: int) -> list[int]:
    """Each column's width, padding included: its longest line, the widest columns narrowed
    (not below their neighbours') until the table fits ``room`` cells, then all of them evenly."""
    widths = []
    for cells, pad in zip(columns, pads, strict=True):
        longest = max((max((_cells(t) for t in c.splitlines()), default=0) for c in cells), default=0)
        widths.append(min(longest + pad, room) or 1)
    excess = sum(widths) - room
    while excess > 0:
        widest = max(widths)
        second = max((w for w in widths if w != widest), default=0)
        if not widest - second:
            break
        ratios = [1 if w == widest else 0 for w in widths]
        widths = _shrink(excess, ratios, [min(excess, widest - second)] * len(widths), widths)
        excess = sum(widths) - room
    if excess > 0:
        widths = _shrink(excess, [1] * len(widths), widths, widths)
    return widths


def table_lines(
    headers: Sequence[str] | None,
    rows: Sequence[Sequence[str]],
    right: Sequence[bool],
    width: int,
    bold: bool = False,
) -> list[str]:
    """The lines of a table of text cells within ``width`` cells (``headers`` ``None``: no header);
    ``right`` says which columns are right-aligned, ``bold`` whether the header is styled."""
    n = len(right)
    if not n:
        return [""]
    pads = [(i > 0) + (i < n - 1) for i in range(n)]
    grid = ([list(headers)] if headers is not None else []) + [list(r) for r in rows]
    widths = _widths([[r[i] for r in grid] for i in range(n)], pads, width - (n - 1))
    out = []
    for k, row in enumerate(grid):
        head = headers is not None and k == 0
        cells = []
        for i, text in enumerate(row):
            inner = widths[i] - pads[i]  # no room at all: the cell shows nothing
            lines = _wrap(text, inner, "right" if right[i] else "left", fold=False) if inner > 0 else []
            if head and bold:
                lines = [f"\x1b[1m{t}\x1b[0m" for t in lines]
            left, gap = " " * (i > 0), " " * (i < n - 1)
            cells.append([left + t + gap for t in lines])
        height = max(len(c) for c in cells)  # the row's tallest cell; blank lines below the others
        for c, w in zip(cells, widths, strict=True):
            c += [" " * w] * (height - len(c))
        out += [("┃" if head else "│").join(parts) for parts in zip(*cells, strict=True)]
        if head:
            out.append("╇".join("━" * w for w in widths))
    return out


def _console() -> tuple[int, bool]:
    """The console's width and whether it is a terminal (then titles and headers are bold)."""
    if getattr(sys.stdout, "isatty", lambda: False)():
        return shutil.get_terminal_size().columns, True
    return PIPE_WIDTH, False


def _say(text: str, width: int, bold: bool) -> None:
    """A line of text (a title, a note), broken at words to the console's width."""
    for line in _wrap(text, width, None, fold=True):
        print(f"\x1b[1m{line}\x1b[0m" if bold and line else line)


def print_table(table: Table) -> None:
    """Print a titled table; numeric columns (empty cells aside) are right-aligned."""
    width, terminal = _console()
    _say(printable(table.title), width, terminal)
    right = []
    for i in range(len(table.headers)):
        cells = [r[i] for r in table.rows if r[i] is not None]
        right.append(bool(cells) and all(isinstance(v, (int, float)) for v in cells))
    rows = [[printable(fmt(v)) for v in r] for r in table.rows]
    headers = [printable(h) for h in table.headers]
    for line in table_lines(headers, rows, right, width, terminal):
        print(line)
    if table.note:
        _say(printable(table.note), width, False)
    print()


def print_rows(title: str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Print a titled table of ``header`` and ``rows`` (:func:`print_table`)."""
    print_table(Table.of(title, header, list(rows)))


def print_kv(title: str, values: Mapping[str, Any]) -> None:
    """Print a titled two-column table of key → value."""
    width, terminal = _console()
    _say(printable(title), width, terminal)
    rows = [[printable(k), printable(fmt(v))] for k, v in values.items()]
    for line in table_lines(None, rows, [False, True], width, terminal):
        print(line)
    print()
