"""Centroid plug-ins for the tests, as a user would write them: ``fn(frame, hint)``."""

from __future__ import annotations

import math


def biased(frame, hint):
    """The detected candidate's position, 0.1 px to the right: a deliberate bias in x."""
    return hint[0] + 0.1, hint[1]


def unbiased(frame, hint):
    """The detected candidate's position, with a σ."""
    return hint[0], hint[1], 0.02


def broken(frame, hint):
    raise RuntimeError("the firmware model lost its calibration table")


def not_finite(frame, hint):
    return math.nan, hint[1]
