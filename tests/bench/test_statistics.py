"""bench.statistics against hand calculations, scipy, JCGM 100's own worked examples, and seeded
Monte Carlo coverage of its intervals."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from avubench.bench.statistics import (
    Contribution,
    combined_uncertainty,
    coverage_factor,
    expanded,
    mean_ci95,
    paired_comparison,
    pull_rms,
    sigma_ci95,
    welch_satterthwaite,
)


def test_mean_interval_by_hand():
    # x = 1, 2, 3, 4: mean 2.5, s = √(5/3), t_{0.975, 3} = 3.182446…
    m, lo, hi = mean_ci95([1.0, 2.0, 3.0, 4.0])
    half = 3.182446305284263 * math.sqrt(5.0 / 3.0) / 2.0
    assert (
        m == 2.5 and lo == pytest.approx(2.5 - half, rel=1e-12) and hi == pytest.approx(2.5 + half, rel=1e-12)
    )
    one = mean_ci95([7.0])
    assert one.mean == 7.0 and math.isnan(one.lo) and math.isnan(one.hi) and one.n == 1
    with pytest.raises(ValueError, match="x must be finite"):
        mean_ci95([1.0, math.nan])


def test_the_t_interval_covers_the_true_mean_95_percent_of_the_time():
    # 20 000 samples of 5 normal values at once: the coverage is 0.95 within its binomial σ (0.0015).
    rng = np.random.default_rng(24)
    x = rng.normal(3.0, 2.0, (20_000, 5))
    ci = mean_ci95(x, axis=1)
    covered = np.mean((ci.lo <= 3.0) & (ci.hi >= 3.0))
    assert covered == pytest.approx(0.95, abs=4 * math.sqrt(0.95 * 0.05 / 20_000))
    # A normal interval (k = 1.96) on 5 values would undercover: the t's width matters here.
    narrow = np.mean(np.abs(ci.mean - 3.0) <= 1.96 * np.std(x, axis=1, ddof=1) / math.sqrt(5))
    assert narrow < 0.9


def test_sigma_interval_is_the_chi_square_one_and_covers():
    # The figure: γ 1.24″ from 5 launches (4 dof), the paper's 1.9″ inside 0.74–3.57″.
    iv = sigma_ci95(1.24, 4)
    assert (iv.lo, iv.hi) == pytest.approx((0.743, 3.563), abs=1e-3)
    assert iv.contains(1.9) and not iv.contains(0.7) and not iv.contains(3.6)
    assert iv.lo == pytest.approx(1.24 * math.sqrt(4 / stats.chi2.ppf(0.975, 4)), rel=1e-12)
    # Coverage: σ̂ of 6 normal values (5 dof), 20 000 times.
    rng = np.random.default_rng(25)
    s = np.std(rng.normal(0.0, 1.5, (20_000, 6)), axis=1, ddof=1)
    lo_f, hi_f = sigma_ci95(1.0, 5)  # the interval scales with σ̂
    covered = np.mean((s * lo_f <= 1.5) & (s * hi_f >= 1.5))
    assert covered == pytest.approx(0.95, abs=4 * math.sqrt(0.95 * 0.05 / 20_000))
    with pytest.raises(ValueError, match="dof must be"):
        sigma_ci95(1.0, 0)


def test_paired_comparison_against_scipy_and_by_hand():
    rng = np.random.default_rng(3)
    a = rng.normal(0.0, 1.0, 40) ** 2
    b = rng.normal(0.0, 1.3, 40) ** 2
    pc = paired_comparison(a, b)
    d = a - b
    assert pc.mean_difference == pytest.approx(d.mean(), rel=1e-12) and pc.n == 40
    half = stats.t.ppf(0.975, 39) * d.std(ddof=1) / math.sqrt(40)
    assert (pc.lo, pc.hi) == pytest.approx((d.mean() - half, d.mean() + half), rel=1e-12)
    assert pc.p_value == pytest.approx(stats.wilcoxon(d).pvalue, rel=1e-12)
    # A clearly better method: b's errors twice a's on every frame.
    strong = paired_comparison(a, 4.0 * a + 1e-3)
    assert strong.significant and strong.p_value < 1e-6 and strong.hi < 0
    assert json.loads(json.dumps(strong.to_json()))["ci95"] == [strong.lo, strong.hi]


def test_identical_methods_differ_by_exactly_zero_without_warning():
    # filterwarnings = error: a warning would fail this test.
    se = np.array([0.1, 0.4, 0.0, 2.0])
    pc = paired_comparison(se, se.copy())
    assert (pc.mean_difference, pc.lo, pc.hi, pc.p_value, pc.significant) == (0.0, 0.0, 0.0, 1.0, False)
    one = paired_comparison([0.2], [0.1])  # a single frame: nothing significant
    assert one.p_value == 1.0 and not one.significant and one.mean_difference == pytest.approx(0.1)
    with pytest.raises(ValueError, match="same frames"):
        paired_comparison([1.0, 2.0], [1.0])


def test_pull_rms():
    assert pull_rms([0.3, -0.4], [0.1, 0.2]) == pytest.approx(math.sqrt((9 + 4) / 2))
    # Frames without a σ (NaN) or with a failed centroid are left out; none at all: NaN.
    assert pull_rms([1.0, math.nan, 2.0], [1.0, 1.0, math.nan]) == 1.0
    assert math.isnan(pull_rms([1.0], [math.nan]))
    rng = np.random.default_rng(5)
    s = rng.uniform(0.5, 2.0, 50_000)
    assert pull_rms(rng.normal(0.0, s), s) == pytest.approx(1.0, abs=0.01)  # honest σ's


def test_gum_example_g41():
    # JCGM 100 §G.4.1, example: Y = b·X1·X2·X3, relative u 0.25 %, 0.57 %, 0.82 % from 10, 5 and 15
    # observations: u_c/y = 1.03 %, ν_eff = 19.0, t_95(19) = 2.09, U_95 = 2.2 %.
    parts = [Contribution("X1", 0.25, 1.0, 9, "A"), Contribution("X2", 0.57, 1.0, 4, "A"),
             Contribution("X3", 0.82, 1.0, 14, "A")]  # fmt: skip
    r = expanded(1.0, parts)
    assert r.u == pytest.approx(1.03, abs=0.005)
    assert welch_satterthwaite(parts) == pytest.approx(19.0, abs=0.05)
    expanded_u = r.U
    assert r.k == pytest.approx(2.09, abs=0.005) and expanded_u == pytest.approx(2.2, abs=0.05)


def test_gum_example_h1_end_gauge():
    # JCGM 100 §H.1 (end-gauge calibration), table H.1, contributions c_i·u_i in nm with their ν:
    # u(l_s) 25 (18), u(d) 9.7 (25.6), u(α_s), u(θ) with c = 0 (∞), u(δα) 2.9 (50), u(δθ) 16.6 (2):
    # u_c = 32 nm, ν_eff = 16 (GUM truncates 16.7), U_99 = t_99(16)·u_c = 2.92 × 32 = 93 nm.
    parts = [Contribution("l_s", 25.0, 1.0, 18), Contribution("d", 9.7, 1.0, 25.6),
             Contribution("alpha_s", 1.2e-6, 0.0), Contribution("theta", 0.41, 0.0),
             Contribution("delta_alpha", 0.58e-6, 2.9 / 0.58e-6, 50),
             Contribution("delta_theta", 0.029, -16.6 / 0.029, 2)]  # fmt: skip
    assert combined_uncertainty(parts) == pytest.approx(32.0, abs=0.5)
    nu = welch_satterthwaite(parts)
    assert math.floor(nu) == 16
    assert coverage_factor(math.floor(nu), 0.99) == pytest.approx(2.92, abs=0.005)
    assert coverage_factor(math.floor(nu), 0.99) * combined_uncertainty(parts) == pytest.approx(93.0, abs=1.0)
    # u(d) itself: u(d̄) 5.8 (24), u(d1) 3.9 (5), u(d2) 6.7 (8) give 9.7 nm and ν 25.6 (to rounding).
    d = [
        Contribution("d_mean", 5.8, 1.0, 24),
        Contribution("d1", 3.9, 1.0, 5),
        Contribution("d2", 6.7, 1.0, 8),
    ]
    assert combined_uncertainty(d) == pytest.approx(9.7, abs=0.05)
    assert welch_satterthwaite(d) == pytest.approx(25.6, abs=0.5)


def test_type_b_only_has_infinite_dof_and_k_196():
    r = expanded(61.4, [Contribution("passport", 2.0, 1.0), Contribution("bore", 1.5, -1.0)])
    assert r.u == pytest.approx(2.5) and math.isinf(r.dof)
    expanded_u = r.U
    assert r.k == pytest.approx(1.959964, abs=1e-6) and expanded_u == pytest.approx(r.k * 2.5)
    j = json.loads(json.dumps(r.to_json()))
    assert j == {"value": 61.4, "u": 2.5, "U": r.U, "k": r.k, "dof": None}
    # One Type-A part with finite dof: ν_eff is that part's ν scaled by (u_c / c·u)⁴.
    mixed = expanded(0.0, [Contribution("scatter", 1.0, 1.0, 4, "A"), Contribution("passport", 1.0)])
    assert mixed.dof == pytest.approx(4 * 2.0**2) and mixed.k == pytest.approx(stats.t.ppf(0.975, 16))
    with pytest.raises(ValueError, match="passport: u must be"):
        Contribution("passport", -1.0)
    with pytest.raises(ValueError, match="at least one source"):
        expanded(0.0, [])


@pytest.mark.parametrize(("k", "n"), [(8, 8), (139, 150), (0, 5), (3, 10)])
def test_wilson_interval_is_scipys(k, n):
    """The coverage benchmarks' interval against scipy's own Wilson interval (an independent code)."""
    from scipy.stats import binomtest

    from avubench.bench.statistics import wilson_interval

    ref = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson_interval(k, n) == pytest.approx((ref.low, ref.high), abs=1e-12)
    with pytest.raises(ValueError):
        wilson_interval(n + 1, n)
