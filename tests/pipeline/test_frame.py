"""A DN frame read in DN gives the float frame's figures exactly: threshold, background, blocks."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.pipeline.background import estimate_background
from avubench.pipeline.frame import DnScale, Frame


@pytest.mark.parametrize("scale", [DnScale(), DnScale(500.0, 2.0), DnScale(99.5, 0.37), DnScale(3.0, 7.1)])
@pytest.mark.parametrize("shape", [(300, 301), (1031, 517), (16, 9)])
def test_dn_frame_reads_as_its_float_counts(scale, shape):
    rng = np.random.default_rng(shape[0] + int(scale.gain * 10))
    dn = np.clip(rng.normal(520.0, 3.0, shape) + 40.0 * (np.arange(shape[1]) % 7 == 3), 0, 65535)
    dn[rng.integers(0, shape[0], 20), rng.integers(0, shape[1], 20)] = 65535
    dn = np.rint(dn).astype(np.uint16)
    counts = scale.counts(dn)
    bg = estimate_background(dn, scale=scale)
    assert bg == estimate_background(counts)  # the same floats from the histogram
    fast, slow = Frame(dn, scale, bg.level), Frame(counts, smear_level=bg.level)
    assert np.array_equal(fast.offsets, slow.offsets)
    expected = np.median(counts[:: max(1, shape[0] // 256)], axis=0) - bg.level
    assert np.array_equal(fast.offsets, expected)
    for thr in (
        bg.level + 5 * bg.sigma,
        float(np.median(counts)) + 0.5,
        -1e9,
        1e9,
        (65535 - scale.offset_dn) * scale.gain,
    ):
        assert np.array_equal(fast.mask_above(thr), slow.mask_above(thr)), thr
        assert np.array_equal(fast.mask_above(thr).astype(bool), counts - expected[None, :] > thr)
    assert np.array_equal(fast.block(3, 9, 2, 8), slow.block(3, 9, 2, 8))
    assert fast.max_counts() == slow.max_counts() == float(np.max(counts - expected[None, :]))


def test_a_frame_clipped_at_its_level_keeps_the_float_noise():
    rng = np.random.default_rng(5)
    dn = np.clip(np.rint(rng.normal(0.0, 5.0, (700, 700))), 0, None).astype(np.uint16)
    assert estimate_background(dn) == estimate_background(dn.astype(float))
    assert estimate_background(np.zeros((5, 5), np.uint16)) == estimate_background(np.zeros((5, 5)))
