"""The pipeline reproduces its recorded outputs on a fixed set of frames.

``tests/pipeline/data/measure_fixture.json`` was written by ``python -m tests.pipeline.measure_frames``
with the pipeline as it was before it learnt to work in DN on integer frames (rewritten, by the
pipeline that reproduced it to the bit, when the detector's smear got its own shot noise and
so its DN frames changed); every field (centroids of every method, their σ, flags, notes,
background, noise, candidates, the chosen candidate) must come out the same: flags, notes, counts
and texts exactly, floats to 1e-8 of their size. On the machine that recorded them they come out
to the bit; on another CPU (the fixture was recorded on an Intel Xeon; an AMD EPYC gives
differences of 1e-14 px in the centroids and 5e-10 of the Gaussian fit's flux: other libm and BLAS
kernels, and a least-squares fit that stops within its tolerance) they do not, and the test is of
the pipeline, not of the CPU.
"""

from __future__ import annotations

import json
import math

import pytest

from avubench.pipeline.measure import measure
from tests.pipeline.measure_frames import FIXTURE, cases, record

RECORDED = json.loads(FIXTURE.read_text())
CASES = cases()


def test_the_fixture_covers_every_case():
    assert [c.name for c in CASES] == list(RECORDED)


def _differences(got: object, want: object, path: str = "") -> list[str]:
    """Where ``got`` and ``want`` (JSON data) differ: floats beyond 1e-8 of their size, anything else
    not equal (a missing key, another type, another length)."""
    if isinstance(want, float) and isinstance(got, float):
        ok = got == want or (math.isfinite(want) and abs(got - want) <= 1e-8 * max(abs(want), 1e-4))
        return [] if ok else [f"{path}: {got!r} != {want!r}"]
    if isinstance(want, dict) and isinstance(got, dict) and got.keys() == want.keys():
        return [d for k in want for d in _differences(got[k], want[k], f"{path}.{k}")]
    if isinstance(want, list) and isinstance(got, list) and len(got) == len(want):
        return [
            d
            for i, (g, w) in enumerate(zip(got, want, strict=True))
            for d in _differences(g, w, f"{path}[{i}]")
        ]
    return [] if got == want and type(got) is type(want) else [f"{path}: {got!r} != {want!r}"]


def test_the_comparison_sees_a_change():
    want = {"x": 87.2987694780723, "flags": ["saturated"], "n": 3}
    assert _differences({"x": 87.2987694780723 + 1e-14, "flags": ["saturated"], "n": 3}, want) == []
    assert _differences({"x": 87.2987694780723 + 1e-5, "flags": ["saturated"], "n": 3}, want)
    assert _differences({"x": 87.2987694780723, "flags": [], "n": 3}, want)
    assert _differences({"x": 87.2987694780723, "flags": ["saturated"], "n": 3.0}, want)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_measure_reproduces_the_recorded_outputs(case):
    for method in case.methods:
        got = record(measure(case.dn, case.inst, method, case.expected_px, solve=False))
        assert _differences(got, RECORDED[case.name][method]) == [], (case.name, method)
