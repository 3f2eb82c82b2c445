"""Round trips of the settings, over random valid values of every key: the resolved TOML
(``Bench.to_toml`` → ``load_bench``) and the ``--set`` text (``format_override`` → ``parse_override``)."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from avubench.bench.config import SECTIONS, load_bench
from avubench.bench.schema import Key, format_override, keys_of, parse_override
from avubench.bench.sections import THIN
from avubench.optics.spectrum import shipped_spectrum


def _number(k: Key) -> st.SearchStrategy[Any]:
    s = k.spec
    if k.type is int:
        lo = None if s.lo is None else math.floor(s.lo) + (1 if s.lo_open and float(s.lo).is_integer() else 0)
        hi = None if s.hi is None else math.ceil(s.hi) - (1 if s.hi_open and float(s.hi).is_integer() else 0)
        return st.integers(lo, hi)
    return st.floats(s.lo, s.hi, exclude_min=s.lo_open, exclude_max=s.hi_open, allow_nan=False)


#: Text keys whose values are checked where they are read, and their valid values: the objective
#: is the thin lens here (a lens derives keys drawn beside it; tests/bench/test_objective.py); the
#: spectrum one line or the shipped table (a Gaussian of a random width about a random wavelength
#: may leave 200–2000 nm, and a QE curve must cover the spectrum: tests/bench/test_spectrum_keys.py).
CHECKED_TEXT = {
    "objective": st.just(THIN),
    "spectrum": st.sampled_from(["mono", "table"]),
    "spectrum_csv": st.just(str(shipped_spectrum())),
    "quantum_efficiency_csv": st.none(),
}


def values_of(k: Key) -> st.SearchStrategy[Any]:
    """Random valid values of key ``k``, from its spec (an optional key: absent too)."""
    s = k.spec
    if k.name in CHECKED_TEXT:
        value = CHECKED_TEXT[k.name]
    elif k.type == tuple[str, ...]:
        value = st.lists(st.sampled_from(s.choices), min_size=1, unique=True).map(tuple)
    elif s.choices:
        value = st.sampled_from(s.choices)
    elif k.type is bool:
        value = st.booleans()
    elif k.type is str:
        value = st.text(min_size=1 if s.old_absent == "empty" else 0)  # "" is an old file's "absent"
    else:
        value = _number(k)
    return st.none() | value if s.optional else value


ALL_KEYS = [(f"{name}.{k.name}", k) for name, cls in SECTIONS.items() for k in keys_of(cls)]
BENCH_VALUES = st.fixed_dictionaries({dotted: values_of(k) for dotted, k in ALL_KEYS})


def _sections(bench: Any) -> dict[str, Any]:
    return {name: getattr(bench, name) for name in SECTIONS}


# Each example draws every one of the bench's keys at once: a few dozen cover them well, and the
# drawing (not the bench) is what costs time.
@settings(max_examples=30)
@given(BENCH_VALUES)
def test_to_toml_and_load_bench_round_trip(values):
    bench = load_bench(set=values)
    assert all(bench.value(k) == v for k, v in values.items())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "resolved.toml"
        path.write_text(bench.to_toml(), encoding="utf-8")
        again = load_bench(path)
    assert _sections(again) == _sections(bench)
    assert again.to_dict() == bench.to_dict()
    assert again.resolved_dict() == bench.resolved_dict()


KEY_AND_VALUE = st.sampled_from(ALL_KEYS).flatmap(
    lambda kk: st.tuples(st.just(kk[0]), values_of(kk[1]).filter(lambda v: v is not None))
)


@given(KEY_AND_VALUE)
def test_format_override_and_parse_override_round_trip(key_value):
    key, value = key_value
    section, name = key.split(".")
    read = parse_override(format_override(key, value))
    assert read == (section, name, list(value) if isinstance(value, tuple) else value)
    assert load_bench(overrides=[format_override(key, value)]).value(key) == value
