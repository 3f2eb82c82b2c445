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
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("avubench")
except PackageNotFoundError:  # pragma: no cover - running from a bare source tree
    __version__ = "0+unknown"
