"""The bench's angular geometry and the design autocollimation attitude (METHOD.md §3, §6).

:class:`Geometry` holds every angle of the C-matrix chain that is not a gimbal reading:
the nominal mounting of the ПО on the ГСП, its actual deviation (the truth that the
method solves for), the mirror's passport angles and the ring-bore non-perpendicularities.
:class:`GimbalAngles` holds the three angle-sensor readings. All angles in radians.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from avubench.optics import chain
from avubench.optics.rotations import Matrix

__all__ = ["Geometry", "GimbalAngles", "design_attitude"]


@dataclass(frozen=True)
class GimbalAngles:
    """Angle-sensor (ДК) readings, rad: φ (inner ring, about Y_P), ψ (intermediate, about X),
    θ (outer ring, about the outer axis υ = Z_o)."""

    phi: float
    psi: float
    theta: float

    def offset(self, d_phi: float, d_psi: float, d_theta: float) -> GimbalAngles:
        """These angles plus offsets (rad)."""
        return GimbalAngles(float(self.phi + d_phi), float(self.psi + d_psi), float(self.theta + d_theta))


@dataclass(frozen=True)
class Geometry:
    """Angles of the chain, rad.

    nominal_A, nominal_h, nominal_beta
        nominal mounting A, h, β of the ПО on the ГСП (``C_NOM``, ГСП → ПО nominal).
    alpha, gamma, beta_f
        actual mounting deviation α, γ, β_f (``C_FAK``, ПО nominal → ПО actual).
    ke_A, ke_h
        passport angles of the mirror normal about the outer axis (``C_KE``, O → КЭ).
    rho_psi, rho_theta
        bore non-perpendicularities ρψ, ρθ of the intermediate and outer rings.
    """

    nominal_A: float
    nominal_h: float
    nominal_beta: float
    alpha: float = 0.0
    gamma: float = 0.0
    beta_f: float = 0.0
    ke_A: float = 0.0
    ke_h: float = 0.0
    rho_psi: float = 0.0
    rho_theta: float = 0.0

    def C_NOM(self) -> Matrix:
        """ГСП → ПО nominal."""
        return chain.C_NOM(self.nominal_A, self.nominal_h, self.nominal_beta)

    def C_FAK(self) -> Matrix:
        """ПО nominal → ПО actual (the truth)."""
        return chain.C_FAK(self.alpha, self.gamma, self.beta_f)

    def C_KE(self) -> Matrix:
        """O → КЭ."""
        return chain.C_KE(self.ke_A, self.ke_h)

    def C_TGS(self, g: GimbalAngles) -> Matrix:
        """O → ГСП at gimbal readings ``g``, with this bench's bore errors."""
        return chain.C_TGS(g.phi, g.psi, g.theta, self.rho_psi, self.rho_theta)

    def C_PO_O(self, g: GimbalAngles) -> Matrix:
        """O → ПО actual: ``C_FAK · C_NOM · C_TGS`` at gimbal readings ``g``."""
        return self.C_FAK() @ self.C_NOM() @ self.C_TGS(g)

    def mirror_normal_O(self) -> Matrix:
        """Unit mirror normal in frame O."""
        return chain.mirror_normal_O(self.ke_A, self.ke_h)

    def mirror_normal_PO(self, g: GimbalAngles) -> Matrix:
        """Unit mirror normal in the actual ПО frame: ``C_FAK·C_NOM·C_TGS·n_O`` (METHOD.md §6)."""
        return self.C_PO_O(g) @ self.mirror_normal_O()


def _euler_yxz(M: Matrix) -> GimbalAngles:
    """φ, ψ, θ with ``Cy(φ)·Cx(ψ)·Cz(θ) = M`` (the branch with cos ψ > 0)."""
    psi = math.asin(max(-1.0, min(1.0, float(M[1, 2]))))
    phi = math.atan2(-M[0, 2], M[2, 2])
    theta = math.atan2(-M[1, 0], M[1, 1])
    return GimbalAngles(float(phi), float(psi), float(theta))


def _rotvec(C: Matrix) -> Matrix:
    """Small-rotation vector of ``C`` (rad, first order is exact enough for Newton steps)."""
    return np.array([C[1, 2] - C[2, 1], C[2, 0] - C[0, 2], C[0, 1] - C[1, 0]]) / 2.0


def design_attitude(geom: Geometry, tol: float = 1e-15, max_iter: int = 50) -> GimbalAngles:
    """Gimbal angles (rad) of the design autocollimation attitude (METHOD.md §6).

    Solves ``C_TGS(φ, ψ, θ) = C_NOM^T · C_KE`` (so that ``C_KE · C_TGS^T · C_NOM^T = I``),
    bore errors ρψ, ρθ included. Without bore errors this is a Y-X-Z Euler decomposition;
    with them, Newton's method refines it from there. The branch with cos ψ > 0 is taken.
    Kept per geometry (both are frozen): a dataset's frame asks for it several times.
    """
    return _design_attitude(geom, tol, max_iter)


@functools.lru_cache(maxsize=256)
def _design_attitude(geom: Geometry, tol: float, max_iter: int) -> GimbalAngles:
    target = geom.C_NOM().T @ geom.C_KE()
    g = _euler_yxz(target)
    h = 1e-7
    for _ in range(max_iter):
        r = _rotvec(geom.C_TGS(g) @ target.T)
        if float(np.max(np.abs(r))) < tol:
            break
        J = np.empty((3, 3))
        for k in range(3):
            d = [0.0, 0.0, 0.0]
            d[k] = h
            J[:, k] = (_rotvec(geom.C_TGS(g.offset(*d)) @ target.T) - r) / h
        step = np.linalg.solve(J, -r)
        g = g.offset(*step)
    return g
