"""The built-in centroid methods' names, apart from their code (which imports scipy).

:data:`avubench.pipeline.centroids.METHODS` maps each of these names to its function, in this
order; the command line takes its choices and its help from here without loading the fits.
"""

from __future__ import annotations

__all__ = ["EXEC_TIMEOUT_S", "METHOD_NAMES"]

#: The built-in centroid methods, in the order of ``centroids.METHODS`` (``mle`` the default).
METHOD_NAMES: tuple[str, ...] = ("com", "tcom", "iwcog", "gauss", "mle")

#: How long an ``exec:`` method's program may take on one frame by default, s.
EXEC_TIMEOUT_S = 60.0
