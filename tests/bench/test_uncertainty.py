"""The result α̂, γ̂ ± U (issue 25): Type A from the launch means, Type B from the bench through the
sensitivities, combined by GUM; checked by hand and by a Monte Carlo of the model it assumes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from avubench.bench.config import load_bench
from avubench.bench.studies.budget import sensitivities
from avubench.bench.studies.uncertainty import mounting_result, type_b_inputs, uncertainty_json


def _rows(means_alpha, means_gamma, frames=3, solver="exact"):
    """Rows of launches whose frames scatter about the given launch means (zero-mean offsets)."""
    offsets = np.linspace(-1.0, 1.0, frames)
    return [
        {"launch": k, f"{solver}_alpha_arcsec": a + o, f"{solver}_gamma_arcsec": g - o}
        for k, (a, g) in enumerate(zip(means_alpha, means_gamma, strict=True))
        for o in offsets
    ]


@pytest.fixture(scope="module")
def bench():
    return load_bench()


@pytest.fixture(scope="module")
def jac(bench):
    return sensitivities(bench)


def test_type_a_is_the_launch_means_scatter_and_type_b_the_bench_through_its_sensitivities(bench, jac):
    a, g = [60.5, 59.0, 61.0, 60.1, 59.4], [-40.2, -39.1, -41.0, -40.0, -39.7]
    r = mounting_result(_rows(a, g), bench, "exact", jac)
    assert r.launches == 5 and r.values_arcsec == pytest.approx((np.mean(a), np.mean(g)), abs=1e-12)
    ua = np.std(a, ddof=1) / math.sqrt(5)
    (row_a,) = [x for x in r.budget if x.type == "A" and x.sensitivity_alpha == 1.0]
    assert row_a.u == pytest.approx(ua, rel=1e-12) and row_a.dof == 4
    # The passport's A_KE goes one to one into α (METHOD.md: the solver believes the passport).
    passport = next(x for x in r.budget if x.source == "mirror passport A_KE")
    assert passport.u == bench.campaign.passport_sigma_arcsec == 2.0
    assert passport.sensitivity_alpha == pytest.approx(1.0, abs=1e-6)
    # By hand: u_c, ν_eff (only Type A has finite ν), k = t_{0.975, ν_eff}, U = k·u_c.
    parts = [(x.sensitivity_alpha * x.u, x.dof) for x in r.budget]
    uc = math.sqrt(sum(c**2 for c, _ in parts))
    nu = uc**4 / (ua**4 / 4)
    assert r.alpha.u == pytest.approx(uc, rel=1e-12) and r.alpha.dof == pytest.approx(nu, rel=1e-12)
    assert r.alpha.k == pytest.approx(stats.t.ppf(0.975, nu), rel=1e-12)
    assert pytest.approx(r.alpha.k * uc, rel=1e-12) == r.alpha.U
    # The JSON the issue names.
    out = uncertainty_json({"exact": r, "paper": r})
    assert set(out["result"]["alpha_arcsec"]) == {"value", "u", "U", "k", "dof"}
    assert set(out["uncertainty_budget"][0]) == {
        "source", "type", "u", "unit", "sensitivity_alpha", "sensitivity_gamma",
        "contribution_alpha_arcsec", "contribution_gamma_arcsec", "dof",
    }  # fmt: skip


def test_the_sensor_scale_and_harmonic_take_the_reading_and_the_random_phase(bench, jac):
    b = bench.with_values({"campaign.sensor_scale_ppm": 10.0, "campaign.sensor_harmonic_arcsec": 3.0})
    inputs = {s: u for s, _, u in type_b_inputs(b)}
    phi = abs(b.gimbal_angles().phi) * 180 / math.pi * 3600
    assert inputs["angle-sensor scale, φ"] == pytest.approx(10e-6 * phi, rel=1e-12)
    # a·sin(nθ + p) with p uniform: its σ is a/√2 (a Monte Carlo of the draw says the same)
    rng = np.random.default_rng(1)
    draws = rng.normal(0, 3.0, 200_000) * np.sin(rng.uniform(0, 2 * np.pi, 200_000))
    assert inputs["angle-sensor harmonic, φ"] == pytest.approx(np.std(draws), rel=0.01)


def test_one_launch_gives_no_uncertainty_and_says_why(bench, jac):
    r = mounting_result(_rows([60.0], [-40.0]), bench, "exact", jac)
    assert r.alpha is None and "Type A" in r.note
    assert r.to_json()["alpha_arcsec"] == {"value": 60.0, "u": None, "U": None, "k": None, "dof": None}
    # The protocol's sentence gives the values and why there is no U.
    assert r.statement() == f"α̂ = 60.000″, γ̂ = -40.000″: no U: {r.note}, exact solver, 1 launch"


def test_the_result_in_one_sentence_names_u_k_and_the_coverage(bench, jac):
    r = mounting_result(_rows([60.5, 59.0, 61.0], [-40.2, -39.1, -41.0]), bench, "exact", jac)
    a, g = r.alpha, r.gamma
    assert r.statement() == (
        f"α̂ = {a.value:.3f}″ ± {a.U:.3f}″ (k = {a.k:.2f}), γ̂ = {g.value:.3f}″ ± {g.U:.3f}″ (k = {g.k:.2f}):"
        " U = k·u_c at 95 % coverage (GUM), exact solver, 3 launches"
    )


def test_the_interval_covers_the_truth_95_percent_of_the_time_in_the_model_it_assumes(bench, jac):
    # JCGM 101 in miniature: instruments whose fixed errors are drawn with the bench's σ (through
    # the sensitivities) and whose launches scatter; the truth (0) lies within ±U in ~95 % of them.
    rng = np.random.default_rng(20261216)
    budget = mounting_result(_rows([0, 1], [0, 1]), bench, "exact", jac).budget
    b_parts = [x.sensitivity_alpha * x.u for x in budget if x.type == "B"]
    hits, trials, launches, sigma = 0, 1500, 4, 1.5
    for _ in range(trials):
        fixed = sum(c * rng.normal() for c in b_parts)
        means = fixed + rng.normal(0.0, sigma, launches)
        r = mounting_result(_rows(list(means), list(means)), bench, "exact", jac)
        hits += abs(r.alpha.value) <= r.alpha.U
    coverage = hits / trials
    assert 0.93 <= coverage <= 0.97, coverage  # 95 % ± 3.5 binomial σ at 1500 trials


def test_the_guarded_rule_passes_fails_and_is_conditional_by_u_and_simple_judges_the_value(bench, jac):
    import dataclasses

    from avubench.bench.studies.acceptance import judge
    from avubench.bench.studies.launch import launch_statistics

    rows = []
    for r in _rows([10.2, 9.8, 10.1, 9.9], [-0.1, 0.1, 0.0, 0.05]):
        for a in ("alpha", "gamma"):
            r[f"paper_{a}_arcsec"] = r[f"exact_{a}_arcsec"]
            r[f"paper_{a}_error_arcsec"] = r[f"exact_{a}_error_arcsec"] = 0.0
        rows.append(r | {"segment": 0})
    stats, good = launch_statistics(rows, 1.0), {k: 3 for k in range(4)}
    result = mounting_result(rows, bench, "exact", jac)
    U = result.alpha.U
    assert 3.0 < U < 8.0  # the bench's passport (2″) and more
    acc = dataclasses.replace(
        bench.acceptance, min_good_frames=3, within_sigma_limit_arcsec=10.0, between_sigma_limit_arcsec=10.0
    )

    def verdict(rule, tol):
        a = dataclasses.replace(
            acc, decision_rule=rule, alpha_tolerance_arcsec=tol, gamma_tolerance_arcsec=100.0
        )
        return judge(stats, good, a, result)

    off = abs(result.values_arcsec[0])  # the reference is 0
    assert verdict("simple", off + 0.5 * U).verdict == "pass"  # within: simple passes whatever U is
    assert verdict("guarded", off + 1.01 * U).verdict == "pass"
    v = verdict("guarded", off + 0.5 * U)
    assert v.verdict == "conditional" and "conditional" in v.reasons[0] and v.decision_rule == "guarded"
    assert v.to_json()["decision_rule"] == "guarded"
    # |α̂| − U > tolerance: fails even with U. (The launch means fail the simple check as well.)
    assert verdict("guarded", 0.99 * (off - U)).verdict == "fail"
    # No U (one launch): the guarded rule cannot decide.
    one = mounting_result(rows[:3], bench, "exact", jac)
    a = dataclasses.replace(acc, decision_rule="guarded", alpha_tolerance_arcsec=off + 5)
    assert judge(launch_statistics(rows[:3], 1.0), {0: 3}, a, one).verdict == "conditional"
