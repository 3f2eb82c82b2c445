"""The largest and smallest counts the studies take: one table, checked where the count is used.

A count here is a number of things to make (frames, launches, draws, trials, …): each is at
least 1 (or the ``lo`` its caller gives) and at most :data:`LIMITS`'s value for its name, so that
a typo (``--launches 1000000000``) is refused at once instead of filling the memory or running for
days. The studies call :func:`check_count` with the parameter's own name; the command line maps
each name to its flag and checks the same table before any work starts (``bench/cli/common.py``).
Imports nothing heavy: the CLI reads it before it parses.
"""

from __future__ import annotations

import numbers

__all__ = ["LIMITS", "CountError", "check_count"]

#: The largest value of each count, by the name of the parameter that carries it. ``draws`` are
#: two counts of different cost: the method-error study's random geometries (closed form, cheap)
#: and the star-simulator stand's draws in the comparison (a full measurement each).
LIMITS: dict[str, int] = {
    "frames": 10_000_000,
    "launches": 10_000,
    "instruments": 10_000,
    "mc_launches": 10_000,
    "compare_draws": 100_000,
    "method_error_draws": 1_000_000,
    "trials": 100_000,
    "phases": 1_000,
}


class CountError(ValueError):
    """A count below its least value or above its :data:`LIMITS` entry; names the parameter.

    ``name``, ``value``, ``lo`` and ``top`` (the limit it passed; ``None`` when it is too small)
    let a caller say the same in its own words (the CLI names its flag).
    """

    def __init__(self, name: str, value: int, lo: int, top: int | None) -> None:
        self.name, self.value, self.lo, self.top = name, value, lo, top
        if top is None:
            text = f"{name} = {value} must be at least {lo}"
        else:
            text = f"{name} = {value} is more than the {top:,} allowed"
        super().__init__(text)


def check_count(name: str, value: int, lo: int = 1, *, limit: str | None = None) -> int:
    """``value``, if it is an integer and ``lo ≤ value ≤ LIMITS[limit or name]`` (no upper bound for a
    name not in the table); ``limit`` names the table's entry where the parameter's own name is
    ambiguous (``draws``: ``method_error_draws`` or ``compare_draws``).

    Raises :class:`CountError`, e.g. ``launches = 0 must be at least 1``.

    >>> check_count("launches", 2)
    2
    >>> check_count("launches", 0)
    Traceback (most recent call last):
    ...
    avubench.bench.limits.CountError: launches = 0 must be at least 1
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer; got {value!r}")
    value = int(value)
    if value < lo:
        raise CountError(name, value, lo, None)
    top = LIMITS.get(limit or name)
    if top is not None and value > top:
        raise CountError(name, value, lo, top)
    return value
