"""The campaign and comparison reports open in headless Chromium (Debian's), with their plots drawn.

`.ci/run` installs Chromium where it can (README); without it the test is skipped.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess

import numpy as np
import pytest

from avubench.bench.output.files import write_text
from avubench.bench.studies.campaign import CampaignResult
from avubench.bench.studies.compare import CompareResult
from avubench.bench.studies.launch import launch_statistics
from avubench.bench.studies.legacy import ErrorStatistics, StandResult

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _rows():
    rng = np.random.default_rng(1)
    rows = []
    for launch in range(3):
        for frame in range(12):
            r = {"launch": launch, "segment": frame // 4, "frame": frame % 4}
            for ang, truth in (("alpha", 60.0), ("gamma", -40.0)):
                r[f"true_{ang}_arcsec"] = truth
                for solver in ("paper", "exact"):
                    v = truth + rng.normal(0.0, 1.0)
                    r[f"{solver}_{ang}_arcsec"], r[f"{solver}_{ang}_error_arcsec"] = v, v - truth
            rows.append(r)
    return rows


def _screenshot(tmp_path, page):
    import cv2

    shot = tmp_path / f"{page.stem}.png"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--hide-scrollbars", "--window-size=1100,6000",
           f"--screenshot={shot}", page.resolve().as_uri()]  # fmt: skip
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    img = cv2.imread(str(shot))
    assert img is not None and img.shape[:2] == (6000, 1100)
    return img


def _colour(img, bgr):
    """Pixels of matplotlib's colour ``bgr`` that the browser drew."""
    return int(np.all(np.abs(img.astype(int) - bgr) < 40, axis=2).sum())


BLUE, ORANGE = (180, 119, 31), (14, 127, 255)  # matplotlib's first two colours, BGR


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
def test_report_renders_with_its_plots_in_headless_chromium(tmp_path, tiny_budget):
    rows = _rows()
    plain = CampaignResult(launch_statistics(rows, 1.0), tuple(rows), None, "test", 75)
    without = _screenshot(tmp_path, write_text(tmp_path / "plain.html", plain.report_html()))
    report = write_text(
        tmp_path / "report.html", dataclasses.replace(plain, budget=tiny_budget).report_html()
    )
    img = _screenshot(tmp_path, report)
    assert _colour(img, BLUE) > 500 and _colour(img, ORANGE) > 500
    # The budget's bar plot adds drawn bars of both colours below the campaign's plots.
    assert _colour(img, BLUE) > _colour(without, BLUE) + 2000
    assert _colour(img, ORANGE) > _colour(without, ORANGE) + 2000


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
def test_comparison_renders_both_methods_side_by_side(tmp_path):
    rows = _rows()
    rng = np.random.default_rng(2)
    stand = [
        {f"{a}_error_arcsec": float(rng.normal(0, 15)) for a in ("alpha", "gamma", "beta")} for _ in range(8)
    ]
    err = ErrorStatistics(1.0, 0.1, 2.0, 2.5)
    report = CompareResult(
        launches=3,
        errors={"alpha": err, "gamma": err},
        errors_paper_solver={"alpha": err, "gamma": err},
        statistics=launch_statistics(rows, 1.0),
        stand=StandResult(8, tuple(stand), {"alpha": err, "gamma": err, "beta": err}),
        ue_arcsec=1.0,
        machine="test",
        rows=tuple(rows),
    )
    img = _screenshot(tmp_path, write_text(tmp_path / "compare.html", report.report_html()))
    # Autocollimation's violins in blue, the legacy stand's in orange, both drawn (60 % opaque on white).
    blend = [tuple(round(0.6 * c + 0.4 * 255) for c in col) for col in (BLUE, ORANGE)]
    assert _colour(img, blend[0]) > 500 and _colour(img, blend[1]) > 500
