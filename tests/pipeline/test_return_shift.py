"""The optics' shift corrected in the solver (issue 24): the light's centre, moved off the chief
ray by the return's geometry, solved with the predicted shift taken off."""

from __future__ import annotations

import math

import pytest

from avubench.bench.config import load_bench
from avubench.optics.forward import predict_spot
from avubench.optics.returns import vignetting_shift_px
from avubench.optics.units import ARCSEC
from avubench.pipeline.solve import predicted_return_shift_px, solve_spot


def _errors(sol, name="exact"):
    s = sol.solutions[name]
    return s.alpha_error_arcsec, s.gamma_error_arcsec


@pytest.mark.parametrize(("d_phi", "d_psi"), [(1000.0, 0.0), (0.0, 1000.0), (700.0, -700.0)])
def test_at_1000_arcsec_off_design_the_correction_leaves_the_predictions_own_error(d_phi, d_psi):
    bench = load_bench(overrides=["mounting.alpha_arcsec=40", "mounting.gamma_arcsec=-25"])
    g = bench.gimbal_angles().offset(d_phi * ARCSEC, d_psi * ARCSEC, 0.0)
    inst = bench.instrument(g)
    chief = predict_spot(inst.geometry, g, inst.camera, inst.reticle_m).spot_px
    # The input: the analytic spot moved as the light is, by the true mounting's clipping on a fine
    # grid (the render's light follows it, tests/scenes/test_reticle_plane.py); the correction
    # predicts it from the nominal mounting, on the default grid.
    sx, sy = vignetting_shift_px(inst, g, n_grid=801)
    spot = (chief[0] + sx, chief[1] + sy)
    px, py = predicted_return_shift_px(inst, g)
    assert 0.03 < math.hypot(sx, sy) < 0.2  # the 0.06 px at 1000″
    plain = solve_spot(inst, spot, gimbal=g)
    fixed = solve_spot(inst, spot, gimbal=g, correct_return_shift=True)
    assert plain.return_shift_px is None and fixed.return_shift_px == (px, py)
    assert fixed.spot_px == spot and fixed.to_dict()["return_shift_x_px"] == px
    # Uncorrected: the shift costs its 26.8″ per px in α, γ.
    cost = math.hypot(*_errors(plain))
    assert cost == pytest.approx(26.8 * math.hypot(sx, sy), rel=0.1)
    # Corrected: what is left is the prediction's own error (sx − px, sy − py) through the solver,
    # exactly the solution of the chief ray moved by it, and a small part of the uncorrected cost.
    residual = (sx - px, sy - py)
    exact = solve_spot(inst, (chief[0] + residual[0], chief[1] + residual[1]), gimbal=g)
    for name in ("exact", "paper"):
        assert _errors(fixed, name) == pytest.approx(_errors(exact, name), abs=1e-9)
    left = math.hypot(*_errors(fixed))
    assert left == pytest.approx(26.8 * math.hypot(*residual), rel=0.1, abs=1e-3)
    # What the nominal mounting and the coarser grid leave is a small part of the shift (5–6 % here).
    assert left < 0.1 * cost, (left, cost)


def test_no_shift_at_the_design_attitude_of_a_focused_bench_and_none_predicted_where_dark():
    bench = load_bench(overrides=["effects.defocus=false"])
    inst = bench.instrument()
    spot = predict_spot(inst.geometry, inst.gimbal, inst.camera, inst.reticle_m).spot_px
    assert predicted_return_shift_px(inst) == (0.0, 0.0)
    assert _errors(solve_spot(inst, spot, correct_return_shift=True)) == _errors(solve_spot(inst, spot))
    far = load_bench().gimbal_angles().offset(5 * 3600 * ARCSEC, 0.0, 0.0)  # 5° off: nothing comes back
    with pytest.raises(ValueError, match="none of the beam comes back"):
        solve_spot(load_bench().instrument(far), spot, gimbal=far, correct_return_shift=True)


def test_measure_flags_a_frame_whose_shift_cannot_be_predicted_and_solves_it_without_the_correction():
    import numpy as np

    from avubench.pipeline.measure import measure
    from avubench.pipeline.solve import UnpredictableShiftError

    far = load_bench().gimbal_angles().offset(5 * 3600 * ARCSEC, 0.0, 0.0)  # 5° off: nothing comes back
    inst = load_bench(overrides=["sensor_models.adc=false"]).instrument(far)
    yy, xx = np.mgrid[0:1024, 0:1024]
    frame = 100.0 + 5e4 * np.exp(-((xx - 500.3) ** 2 + (yy - 480.6) ** 2) / (2 * 1.5**2))
    m = measure(frame, inst, "com", (500.0, 481.0), correct_return_shift=True)
    assert "return_shift_unpredictable" in m.flags and m.solution is None and m.centroid is not None
    plain = measure(frame, inst, "com", (500.0, 481.0))
    assert "return_shift_unpredictable" not in plain.flags and plain.solution is not None
    assert issubclass(
        UnpredictableShiftError, ValueError
    )  # callers of solve_spot catching ValueError still do
