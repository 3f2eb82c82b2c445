"""The centroid sweep: the S-curve it measures against FIELD.md's figures."""

from __future__ import annotations

import pytest

from avubench.pipeline.evaluate import evaluate


def test_noise_free_centre_of_mass_s_curve_matches_field_md():
    # FIELD.md: max over phase of the noise-free centre-of-mass bias, wide window.
    phases = [k / 40 for k in range(21)]
    rows = evaluate([0.5, 0.6, 0.7], [1e4], phases, 0.0, 0.0, trials=0, methods=["com"])
    worst = {
        s: max(abs(r["noise_free_bias_px"]) for r in rows if r["sigma_px"] == s) for s in (0.5, 0.6, 0.7)
    }
    assert worst[0.5] == pytest.approx(2.3e-3, rel=0.1)
    assert worst[0.6] == pytest.approx(2.6e-4, rel=0.15)
    assert worst[0.7] == pytest.approx(2e-5, rel=0.25)
