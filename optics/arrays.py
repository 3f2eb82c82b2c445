"""The few array operations that the model functions need, for numpy and drjit alike.

Functions that run both in numpy (float64, the analytic references) and inside a drjit
kernel (float32, the Mitsuba render) take an ``xp`` namespace with ``select``, ``abs``,
``exp``, ``sqrt`` and ``maximum``: the ``drjit`` module itself, or :data:`NUMPY`.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

__all__ = ["NUMPY"]

#: numpy's spelling of the drjit operations used by the model functions.
NUMPY = SimpleNamespace(select=np.where, abs=np.abs, exp=np.exp, sqrt=np.sqrt, maximum=np.maximum)
