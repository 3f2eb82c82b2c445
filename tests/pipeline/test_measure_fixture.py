"""The pipeline reproduces its recorded outputs on a fixed set of frames, to the bit.

``tests/pipeline/data/measure_fixture.json`` was written by ``python -m tests.pipeline.measure_frames``
with the pipeline as it was before it learnt to work in DN on integer frames (rewritten, by the
pipeline that reproduced it to the bit, when the detector's smear got its own shot noise and
so its DN frames changed); every field (centroids of every method, their σ, flags, notes,
background, noise, candidates, the chosen candidate) must come out the same float.
"""

from __future__ import annotations

import json

import pytest

from avubench.pipeline.measure import measure
from tests.pipeline.measure_frames import FIXTURE, cases, record

RECORDED = json.loads(FIXTURE.read_text())
CASES = cases()


def test_the_fixture_covers_every_case():
    assert [c.name for c in CASES] == list(RECORDED)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_measure_reproduces_the_recorded_outputs(case):
    for method in case.methods:
        got = record(measure(case.dn, case.inst, method, case.expected_px, solve=False))
        assert got == RECORDED[case.name][method], (case.name, method)
