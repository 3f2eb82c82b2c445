"""Two truths per frame (issue 24): the chief ray's spot and the centre of the frame's noise-free
light, in every frame's record and the dataset manifest; their difference is the return's shift."""

from __future__ import annotations

import json
import math

import pyarrow.parquet as pq
import pytest

from avubench.bench.config import load_bench
from avubench.bench.studies.dataset import plan_frames, run_dataset
from avubench.bench.studies.dataset_reader import load_dataset
from avubench.scenes.render import light_centre_px


def test_light_minus_spot_is_the_return_shift_on_a_vignetted_frame(tmp_path, dask_scheduler):
    # One frame on the lit field's rim (under 30 % of the beam back), where the clipping moves the
    # light's centre by a few tenths of a pixel off the chief ray (the manifest's return_shift_*).
    bench = load_bench(overrides=["render.spp=1369"])
    run_dataset(bench, tmp_path, plan_frames(bench, 1, "edge", seed=2), scheduler=dask_scheduler)
    columns = pq.read_table(tmp_path / "manifest.parquet").column_names
    assert {"light_x_px", "light_y_px", "spot_x_px", "spot_y_px"} <= set(columns)
    ds = load_dataset(tmp_path)
    t = ds.truth(0)
    shift = (t["return_shift_x_px"], t["return_shift_y_px"])
    assert math.hypot(*shift) > 0.1
    (lx, ly), (sx, sy) = ds.light_px(0), ds.spot_px(0)
    # The prediction is the clipping of the reticle centre's beam (scenes.lit.vignetting_shift_px);
    # the render's light comes from the whole 30 µm reticle, clipped point by point, and here at the
    # rim the two differ by about a tenth of the shift (0.376 against 0.339 px in y on this frame;
    # 0.367 at 4 × the samples, so not the render's noise): the prediction's own error.
    tol = 0.15 * math.hypot(*shift)
    assert lx - sx == pytest.approx(shift[0], abs=tol) and ly - sy == pytest.approx(shift[1], abs=tol)
    # The same figure in the frame's own record and from its irradiance frame (float32 on disk).
    record = json.loads((tmp_path / t["record_json_path"]).read_text())
    assert (record["truth"]["light_x_px"], record["truth"]["light_y_px"]) == (lx, ly)
    assert (record["render"]["centroid_x_px"], record["render"]["centroid_y_px"]) == (lx, ly)
    assert light_centre_px(ds.image(0, "irradiance")) == pytest.approx((lx, ly), abs=1e-9)
