"""avubench: a physically-based optical test-bench simulator of the autocollimation calibration.

One import package, four layers, each in its own top-level folder of the repository
(``pyproject.toml`` maps them with setuptools' ``package-dir``):

- :mod:`avubench.optics` (``optics/``): frames, the C-matrix chain, the analytic forward model,
  camera geometry, solvers, and the instrument as typed SI objects;
- :mod:`avubench.scenes` (``scenes/``): Mitsuba 3 rendering and the CCD as a detector;
- :mod:`avubench.pipeline` (``pipeline/``): image → spot → centroid → normal → α/γ;
- :mod:`avubench.bench` (``bench/``): the bench file, the studies, reports and the CLI.

Layers: ``optics`` ← ``scenes``, ``pipeline`` ← ``bench``; a lower layer never imports a higher one
(``tests/test_layers.py``).

The Python API (:mod:`avubench.api`) is here too, loaded on first use so that ``import avubench``
stays cheap: ``avubench.load_bench``, ``render``, ``detect``, ``measure``, ``campaign``, ``budget``,
``compare``, ``selfcal``, ``fit_table``, ``replay``, ``predict``, ``method_error``, ``dataset``,
``open_dataset``, ``score`` and ``PAPER_TABLE``.
"""

from __future__ import annotations

from typing import Any

from avubench._version import __version__

#: The names :mod:`avubench.api` gives, re-exported here on first use.
_API = (
    "PAPER_TABLE", "budget", "campaign", "compare", "dataset", "detect", "fit_table", "load_bench",
    "measure", "method_error", "open_dataset", "predict", "render", "replay", "score", "selfcal",
)  # fmt: skip

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    """The API's functions, imported from :mod:`avubench.api` when first asked for."""
    if name in _API:
        from avubench import api

        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'avubench' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])
