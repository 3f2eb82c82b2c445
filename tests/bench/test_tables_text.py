"""The CLI's tables are drawn without rich, exactly as rich draws them (bench/output/tables.py).

rich is the reference: the same table through ``rich.table.Table(show_edge=False, pad_edge=False)``
on a console of the same width, off a terminal, gives the same text to the character, wrapped
cells and cut words included.
"""

from __future__ import annotations

import contextlib
import io

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avubench.bench.output import tables
from avubench.bench.output.table import Table


def _rich(table: Table | None, kv: tuple[str, dict] | None, width: int) -> str:
    """What the CLI printed when it drew its tables with rich (its code before the change)."""
    from rich.console import Console
    from rich.table import Table as RichTable

    buf = io.StringIO()
    console = Console(file=buf, width=width, highlight=False, soft_wrap=False, force_terminal=False)
    if table is not None:
        console.print(f"[bold]{table.title}[/bold]")
        out = RichTable(show_edge=False, pad_edge=False)
        for i, h in enumerate(table.headers):
            cells = [r[i] for r in table.rows if r[i] is not None]
            numeric = bool(cells) and all(isinstance(v, (int, float)) for v in cells)
            out.add_column(h, justify="right" if numeric else "left")
        for r in table.rows:
            out.add_row(*(tables.fmt(v) for v in r))
        console.print(out)
        if table.note:
            console.print(table.note)
        console.print()
    else:
        title, values = kv
        console.print(f"[bold]{title}[/bold]")
        out = RichTable(show_header=False, show_edge=False, pad_edge=False)
        out.add_column("key")
        out.add_column("value", justify="right")
        for k, v in values.items():
            out.add_row(k, tables.fmt(v))
        console.print(out)
        console.print()
    return buf.getvalue()


def _ours(table: Table | None, kv: tuple[str, dict] | None, width: int, monkeypatch) -> str:
    monkeypatch.setattr(tables, "PIPE_WIDTH", width)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        if table is not None:
            tables.print_table(table)
        else:
            tables.print_kv(*kv)
    return buf.getvalue()


# Words of the tables' own kinds: Latin, Greek, Cyrillic, units, numbers; no rich markup ("[x]").
WORD = st.text(alphabet="abcxyzABC019._-/()σαγПОКЭ″°±×", min_size=1, max_size=30)
TEXT = st.lists(WORD, min_size=0, max_size=12).map(" ".join)
CELL = st.one_of(
    TEXT, st.floats(allow_nan=True, allow_infinity=False, width=64), st.integers(-(10**9), 10**9), st.none()
)


@st.composite
def _tables(draw):
    n = draw(st.integers(1, 5))
    headers = draw(st.lists(WORD, min_size=n, max_size=n))
    rows = draw(st.lists(st.lists(CELL, min_size=n, max_size=n), max_size=6))
    note = draw(st.one_of(st.just(""), TEXT))
    return Table.of(draw(TEXT), headers, rows, note=note)


@settings(max_examples=150, deadline=None)
@given(table=_tables(), width=st.integers(12, 200))
def test_a_table_is_drawn_as_rich_draws_it(table, width):
    with pytest.MonkeyPatch.context() as mp:
        assert _ours(table, None, width, mp) == _rich(table, None, width)


@settings(max_examples=80, deadline=None)
@given(title=TEXT, values=st.dictionaries(WORD, CELL, max_size=6), width=st.integers(12, 200))
def test_a_key_value_table_is_drawn_as_rich_draws_it(title, values, width):
    with pytest.MonkeyPatch.context() as mp:
        assert _ours(None, (title, values), width, mp) == _rich(None, (title, values), width)


def test_the_bench_table_is_drawn_as_rich_draws_it(monkeypatch):
    # The longest table the CLI prints (bench show: 173 keys, its meanings wrapped at 200 columns).
    from avubench.bench.config import load_bench

    bench = load_bench()
    specs = bench.specs()
    rows = [
        (f"{name}.{key}", value, specs[name][key].unit, specs[name][key].doc)
        for name, table in bench.to_dict().items()
        for key, value in table.items()
    ]
    table = Table.of("bench: default", ("key", "value", "unit", "meaning"), rows)
    text = _ours(table, None, 200, monkeypatch)
    assert text == _rich(table, None, 200)
    assert any(line.startswith(" " * 20) for line in text.splitlines())  # a meaning did wrap


def test_a_sentence_ends_with_one_full_stop_and_a_note_too():
    from avubench.bench.output.text import sentence

    assert sentence("Operator: Иванов И.И.") == "Operator: Иванов И.И."  # not "И.И.."
    assert sentence("Operator: Иванов") == "Operator: Иванов." and sentence("Why?") == "Why?"
    assert sentence("") == ""
    t = Table.of("t", ("a",), [(1,)], note="the camera as calibrated (it measures it).")
    assert "it).</p>" in t.to_html() and ")..</p>" not in t.to_html()
    assert "<p>no stop.</p>" in Table.of("t", ("a",), [(1,)], note="no stop").to_html()


def test_a_css_string_cannot_end_its_string_or_the_style():
    import re

    from avubench.bench.output.text import css_string

    hostile = 'SN "7" \\ </style><script>x</script>\n'
    quoted = css_string(hostile)
    # Quoted, and inside only letters, digits and 6-digit escapes: no quote, <, > or newline as such.
    assert re.fullmatch(r'"(?:[^\W_]|\\[0-9a-f]{6})*"', quoted)
    assert re.sub(r"\\([0-9a-f]{6})", lambda m: chr(int(m.group(1), 16)), quoted[1:-1]) == hostile
    # Letters (Cyrillic too) and digits as they are; every other character one 6-digit escape.
    assert css_string("ПО 7") == '"ПО\\0000207"'
