"""The Cramér–Rao bound of a frame's true noise-free shape (issue 24: a bound that is a bound),
checked against an independent reference: the scatter of the pipeline's maximum-likelihood fit
over many detector draws of one rendered frame is never below it beyond its own sampling error."""

from __future__ import annotations

import math

import numpy as np

from avubench.bench.config import load_bench
from avubench.bench.studies.score import light_bound
from avubench.pipeline.measure import measure
from avubench.scenes.detector import detect_frame
from avubench.scenes.render import light_centre_px, render_frame

#: A small CCD (the spot's ROI only is traced anyway), enough samples that the bound's 4 × 4 re-render
#: (1369 / 16 per fine pixel) is smooth; the fixed patterns off (the bound leaves them out).
SMALL = ["camera.width_px=64", "camera.height_px=64", "render.spp=1369",
         "sensor_models.prnu=false", "sensor_models.hot_pixels=false"]  # fmt: skip


def test_the_mle_never_scatters_below_the_bound_of_the_frames_light():
    bench = load_bench(overrides=SMALL)
    inst, settings = bench.instrument(), bench.render_settings()
    frame = render_frame(inst, settings)
    bound = np.array(light_bound(inst, settings, None, frame.spots["main"], seed=frame.seed))
    n = 200
    xy = np.array(
        [(c.x, c.y) for c in (measure(detect_frame(inst, frame.irradiance, seed).dn, inst, "mle", solve=False)
                              .centroid for seed in range(n))]
    )  # fmt: skip
    # The RMS error against the frame's light (the truth an unbiased centroid aims at); an RMS from
    # n draws has a relative sampling error of 1/√(2n): three of them is the floor. (Its scatter
    # about its own mean may dip below the bound where the fit's pixel-phase bias falls with the
    # position, (1 + b′)² < 1: the bound is that of unbiased estimators.)
    rms = np.sqrt(np.mean((xy - np.array(light_centre_px(frame.irradiance))) ** 2, axis=0))
    assert np.all(rms >= bound * (1 - 3 / math.sqrt(2 * n))), (rms, bound)
    # And the bound is near what the fit reaches: its scatter within 25 % of it (1.10 and 0.88 here),
    # not a bound far below any estimator.
    scatter = np.std(xy, axis=0, ddof=1)
    assert np.all(np.abs(scatter / bound - 1) < 0.25), (scatter, bound)
    assert bound.min() > 5e-4 and bound.max() < 5e-3
