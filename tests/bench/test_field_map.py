"""``avubench field-map``: the objective's shifts over the CCD, in px and as α, γ (issue 26)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies.field_map import field_map_report, spot_jacobian_arcsec_per_px
from avubench.optics.lens.field_map import field_map
from avubench.optics.units import ARCSEC

SHIPPED = "benches/star-camera-real-objective.toml"


def test_the_map_is_the_lens_layers_over_the_benchs_ccd():
    bench = load_bench(SHIPPED)
    rep = field_map_report(bench, n=3, n_pupil=16)
    inst = bench.instrument()
    p = inst.camera.pixel_pitch_m
    ref = field_map(inst.objective, 650.0, pixel_pitch_m=p, half_width_m=511.5 * p, half_height_m=511.5 * p,
                    n=3, defocus_m=25e-6, n_pupil=16)  # fmt: skip
    assert np.array_equal(rep.map.chief_dx_px, ref.chief_dx_px) and np.array_equal(
        rep.map.light_dy_px, ref.light_dy_px
    )
    # Barrel distortion: at the corners the chief ray lands nearer the axis than the paraxial image.
    corner = rep.rows()[0]
    assert np.allclose(corner[:2], -511.5, rtol=1e-12) and corner[2] > 0.5 and corner[3] > 0.5
    # The α, γ columns are J times the px columns.
    J = np.asarray(rep.jacobian_arcsec_per_px)
    assert np.allclose(corner[7:9], J @ corner[4:6], rtol=1e-12) and np.allclose(
        corner[9:11], J @ corner[2:4]
    )


def test_the_jacobian_is_half_a_pixels_angle_per_pixel():
    # A spot shift of one pixel is the return turned by p/(f + δ): the mirror normal by half that,
    # shared between α and γ by the nominal mounting's rotation about the line of sight (β = 0 here).
    bench = load_bench(SHIPPED)
    J = spot_jacobian_arcsec_per_px(bench)
    half_pixel = 0.5 * bench.camera_model().pixel_angle_rad / ARCSEC
    assert np.allclose(np.abs(np.linalg.det(J)), half_pixel**2, rtol=0.01)
    assert all(math.hypot(*col) == pytest.approx(half_pixel, rel=0.01) for col in J.T)


def test_the_command_writes_its_files_and_refuses_the_thin_lens(tmp_path, capsys):
    assert main(["field-map", SHIPPED, "--out", str(tmp_path / "m"), "--grid", "2", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert {f.name for f in (tmp_path / "m").iterdir()} >= {
        "field_map.json",
        "field_map.png",
        "field_map.html",
    }
    saved = json.loads((tmp_path / "m" / "field_map.json").read_text(encoding="utf-8"))
    assert saved == printed and len(saved["rows"]) == 4 and saved["lens"].startswith("Double Gauss")
    assert main(["field-map", "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err.strip()
    assert 'camera.objective is "thin"' in err and "\n" not in err
    assert main(["field-map", SHIPPED, "--out", str(tmp_path / "g"), "--grid", "0"]) == 2
    assert "--grid must be between 1 and 41; got 0" in capsys.readouterr().err
