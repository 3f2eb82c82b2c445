"""Self-calibration's noise model takes ψ's own angle-sensor noise, as the campaign does (issue 25)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.bench.studies.selfcal import _frame_draws, plan_selfcal, reading_sigma_rad
from avubench.optics.units import ARCSEC

FEW = ["selfcal.frames_per_attitude=200", "campaign.jitter_arcsec=0", "campaign.sensor_quantum_arcsec=0"]


def test_the_weights_and_the_draws_take_sensor_noise_psi():
    shared = load_bench(overrides=FEW)
    own = shared.with_values({"campaign.sensor_noise_psi_arcsec": 4.0})
    assert reading_sigma_rad(shared) == pytest.approx([ARCSEC] * 3)
    assert reading_sigma_rad(own) == pytest.approx([ARCSEC, 4 * ARCSEC, ARCSEC])
    # The frames' readings scatter as the weights say, axis by axis.
    plan = plan_selfcal(own)
    draws = [d for d in _frame_draws(own, plan) if d.segment == plan.attitudes[0].index]
    for axis, sigma in (("phi", 1.0), ("psi", 4.0), ("theta", 1.0)):
        e = np.array([getattr(d.readings, axis) - getattr(d.true_gimbal, axis) for d in draws]) / ARCSEC
        assert np.std(e) == pytest.approx(sigma, rel=0.15), axis  # 200 draws: σ's own error ~5 %
    # Absent, ψ's noise is the shared key's: the same draws as before it had a key of its own.
    before = [d.readings for d in _frame_draws(shared, plan_selfcal(shared))]
    again = [d.readings for d in _frame_draws(shared.with_values({"campaign.sensor_noise_psi_arcsec": 1.0}),
                                              plan_selfcal(shared))]  # fmt: skip
    assert before == again
    assert math.isfinite(plan.attitudes[0].readings.psi)
