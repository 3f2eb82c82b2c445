"""Study results as JSON: one ``to_json()`` for the frozen dataclasses the studies return."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

__all__ = ["Record", "plain"]


def plain(value: Any) -> Any:
    """``value`` as JSON-ready data: records by their ``to_json()`` (or ``to_dict()``), tuples as lists."""
    if hasattr(value, "to_json"):
        return value.to_json()
    if hasattr(value, "to_dict"):
        return value.to_dict()
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    return value


class Record:
    """A mixin for a frozen dataclass: :meth:`to_json` gives its fields in order, as :func:`plain` data.

    ``JSON_SKIP`` names fields that stay out of the JSON (per-frame rows, written as CSV instead);
    ``JSON_KEYS`` maps a field to another key (a field that cannot bear the JSON's name).
    """

    JSON_SKIP: ClassVar[tuple[str, ...]] = ()
    JSON_KEYS: ClassVar[dict[str, str]] = {}

    def to_json(self) -> dict[str, Any]:
        """The fields (but ``JSON_SKIP``), in order, as JSON-ready data."""
        return {
            self.JSON_KEYS.get(f.name, f.name): plain(getattr(self, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if f.name not in self.JSON_SKIP
        }
