"""α, γ from the measured mirror normal: the paper's solver and an exact one (METHOD.md §5–§6).

Both take the *known* instrument: the nominal mounting (A, h, β), the mirror passport
angles and the bore errors of a :class:`~optics.geometry.Geometry`, plus the gimbal
readings. They never read the geometry's α, γ, β_f (the unknown truth). Angles in rad;
the normal is a unit vector in the actual ПО frame. Floats and numpy, or drjit arrays
throughout for autodiff (:mod:`optics.arrays`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from avubench.optics.arrays import namespace
from avubench.optics.chain import C_PZS, fak_angles, pzs_angles
from avubench.optics.geometry import Geometry, GimbalAngles
from avubench.optics.rotations import Cy, Cz, Matrix

__all__ = ["SOLVERS", "Solution", "method_error", "solve", "solve_exact", "solve_paper"]

SolverName = Literal["paper", "exact"]
SOLVERS: tuple[SolverName, ...] = ("paper", "exact")


@dataclass(frozen=True)
class Solution:
    """A solved mounting: α, γ and the normal's φ_PZS, ψ_PZS, all in rad."""

    solver: str
    alpha: float
    gamma: float
    phi_pzs: float
    psi_pzs: float


def _wrap(a: Any) -> Any:
    """Angle wrapped to (−π, π]."""
    xp = namespace(a)
    return xp.atan2(xp.sin(a), xp.cos(a))


def solve_paper(known: Geometry, gimbal: GimbalAngles, n_PO: Matrix) -> Solution:
    """The paper's eq. (6): ``C_FAK = C_PZSᵀ · C_KE · C_TGSᵀ · C_NOMᵀ``, then α, γ from its elements.

    Exact at the design autocollimation attitude; away from it, it carries a second-order
    method error (METHOD.md §6, :func:`method_error`).
    """
    phi, psi = pzs_angles(n_PO)
    C = C_PZS(phi, psi).T @ known.C_KE() @ known.C_TGS(gimbal).T @ known.C_NOM().T
    alpha, gamma = fak_angles(C)
    return Solution("paper", alpha, gamma, phi, psi)


def solve_exact(known: Geometry, gimbal: GimbalAngles, n_PO: Matrix, beta_f: float = 0.0) -> Solution:
    """Solve ``n_PO = Cy(α)·Cx(γ)·Cz(β_f) · C_NOM · C_TGS · n_O`` for α, γ (METHOD.md §6).

    Closed form. With ``m = Cz(β_f)·C_NOM·C_TGS·n_O``, the X row of ``Cx(γ)·m = Cy(α)ᵀ·n``
    gives ``R cos(α − δ) = m_x`` (``R, δ`` the polar form of ``(n_x, n_z)``); of its two roots
    the one nearer zero is taken. The (Y, Z) rows then give γ as an angle difference.
    β_f (rad) is assumed, 0 unless known. No method error at any attitude.
    """
    xp = namespace(n_PO, known.nominal_A)
    n = xp.normalize(n_PO)
    m = Cz(xp.Float(beta_f)) @ known.C_NOM() @ known.C_TGS(gimbal) @ known.mirror_normal_O()
    R = xp.sqrt(n[0] * n[0] + n[2] * n[2])
    delta = xp.atan2(n[2], n[0])
    c = xp.acos(xp.clip(m[0] / R, -1.0, 1.0))
    a1, a2 = _wrap(delta + c), _wrap(delta - c)
    alpha = xp.select(xp.abs(a1) <= xp.abs(a2), a1, a2)
    w = Cy(alpha).T @ n
    gamma = _wrap(xp.atan2(m[2], m[1]) - xp.atan2(w[2], w[1]))
    phi, psi = pzs_angles(n)
    return Solution("exact", xp.scalar(alpha), xp.scalar(gamma), phi, psi)


def solve(
    solver: SolverName,
    known: Geometry,
    gimbal: GimbalAngles,
    n_PO: Matrix,
    beta_f: float = 0.0,
) -> Solution:
    """Dispatch to :func:`solve_paper` or :func:`solve_exact` by name."""
    if solver == "paper":
        return solve_paper(known, gimbal, n_PO)
    if solver == "exact":
        return solve_exact(known, gimbal, n_PO, beta_f)
    raise ValueError(f"solver must be one of {', '.join(SOLVERS)}; got {solver!r}")


def method_error(geom: Geometry, gimbal: GimbalAngles) -> tuple[float, float]:
    """The paper solver's method error (Δα, Δγ), rad, for the noise-free normal of this state.

    The normal is the true one, ``C_FAK·C_NOM·C_TGS·n_O``; the error is the paper solution
    minus the geometry's true α, γ.
    """
    sol = solve_paper(geom, gimbal, geom.mirror_normal_PO(gimbal))
    return sol.alpha - geom.alpha, sol.gamma - geom.gamma
