"""The one table of count limits, checked in the library before any work starts.

Every study that takes a count checks it here (:func:`check_count`); the message names the
parameter as the library calls it (``launches must be at least 1; got 0``). The command line maps
its flags onto these names (``--launches`` → ``launches``, ``method-error --draws`` →
``method_error_draws``) and may say the flag instead.
"""

from __future__ import annotations

import numbers

__all__ = ["LIMITS", "check_count"]

#: The largest value of each count, by its parameter's name.
LIMITS: dict[str, int] = {
    "frames": 10_000_000,
    "launches": 10_000,
    "instruments": 10_000,
    "stand_draws": 100_000,
    "mc_launches": 10_000,
    "method_error_draws": 1_000_000,
    "trials": 100_000,
    "phases": 1_000,
}


def check_count(name: str, value: int, *, minimum: int = 1, limit: str | None = None) -> int:
    """``value`` if it is an integer from ``minimum`` to the limit of :data:`LIMITS` (by ``limit``,
    default ``name``; none where it has no entry); else a one-line :class:`ValueError` naming ``name``.

    >>> check_count("launches", 2)
    2
    >>> check_count("launches", 0)
    Traceback (most recent call last):
    ...
    ValueError: launches must be at least 1; got 0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer; got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be at least {minimum}; got {value}")
    top = LIMITS.get(limit or name)
    if top is not None and value > top:
        raise ValueError(f"{name} {value:,} is more than the {top:,} avubench takes")
    return int(value)
