"""``[pipeline] correct_return_shift`` and ``--correct-return-shift`` (issue 24): the bench key, the
flag of ``solve``, ``campaign``, ``replay`` and ``budget``, and the pipeline taking the predicted
return shift off before it solves."""

from __future__ import annotations

import json
import math

import pytest

from avubench.bench.cli import _parser as cli_parser
from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.optics.forward import predict_spot
from avubench.pipeline.solve import predicted_return_shift_px

OFF = "gimbal.offset_phi_arcsec=1000"


def test_the_key_is_off_by_default_and_the_flag_sets_it():
    assert load_bench().pipeline.correct_return_shift is False
    needs = {"solve": ["--spot", "1", "2"], "campaign": ["--launches", "2", "--out", "D"],
             "replay": ["FOLDER", "--out", "D"], "budget": ["--out", "D"]}  # fmt: skip
    for command, extra in needs.items():
        args = cli_parser().parse_args([command, *extra, "--set", OFF, "--correct-return-shift"])
        assert args.overrides == [OFF, "pipeline.correct_return_shift=true"], command
        assert load_bench(None, args.overrides).pipeline.correct_return_shift is True


def test_solve_takes_the_predicted_shift_off_a_spot_off_the_chief_ray(capsys):
    # A spot where the light would be: the chief ray moved by the shift the geometry predicts.
    bench = load_bench(overrides=[OFF])
    inst = bench.instrument()
    chief = predict_spot(inst.geometry, inst.gimbal, inst.camera, inst.reticle_m).spot_px
    px, py = predicted_return_shift_px(inst)
    assert math.hypot(px, py) > 0.02
    spot = [repr(chief[0] + px), repr(chief[1] + py)]
    out = {}
    for flag in ([], ["--correct-return-shift"]):
        assert main(["solve", "--spot", *spot, "--set", OFF, *flag, "--json"]) == 0
        out[bool(flag)] = json.loads(capsys.readouterr().out)
    plain, fixed = (out[k]["solutions"]["exact"] for k in (False, True))
    assert "return_shift_x_px" not in out[False]
    assert out[True]["return_shift_x_px"] == pytest.approx(px, abs=1e-12)
    # As measured, the shift costs ~26.8″ per px; taken off, the chief ray's α, γ are exact.
    assert math.hypot(plain["alpha_error_arcsec"], plain["gamma_error_arcsec"]) > 0.5
    assert abs(fixed["alpha_error_arcsec"]) < 1e-6 and abs(fixed["gamma_error_arcsec"]) < 1e-6


def test_bench_show_lists_the_key(capsys):
    assert main(["bench", "show", "--json"]) == 0
    pipeline = json.loads(capsys.readouterr().out)["pipeline"]
    assert pipeline == {"correct_return_shift": False, "flat_field": "none"}
