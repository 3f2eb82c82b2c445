"""The campaign report opens in headless Chromium (Debian's), with its plots drawn.

`.ci/run` installs Chromium where it can (README); without it the test is skipped.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from bench.launch import launch_statistics
from bench.report import campaign_report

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


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
def test_report_renders_with_its_plots_in_headless_chromium(tmp_path):
    import cv2

    rows = _rows()
    report = campaign_report(tmp_path / "report.html", launch_statistics(rows, 1.0), rows)
    shot = tmp_path / "shot.png"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--hide-scrollbars", "--window-size=1100,2200",
           f"--screenshot={shot}", report.resolve().as_uri()]  # fmt: skip
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    img = cv2.imread(str(shot))
    assert img is not None and img.shape[:2] == (2200, 1100)
    # matplotlib's first two colours (BGR) drawn by the browser: the plots are there.
    blue = np.all(np.abs(img.astype(int) - (180, 119, 31)) < 40, axis=2).sum()
    orange = np.all(np.abs(img.astype(int) - (14, 127, 255)) < 40, axis=2).sum()
    assert blue > 500 and orange > 500
