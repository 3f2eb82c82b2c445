"""Sign tests with literal matrices, and rotation properties of every matrix of the chain."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from avubench.optics import chain
from avubench.optics.rotations import Cx, Cy, Cz, is_rotation, rotation_angle

R3, H = math.sqrt(3.0) / 2.0, 0.5
angles = st.floats(-math.pi, math.pi, allow_nan=False)
small = st.floats(-0.05, 0.05, allow_nan=False)


def test_Cx_literal_30deg():
    assert_allclose(Cx(math.radians(30)), [[1, 0, 0], [0, R3, H], [0, -H, R3]], rtol=0, atol=1e-15)


def test_Cy_literal_30deg():
    assert_allclose(Cy(math.radians(30)), [[R3, 0, -H], [0, 1, 0], [H, 0, R3]], rtol=0, atol=1e-15)


def test_Cz_literal_30deg():
    assert_allclose(Cz(math.radians(30)), [[R3, H, 0], [-H, R3, 0], [0, 0, 1]], rtol=0, atol=1e-15)


def test_passive_sign_frame_turns_not_vector():
    # A passive turn of the frame by +90° about Z expresses the old X axis as the new −Y.
    assert_allclose(Cz(math.pi / 2) @ [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], rtol=0, atol=1e-15)
    assert_allclose(Cx(math.pi / 2) @ [0.0, 1.0, 0.0], [0.0, 0.0, -1.0], rtol=0, atol=1e-15)
    assert_allclose(Cy(math.pi / 2) @ [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], rtol=0, atol=1e-15)


def test_bore_errors_match_the_papers_first_order_forms():
    r = 1e-4  # ≈ 20″
    assert_allclose(chain.C_rho_psi(r), [[1, r, 0], [-r, 1, 0], [0, 0, 1]], rtol=0, atol=r * r)
    assert_allclose(chain.C_rho_theta(r), [[1, 0, -r], [0, 1, 0], [r, 0, 1]], rtol=0, atol=r * r)


def test_C_NOM_first_factor_is_the_papers_pattern():
    A = math.radians(25.0)
    first = chain.C_NOM(A, 0.0, 0.0)
    sA, cA = math.sin(A), math.cos(A)
    assert_allclose(first, [[sA, 0, -cA], [0, 1, 0], [cA, 0, sA]], rtol=0, atol=1e-15)


def test_C_FAK_small_angle_form():
    a, g, b = 1e-4, -2e-4, 3e-4
    assert_allclose(chain.C_FAK(a, g, b), [[1, b, -a], [-b, 1, g], [a, -g, 1]], rtol=0, atol=1e-7)


@given(angles, angles, angles, small, small)
def test_every_C_is_a_proper_rotation(a, b, c, r1, r2):
    for C in (
        Cx(a),
        Cy(b),
        Cz(c),
        chain.C_TGS(a, b, c, r1, r2),
        chain.C_KE(r1, r2),
        chain.C_NOM(a, b / 2, c),
        chain.C_FAK(r1, r2, a),
        chain.C_PZS(r1, r2),
    ):
        assert is_rotation(C)


@given(small, small, angles)
def test_fak_angles_inverts_C_FAK_for_any_beta(alpha, gamma, beta_f):
    got = chain.fak_angles(chain.C_FAK(alpha, gamma, beta_f))
    assert_allclose(got, (alpha, gamma), rtol=0, atol=1e-15)


@given(st.floats(-1.4, 1.4), st.floats(-1.4, 1.4))
def test_pzs_normal_is_third_row_of_C_PZS_and_inverts(phi, psi):
    n = chain.pzs_normal(phi, psi)
    assert_allclose(n, chain.C_PZS(phi, psi)[2], rtol=0, atol=1e-15)
    assert_allclose(chain.pzs_angles(n), (phi, psi), rtol=0, atol=1e-12)


def test_mirror_normal_is_third_row_of_C_KE():
    assert_allclose(chain.mirror_normal_O(1e-3, -2e-3), chain.C_KE(1e-3, -2e-3)[2], rtol=0, atol=0)


@pytest.mark.parametrize("angle", [1e-9, 1e-4, 0.5, 3.0])
def test_rotation_angle(angle):
    assert rotation_angle(Cx(angle) @ Cy(0.0)) == pytest.approx(angle, rel=1e-12)
    assert not is_rotation(np.diag([1.0, 1.0, -1.0]))
