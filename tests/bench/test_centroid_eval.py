"""``avubench centroid-eval``: its table, CSV, JSON and plots."""

from __future__ import annotations

import csv
import json

import cv2
import pytest

from avubench.bench.cli import main
from avubench.pipeline.evaluate import COLUMNS


def test_centroid_eval_writes_csv_json_and_plots(tmp_path, capsys):
    argv = ["centroid-eval", "--out", str(tmp_path), "--trials", "4", "--sigmas", "1.0",
            "--signals", "1000", "10000", "--phases", "3", "--methods", "com", "mle", "--json"]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["methods"]) == {"com", "mle"}
    with open(tmp_path / "centroid_eval.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 2 * 3 and tuple(rows[0]) == COLUMNS
    assert json.loads((tmp_path / "centroid_eval.json").read_text()) == summary
    assert summary["files"] == ["centroid_eval.csv", "centroid_s_curve.png", "centroid_rms_over_crb.png"]
    for name in summary["files"][1:]:
        img = cv2.imread(str(tmp_path / name))  # one σ: a 4.2 × 3.6 in figure at 110 dpi
        assert img is not None and img.shape == (396, 462, 3) and img.std() > 10  # drawn, not blank
    # The summary is the rows': the noise-free centre-of-mass bias at σ = 1 px is FIELD.md's 2.6e-4 px
    # order (this window), the MLE's is nil.
    com = max(abs(float(r["noise_free_bias_px"])) for r in rows if r["method"] == "com")
    assert summary["methods"]["com"]["max_abs_noise_free_bias_px"] == pytest.approx(com)
    assert summary["methods"]["mle"]["max_abs_noise_free_bias_px"] < 1e-6
    assert main(["centroid-eval", "--out", str(tmp_path), "--trials", "0"]) == 2


def test_the_synthetic_sweep_takes_plug_ins(tmp_path, capsys):
    # A plug-in that returns its hint (the synthetic frame's centre pixel) is biased by exactly
    # minus the sub-pixel phase: it sees the frame in its own pixel positions.
    argv = ["centroid-eval", "--out", str(tmp_path), "--trials", "2", "--sigmas", "1.0", "--signals",
            "5000", "--phases", "3", "--methods", "mle", "tests.pipeline.plugin_examples:unbiased",
            "--json"]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["methods"]) == {"mle", "tests.pipeline.plugin_examples:unbiased"}
    with open(tmp_path / "centroid_eval.csv", encoding="utf-8") as f:
        mine = [r for r in csv.DictReader(f) if r["method"] == "tests.pipeline.plugin_examples:unbiased"]
    assert [float(r["noise_free_bias_px"]) for r in mine] == [-float(r["phase_px"]) for r in mine]
