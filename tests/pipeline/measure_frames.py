"""A fixed set of frames for the pipeline's regression fixture, and what ``measure()`` gives on them.

The frames are cheap and rebuilt from seeds: analytic spots (:func:`avubench.pipeline.psf.gaussian_pixels`)
turned into DN by the detector (:func:`avubench.scenes.detector.detect_frame`) on small benches, and
synthetic integer and float frames (spots, noise, smear, hot pixels, a ghost, NaN). ``python -m
tests.pipeline.measure_frames`` records today's ``measure()`` outputs in
``tests/pipeline/data/measure_fixture.json``; ``test_measure_fixture.py`` asserts the pipeline still
gives them. Positions are pixel positions (METHOD.md §7), counts as ``measure`` reports them.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from avubench.bench.config import load_bench
from avubench.optics.instrument import Instrument
from avubench.pipeline.measure import Measurement, measure
from avubench.pipeline.psf import gaussian_pixels
from avubench.scenes.detector import detect_frame, photo_electrons

FIXTURE = Path(__file__).parent / "data" / "measure_fixture.json"
METHODS = ("com", "tcom", "iwcog", "gauss", "mle")


@dataclass(frozen=True)
class Case:
    """One frame, the instrument it is measured with (or none), and the expected spot (or none)."""

    name: str
    dn: np.ndarray
    inst: Instrument | None
    expected_px: tuple[float, float] | None = None
    methods: tuple[str, ...] = METHODS


@functools.cache
def _inst(w: int, h: int, *sets: str) -> Instrument:
    return load_bench(overrides=[f"camera.width_px={w}", f"camera.height_px={h}", *sets]).instrument()


def _spots(shape: tuple[int, int], spots: list[tuple[float, float, float, float]]) -> np.ndarray:
    """Expected photo-electrons of Gaussian spots ``(x, y, σ px, e⁻)``."""
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]].astype(float)
    out = np.zeros(shape)
    for sx, sy, s, n in spots:
        out += gaussian_pixels(x, y, sx, sy, s, n, 0.0)
    return out


def _detected(inst: Instrument, spots: list[tuple[float, float, float, float]], seed: int) -> np.ndarray:
    """The detector's DN frame of ``spots`` (photo-electrons turned back into irradiance)."""
    shape = (inst.camera.height_px, inst.camera.width_px)
    per_unit = photo_electrons(inst, np.ones(shape))
    return detect_frame(inst, _spots(shape, spots) / per_unit, seed).dn


def cases() -> list[Case]:
    """The fixture's frames (about 20), in a fixed order."""
    out: list[Case] = []
    spot = 250000.0
    for k in range(6):  # the default sensor (ADC, smear, hot pixels, PRNU, DSNU) on 256² frames
        inst = _inst(256, 256)
        x, y = 60.0 + 27.3 * k, 200.0 - 23.9 * k
        ghost = [(x + 17.2, y - 9.1, 1.3, 0.05 * spot)] if k % 2 else []
        out.append(
            Case(
                f"detector_256_{k}",
                _detected(inst, [(x, y, 1.1 + 0.1 * k, spot), *ghost], k + 1),
                inst,
                (x + 0.4, y - 0.3) if k % 3 == 0 else None,
            )
        )
    inst = _inst(1024, 1024)  # the full frame: the background from a subsample
    out.append(Case("detector_1024", _detected(inst, [(511.3, 498.7, 1.2, spot)], 11), inst))
    inst = _inst(640, 480)
    out.append(
        Case(
            "detector_640x480_ghost",
            _detected(inst, [(300.2, 240.6, 1.2, spot), (318.0, 231.0, 1.3, 0.1 * spot)], 12),
            inst,
            (318.0, 231.0),
        )
    )
    inst = _inst(256, 256, "sensor.transfer_ms=5.0")  # ten times the smear
    out.append(Case("detector_heavy_smear", _detected(inst, [(128.4, 120.2, 1.2, spot)], 13), inst))
    inst = _inst(256, 256, "sensor_models.adc=false")  # DN = electrons
    out.append(Case("detector_no_adc", _detected(inst, [(100.7, 90.1, 1.2, spot)], 14), inst))
    sets = [
        f"sensor_models.{m}=false"
        for m in ("shot_noise", "dark_current", "prnu", "full_well", "smear", "adc", "hot_pixels")
    ]
    inst = _inst(256, 256, *sets)  # read noise alone, clipped at zero
    out.append(Case("detector_clipped_at_zero", _detected(inst, [(140.2, 130.9, 1.2, 2e4)], 15), inst))
    inst = _inst(256, 256, "sensor.exposure_ms=200")
    out.append(Case("detector_saturated", _detected(inst, [(80.5, 170.5, 1.2, spot * 20)], 16), inst))
    inst = _inst(256, 256)
    out.append(Case("detector_truncated", _detected(inst, [(1.2, 100.4, 1.2, spot)], 17), inst))
    rng = np.random.default_rng(20)
    y, x = np.mgrid[0:300, 0:300].astype(float)
    img = gaussian_pixels(x, y, 150.3, 140.7, 1.2, 1e5, 100.0) + gaussian_pixels(
        x, y, 165.1, 134.2, 1.2, 4e3, 0.0
    )
    for k in range(10):  # hot pixels brighter than the spot's peak
        img[10 + 11 * k, 5 + 12 * k] += 6000.0
    img[:, 148:153] += 30.0  # a smear streak
    noisy = rng.poisson(img)
    out.append(Case("synthetic_uint16", noisy.astype(np.uint16), None))
    out.append(Case("synthetic_float", noisy.astype(float), None, (165.0, 134.0)))
    nan = noisy.astype(float)
    nan[10:20, 10:20] = np.nan
    nan[5, 200] = np.inf
    out.append(Case("synthetic_float_nan", nan, None))
    out.append(Case("synthetic_float32", (noisy * 0.37).astype(np.float32), None))
    out.append(Case("zeros_uint16", np.zeros((64, 64), np.uint16), None))
    out.append(Case("noise_float", np.random.default_rng(21).normal(100.0, 5.0, (64, 64)), None))
    plateau = np.zeros((512, 512))
    plateau[150:350, 150:350] = 1.0
    plateau += gaussian_pixels(*np.mgrid[0:512, 0:512][::-1].astype(float), 250.4, 249.7, 1.2, 1e5, 0.0)
    out.append(Case("plateau_capped", plateau, None, (250.0, 250.0), ("com", "mle")))
    return out


def _num(v: Any) -> Any:
    """A JSON-safe copy: non-finite floats as strings, tuples as lists."""
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    if isinstance(v, dict):
        return {k: _num(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_num(x) for x in v]
    return v


def record(m: Measurement) -> dict[str, Any]:
    """What the fixture keeps of a measurement (no solution: the solvers have their own tests)."""
    d = m.to_dict()
    d.pop("solution")
    return _num(d)


def measured() -> dict[str, dict[str, Any]]:
    """``{case: {method: record}}`` from today's ``measure()``."""
    return {
        c.name: {m: record(measure(c.dn, c.inst, m, c.expected_px, solve=False)) for m in c.methods}
        for c in cases()
    }


if __name__ == "__main__":
    FIXTURE.write_text(json.dumps(measured(), indent=1) + "\n")
    print(f"wrote {FIXTURE}")
