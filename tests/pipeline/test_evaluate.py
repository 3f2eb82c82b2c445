"""``avubench centroid-eval``: its table, CSV and plots, and the S-curve it measures."""

from __future__ import annotations

import csv
import json

import pytest

from avubench.bench.cli import main
from avubench.pipeline.evaluate import COLUMNS, evaluate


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


def test_centroid_eval_writes_csv_json_and_plots(tmp_path, capsys):
    argv = ["centroid-eval", "--out", str(tmp_path), "--trials", "4", "--sigmas", "1.0",
            "--signals", "1000", "10000", "--phases", "3", "--methods", "com", "mle", "--json"]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["methods"]) == {"com", "mle"}
    with open(tmp_path / "centroid_eval.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 2 * 3 and tuple(rows[0]) == COLUMNS
    for name in ("centroid_s_curve.png", "centroid_rms_over_crb.png", "centroid_eval.json"):
        assert (tmp_path / name).stat().st_size > 1000 or name.endswith(".json")
    assert main(["centroid-eval", "--out", str(tmp_path), "--trials", "0"]) == 2
