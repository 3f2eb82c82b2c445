"""The few array operations that the model functions need, for numpy and drjit alike.

One model, two array types. The analytic references and the pipeline run on numpy (float64);
the Mitsuba render runs the reticle and lens profiles inside a drjit kernel (float32), and the
sensitivities (:mod:`optics.sensitivity`) run the C-matrix chain, the forward model and the
solvers on drjit's autodiff types (``drjit.llvm.ad.Float64`` and its 3-vectors and 3 × 3
matrices). Functions written once take an ``xp`` namespace, given or found by
:func:`namespace` from their arguments:

- elementwise: ``select``, ``abs``, ``exp``, ``sqrt``, ``maximum``, ``clip``, ``cos``, ``sin``,
  ``atan2``, ``asin``, ``acos``;
- small linear algebra: ``vector(*components)`` (2- or 3-vector), ``matrix(rows)`` (3 × 3),
  ``dot``, ``norm``, ``normalize``; matrices multiply with ``@`` and transpose with ``.T`` in
  both;
- ``scalar(v)``: a plain ``float`` for numpy, the value itself for drjit (keeps its graph);
  ``Float(v)``: a float lifted to the namespace's scalar type.

The render kernels pass the ``drjit`` module itself, which has the elementwise names.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from functools import cache
from types import SimpleNamespace
from typing import Any

import numpy as np

__all__ = ["NUMPY", "drjit_namespace", "is_drjit", "namespace"]


def _np_select(cond: Any, a: Any, b: Any) -> Any:
    # [()] turns numpy's 0-d result back into a scalar and leaves arrays alone.
    return np.where(cond, a, b)[()]


def _np_vector(*c: Any) -> np.ndarray:
    return np.array(c, dtype=float)


def _np_matrix(rows: Sequence[Sequence[Any]]) -> np.ndarray:
    return np.array(rows, dtype=float)


#: numpy's spelling of the operations (module docstring).
NUMPY = SimpleNamespace(
    select=_np_select,
    abs=np.abs,
    exp=np.exp,
    sqrt=np.sqrt,
    maximum=np.maximum,
    clip=np.clip,
    cos=np.cos,
    sin=np.sin,
    atan2=np.arctan2,
    asin=np.arcsin,
    acos=np.arccos,
    vector=_np_vector,
    matrix=_np_matrix,
    dot=lambda a, b: float(np.dot(a, b)),
    norm=lambda v: float(np.linalg.norm(v)),
    normalize=lambda v: np.asarray(v, dtype=float) / np.linalg.norm(v),
    scalar=float,
    Float=float,
)


def is_drjit(value: Any) -> bool:
    """True when ``value`` is a drjit array (drjit is never imported by this test)."""
    dr = sys.modules.get("drjit")
    return dr is not None and bool(dr.is_array_v(value))


@cache
def drjit_namespace(module: str) -> SimpleNamespace:
    """The namespace for the float64 types of the drjit backend ``module`` (e.g. ``drjit.llvm.ad``)."""
    import drjit as dr

    mod = importlib.import_module(module)
    vectors = {2: mod.Array2f64, 3: mod.Array3f64}
    return SimpleNamespace(
        select=dr.select,
        abs=dr.abs,
        exp=dr.exp,
        sqrt=dr.sqrt,
        maximum=dr.maximum,
        clip=dr.clip,
        cos=dr.cos,
        sin=dr.sin,
        atan2=dr.atan2,
        asin=dr.asin,
        acos=dr.acos,
        vector=lambda *c: vectors[len(c)](*c),
        matrix=lambda rows: mod.Matrix3f64(rows),
        dot=dr.dot,
        norm=dr.norm,
        normalize=dr.normalize,
        scalar=lambda v: v,
        Float=mod.Float64,
    )


def namespace(*values: Any) -> SimpleNamespace:
    """:data:`NUMPY`, or the drjit namespace of the first drjit array among ``values``."""
    for v in values:
        if is_drjit(v):
            mod = type(v).__module__
            return drjit_namespace(mod)
    return NUMPY
