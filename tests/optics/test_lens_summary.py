"""What ``lens show`` and ``field-map`` get from the library: the summary's tables, the field map."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.optics.lens.field_map import FIELD_MAP_COLUMNS, field_map
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import PRESCRIPTION_COLUMNS, load_lens
from avubench.optics.lens.spot import spot
from avubench.optics.lens.summary import describe


def test_the_summary_tables_the_prescription_and_the_paraxial_figures():
    s = describe("double-gauss-50", 587.5618)
    (t1, c1, r1), (t2, _, r2) = s.tables()
    assert "prescription" in t1 and c1 == PRESCRIPTION_COLUMNS and len(r1) == 11
    assert r1[5][-1] == "stop" and r1[0][3] == "S-BAH10" and r1[0][1] == pytest.approx(29.2689)
    figures = {q: v for q, v, _ in r2}
    assert "587.562 nm" in t2
    assert figures["effective focal length (EFL)"] == pytest.approx(50.0, abs=1e-3)
    assert figures["f-number"] == pytest.approx(2.0, abs=1e-4)
    assert len(s.figure().axes) == 1


def test_the_field_map_is_point_symmetric_zero_at_the_centre_and_agrees_with_the_spot():
    lens = load_lens("cooke-triplet-50")
    pitch, half = 13e-6, 512 * 13e-6
    m = field_map(lens, 650.0, pixel_pitch_m=pitch, half_width_m=half, half_height_m=half, n=3,
                  defocus_m=25e-6, n_pupil=24)  # fmt: skip
    assert len(m.rows()) == 9 and len(m.rows()[0]) == len(FIELD_MAP_COLUMNS)
    for a in (m.chief_dx_px, m.chief_dy_px, m.light_dx_px, m.light_dy_px):
        assert abs(a[1, 1]) < 1e-9
        assert np.allclose(a, -a[::-1, ::-1], atol=1e-9)  # a rotationally symmetric lens
    assert m.x_px[2, 2] == pytest.approx(512.0) and m.y_px[0, 1] == pytest.approx(-512.0)
    efl = paraxial_figures(lens, 650.0).efl_m
    s = spot(lens, (half / efl, half / efl), 650.0, n_pupil=24, defocus_m=25e-6)
    assert m.chief_dx_px[2, 2] == pytest.approx((s.chief_m[0] - s.paraxial_m[0]) / pitch, abs=1e-9)
    assert m.light_dy_px[2, 2] == pytest.approx((s.centre_of_light_m[1] - s.chief_m[1]) / pitch, abs=1e-9)
    assert m.vignetted[2, 2] == s.vignetted > m.vignetted[1, 1]
    with pytest.raises(ValueError, match="field_map: n must be ≥ 1"):
        field_map(lens, 650.0, pixel_pitch_m=pitch, half_width_m=half, half_height_m=half, n=0)
