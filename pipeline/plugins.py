"""Centroid methods from outside avubench: a Python callable, one an installed package registers,
or (:mod:`avubench.bench.studies.methods`) an outside program.

A plug-in is ``fn(frame, hint)``: ``frame`` is the whole 2-D frame in DN as float64
(``frame[row, col]``, rows are y), ``hint`` is ``(x_px, y_px)`` of the candidate the pipeline
detected, in the project's pixel convention (METHOD.md §7: integer at pixel centres). It returns
``(x_px, y_px)`` or ``(x_px, y_px, sigma_px)``. An exception, a wrong shape or a non-finite value
is that frame's failure: the centroid is NaN, flagged ``method_failed``, with the reason in the
measurement's notes; it never stops a run.

A method is named by one of:

- a built-in name (:data:`avubench.pipeline.centroids.METHODS`);
- ``MODULE:FUNCTION``: ``FUNCTION`` imported from the module ``MODULE`` (on ``sys.path``, or in
  the current folder);
- a name an installed package registers under the entry-point group ``avubench.centroiders``
  (avubench itself registers the reference methods of :mod:`avubench.pipeline.peers` there).

A callable may list the modules it needs in ``fn.__avubench_requires__``: a method whose modules
are not installed is refused in one line when it is named, before any frame is measured.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.pipeline.centroids import METHODS, Centroid

__all__ = ["ENTRY_POINT_GROUP", "Plugin", "resolve_method"]

#: The entry-point group under which installed packages register centroid methods.
ENTRY_POINT_GROUP = "avubench.centroiders"

PluginFn = Callable[[NDArray[np.float64], tuple[float, float]], Any]


@dataclass(frozen=True)
class Plugin:
    """A centroid method from outside: its name and its ``fn(frame, hint)``."""

    name: str
    fn: PluginFn

    def measure(self, frame: NDArray[np.float64], hint: tuple[float, float]) -> tuple[Centroid, str | None]:
        """The centroid ``fn`` gives, and ``None``; or a NaN centroid flagged ``method_failed`` and why."""
        try:
            out = self.fn(frame, hint)
            values = [float(v) for v in out]
            if len(values) not in (2, 3):
                raise ValueError(
                    f"returned {len(values)} values; expected (x_px, y_px) or (x_px, y_px, sigma_px)"
                )
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"returned a non-finite value {tuple(values)}")
        except Exception as e:  # the plug-in's own failure: reported, never a crash
            nan = math.nan
            why = str(e).strip().splitlines()[0] if str(e).strip() else ""
            return Centroid(self.name, nan, nan, nan, nan, ("method_failed",)), f"{type(e).__name__}: {why}"
        sigma = values[2] if len(values) == 3 else math.nan
        return Centroid(self.name, values[0], values[1], sigma, sigma), None


def _import(module: str) -> Any:
    """``module``, from ``sys.path`` or else from the current folder (a user's script beside the frames)."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as e:
        if e.name != module.split(".")[0] or os.getcwd() in sys.path:
            raise
        sys.path.append(os.getcwd())
        return importlib.import_module(module)


def _registered() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def resolve_method(spec: str) -> str | Plugin:
    """A built-in method's name as it is, or the :class:`Plugin` that ``spec`` names; a one-line
    :class:`ValueError` when it names none."""
    if spec in METHODS:
        return spec
    registered = _registered()
    if spec in registered:
        fn = registered[spec].load()
    elif ":" in spec:
        module, _, name = spec.rpartition(":")
        try:
            fn = getattr(_import(module), name)
        except ImportError as e:
            raise ValueError(f"centroid method {spec!r}: cannot import module {module!r} ({e})") from None
        except AttributeError:
            raise ValueError(f"centroid method {spec!r}: module {module!r} has no {name!r}") from None
    else:
        others = f"; registered: {', '.join(sorted(registered))}" if registered else ""
        raise ValueError(
            f"unknown centroid method {spec!r}: give one of {', '.join(METHODS)}, MODULE:FUNCTION,"
            f" exec:COMMAND, or a name registered under {ENTRY_POINT_GROUP}{others}"
        )
    if not callable(fn):
        raise ValueError(f"centroid method {spec!r} is not callable")
    missing = [m for m in getattr(fn, "__avubench_requires__", ()) if importlib.util.find_spec(m) is None]
    if missing:
        raise ValueError(
            f"centroid method {spec!r} needs {', '.join(missing)}, which is not installed"
            " (pip install 'avubench[peers]' for avubench's reference methods)"
        )
    return Plugin(spec, fn)
