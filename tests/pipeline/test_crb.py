"""The Cramér–Rao bound against FIELD.md's figures and the closed forms of Mortensen and Thompson."""

from __future__ import annotations

import math

import pytest

from avubench.pipeline.crb import crb, mortensen_lsq, mortensen_mle, thompson

CASES = [
    (1.5, 1e4, 10.0, 3.0),
    (1.0, 1e3, 5.0, 3.0),
    (0.7, 2000.0, 2.0, 0.0),
    (2.0, 5e4, 50.0, 5.0),
    (0.5, 1e3, 1.0, 2.0),
]


@pytest.mark.parametrize(("case", "want"), [((1.5, 1e4, 10.0, 3.0), 0.0173), ((1.0, 1e3, 5.0, 3.0), 0.0429)])
def test_reference_figures(case, want):
    sx, sy = crb(*case)
    assert sx == pytest.approx(want, abs=5e-5) and sy == pytest.approx(sx, rel=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_bound_matches_mortensens_mle_closed_form(case):
    sigma, N, b, r = case
    # Read noise enters as extra background variance: b + r².
    assert crb(sigma, N, b, r)[0] == pytest.approx(mortensen_mle(sigma, N, b + r * r), rel=0.005)


@pytest.mark.parametrize("sigma", [0.8, 1.0, 2.0])
def test_no_background_limit_is_the_pixelated_width_over_root_N(sigma):
    # Thompson's first term, and Mortensen's MLE without background: (σ² + a²/12)/N.
    assert crb(sigma, 1e4, 0.0, 0.0)[0] == pytest.approx(math.sqrt((sigma**2 + 1 / 12) / 1e4), rel=1e-3)


@pytest.mark.parametrize("case", CASES)
def test_least_squares_and_thompson_bracket_the_bound(case):
    sigma, N, b, r = case
    bound = crb(sigma, N, b, r)[0]
    assert mortensen_lsq(sigma, N, b + r * r) >= bound  # LSQ cannot beat the bound
    # Thompson's closed form is an approximation: within 25 % of the bound here.
    assert thompson(sigma, N, b + r * r) == pytest.approx(bound, rel=0.25)


def test_fewer_unknowns_lower_the_bound():
    assert crb(1.0, 1e3, 5.0, 3.0, all_unknown=False)[0] <= crb(1.0, 1e3, 5.0, 3.0)[0]
