"""Shared bench fixtures: one small error budget, computed once per test session."""

from __future__ import annotations

from typing import Any

import pytest

from avubench.bench.config import load_bench
from avubench.bench.studies.budget import BudgetResult, error_budget

#: A small bench for the budget: 128² CCD, few samples, 2 launches × 3 segments × 2 frames per run,
#: the segments 300″ off the design attitude (the paper solver's method error in the floor).
BUDGET_TINY = ["camera.width_px=128", "camera.height_px=128", "render.spp=1369",
               "budget.launches=2", "budget.frames_per_segment=2",
               "campaign.segment_offset_arcsec=300",
               # The fewest Airy draws a frame takes: 2¹⁶ rather than 2¹⁹ (a frame's draws and their
               # deposit are most of its cost here; the tests compare runs frame by frame).
               "render.diffraction_draws=65536"]  # fmt: skip

_cache: dict[str, Any] = {}


@pytest.fixture
def tiny_budget() -> BudgetResult:
    """The budget of the default bench under :data:`BUDGET_TINY` (frozen: shared by the tests)."""
    if "budget" not in _cache:
        _cache["budget"] = error_budget(load_bench(overrides=BUDGET_TINY))
    return _cache["budget"]
