"""Elementary passive rotations, as the paper writes them (METHOD.md §2).

All matrices are passive direction-cosine matrices: ``v_B = C_B_A @ v_A`` expresses in
frame B a vector given in frame A; compositions chain right to left; the inverse is the
transpose. Angles are in radians: floats (numpy matrices) or drjit arrays (drjit matrices,
for autodiff; :mod:`optics.arrays`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.optics.arrays import namespace

__all__ = ["Cx", "Cy", "Cz", "is_rotation", "rotation_angle"]

Matrix = NDArray[np.float64]


def Cx(a: Any) -> Matrix:
    """Passive rotation by ``a`` (rad) about X: ``[[1,0,0],[0,c,s],[0,-s,c]]`` (METHOD.md §2)."""
    xp = namespace(a)
    c, s = xp.cos(a), xp.sin(a)
    return xp.matrix([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def Cy(a: Any) -> Matrix:
    """Passive rotation by ``a`` (rad) about Y: ``[[c,0,-s],[0,1,0],[s,0,c]]`` (METHOD.md §2)."""
    xp = namespace(a)
    c, s = xp.cos(a), xp.sin(a)
    return xp.matrix([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def Cz(a: Any) -> Matrix:
    """Passive rotation by ``a`` (rad) about Z: ``[[c,s,0],[-s,c,0],[0,0,1]]`` (METHOD.md §2)."""
    xp = namespace(a)
    c, s = xp.cos(a), xp.sin(a)
    return xp.matrix([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def is_rotation(C: Matrix, atol: float = 1e-12) -> bool:
    """True when ``C`` is a proper rotation: orthonormal (``C Cᵀ = I``) with ``det C = +1``."""
    C = np.asarray(C, dtype=float)
    return bool(
        C.shape == (3, 3)
        and np.allclose(C @ C.T, np.eye(3), rtol=0.0, atol=atol)
        and abs(np.linalg.det(C) - 1.0) <= atol
    )


def rotation_angle(C: Matrix) -> float:
    """Angle (rad) of the rotation ``C``, in [0, π]; robust for small angles."""
    C = np.asarray(C, dtype=float)
    # Axis-angle from the skew part and the trace: atan2(|skew|, (tr-1)/2) is accurate
    # for tiny angles, where acos((tr-1)/2) loses half the digits.
    skew = np.array([C[1, 2] - C[2, 1], C[2, 0] - C[0, 2], C[0, 1] - C[1, 0]]) / 2.0
    return math.atan2(float(np.linalg.norm(skew)), (float(np.trace(C)) - 1.0) / 2.0)
