"""The paper's C-matrix chain (METHOD.md §4–§5).

Names follow the paper; each maps between the frames of METHOD.md §3:

====================  ==========================  ===========================================
name                  maps                        formula
====================  ==========================  ===========================================
``C_TGS``             O → ГСП                     ``Cy(φ)·C_ρψ·Cx(ψ)·C_ρθ·Cz(θ)``
``C_rho_psi``         —                           ``Cz(ρψ)`` (the paper's first-order form)
``C_rho_theta``       —                           ``Cy(ρθ)`` (the paper's first-order form)
``C_KE``              O → КЭ                      ``Cx(h_KE)·Cy(A_KE)``
``C_NOM``             ГСП → ПО nominal            ``Cy(π/2 − A)·Cx(h)·Cz(β)``
``C_FAK``             ПО nominal → ПО actual      ``Cy(α)·Cx(γ)·Cz(β_f)``
``C_PZS``             ПО actual → normal-aligned  ``Cx(ψ_PZS)·Cy(φ_PZS)``
====================  ==========================  ===========================================

All angles in radians; matrices are passive (``v_B = C_B_A @ v_A``). Every function takes
floats (numpy matrices and vectors) or drjit arrays (drjit ones, for autodiff through the
chain; :mod:`optics.arrays`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from avubench.optics.arrays import NUMPY, namespace
from avubench.optics.rotations import Cx, Cy, Cz, Matrix

__all__ = [
    "C_FAK",
    "C_KE",
    "C_NOM",
    "C_PZS",
    "C_TGS",
    "C_rho_psi",
    "C_rho_theta",
    "fak_angles",
    "mirror_normal_O",
    "pzs_angles",
    "pzs_normal",
]


def C_rho_psi(rho_psi: Any) -> Matrix:
    """Non-perpendicularity of the intermediate ring's bore, ``Cz(ρψ)`` (ρψ in rad).

    The paper writes the first-order form ``[[1, ρψ, 0], [−ρψ, 1, 0], [0, 0, 1]]``;
    the orthonormal rotation it approximates is used (METHOD.md §4).
    """
    return Cz(rho_psi)


def C_rho_theta(rho_theta: Any) -> Matrix:
    """Non-perpendicularity of the outer ring's bore, ``Cy(ρθ)`` (ρθ in rad).

    The paper writes ``[[1, 0, −ρθ], [0, 1, 0], [ρθ, 0, 1]]`` to first order (METHOD.md §4).
    """
    return Cy(rho_theta)


def C_TGS(phi: Any, psi: Any, theta: Any, rho_psi: Any = 0.0, rho_theta: Any = 0.0) -> Matrix:
    """O → ГСП from the angle-sensor readings φ, ψ, θ (rad) and the bore errors ρψ, ρθ (rad).

    ``C_TGS = Cy(φ) · Cz(ρψ) · Cx(ψ) · Cy(ρθ) · Cz(θ)`` (METHOD.md §4).
    """
    return Cy(phi) @ C_rho_psi(rho_psi) @ Cx(psi) @ C_rho_theta(rho_theta) @ Cz(theta)


def C_KE(ke_A: Any, ke_h: Any) -> Matrix:
    """O → КЭ from the mirror's passport angles A_KE, h_KE (rad): ``Cx(h_KE)·Cy(A_KE)``."""
    return Cx(ke_h) @ Cy(ke_A)


def mirror_normal_O(ke_A: Any, ke_h: Any) -> Matrix:
    """The mirror normal in frame O (unit vector): the third row of ``C_KE`` (METHOD.md §4)."""
    C = C_KE(ke_A, ke_h)
    return namespace(ke_A, ke_h).vector(C[2, 0], C[2, 1], C[2, 2])


def C_NOM(A: Any, h: Any, beta: Any) -> Matrix:
    """ГСП → ПО nominal from the nominal mounting angles A, h, β (rad).

    ``C_NOM = Cy(π/2 − A) · Cx(h) · Cz(β)``; the first factor is the only proper rotation
    matching the paper's damaged print (METHOD.md §4).
    """
    return Cy(math.pi / 2.0 - A) @ Cx(h) @ Cz(beta)


def C_FAK(alpha: Any, gamma: Any, beta_f: Any = 0.0) -> Matrix:
    """ПО nominal → ПО actual from the actual mounting angles α, γ, β_f (rad).

    ``C_FAK = Cy(α) · Cx(γ) · Cz(β_f)`` (METHOD.md §4).
    """
    return Cy(alpha) @ Cx(gamma) @ Cz(beta_f)


def fak_angles(C: Matrix) -> tuple[float, float]:
    """α, γ (rad) from a C_FAK matrix: ``α = atan2(−C13, C33)``, ``γ = asin(C23)`` (METHOD.md §5).

    Exact for ``C = Cy(α)·Cx(γ)·Cz(β_f)`` with any β_f; β is not determined.
    """
    xp = namespace(C)
    C = C if xp is not NUMPY else np.asarray(C, dtype=float)
    alpha = xp.scalar(xp.atan2(-C[0, 2], C[2, 2]))
    gamma = xp.scalar(xp.asin(xp.clip(C[1, 2], -1.0, 1.0)))
    return alpha, gamma


def C_PZS(phi_pzs: Any, psi_pzs: Any) -> Matrix:
    """ПО actual → normal-aligned frame: ``Cx(ψ_PZS) · Cy(φ_PZS)`` (angles in rad, METHOD.md §4).

    Its third row is the mirror normal in the actual ПО frame (:func:`pzs_normal`).
    """
    return Cx(psi_pzs) @ Cy(phi_pzs)


def pzs_normal(phi_pzs: Any, psi_pzs: Any) -> Matrix:
    """Unit mirror normal in the actual ПО frame for φ_PZS, ψ_PZS (rad).

    ``n = (sin φ_PZS cos ψ_PZS, −sin ψ_PZS, cos φ_PZS cos ψ_PZS)`` (METHOD.md §4).
    """
    xp = namespace(phi_pzs, psi_pzs)
    return xp.vector(xp.sin(phi_pzs) * xp.cos(psi_pzs), -xp.sin(psi_pzs), xp.cos(phi_pzs) * xp.cos(psi_pzs))


def pzs_angles(n_PO: Matrix) -> tuple[float, float]:
    """φ_PZS, ψ_PZS (rad) of a mirror normal given in the actual ПО frame (inverse of :func:`pzs_normal`).

    ``φ_PZS = atan2(n_x, n_z)`` in the X_PO Z_PO plane, ``ψ_PZS = asin(−n_y)``.
    """
    xp = namespace(n_PO)
    n = xp.normalize(n_PO)
    return xp.scalar(xp.atan2(n[0], n[2])), xp.scalar(xp.asin(xp.clip(-n[1], -1.0, 1.0)))
