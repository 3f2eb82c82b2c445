"""The design autocollimation attitude (METHOD.md §6)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from numpy.testing import assert_allclose

from avubench.optics.geometry import Geometry, design_attitude
from avubench.optics.rotations import rotation_angle
from avubench.optics.units import arcsec, deg
from tests.strategies import geometries


@given(geometries)
def test_design_attitude_closes_the_chain(geom):
    g = design_attitude(geom)
    E = geom.C_KE() @ geom.C_TGS(g).T @ geom.C_NOM().T
    # 1e-13 rad ≈ 2e-8″: float64 round-off of five rotations.
    assert rotation_angle(E) < 1e-13
    assert math.cos(g.psi) > 0


@given(geometries)
def test_at_design_the_normal_is_the_third_column_of_C_FAK(geom):
    g = design_attitude(geom)
    assert_allclose(geom.mirror_normal_PO(g), geom.C_FAK()[:, 2], rtol=0, atol=1e-13)


def test_design_attitude_without_bore_errors_is_an_euler_decomposition():
    geom = Geometry(deg(30), deg(50), deg(10), ke_A=arcsec(100), ke_h=arcsec(-50))
    g = design_attitude(geom)
    target = geom.C_NOM().T @ geom.C_KE()
    assert np.allclose(geom.C_TGS(g), target, rtol=0, atol=1e-15)
