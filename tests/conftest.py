"""Shared test set-up: deterministic hypothesis runs, and geometry strategies."""

from __future__ import annotations

from hypothesis import settings

# Property tests draw from a fixed seed so every CI run checks the same cases.
settings.register_profile("avubench", derandomize=True, deadline=None, max_examples=200)
settings.load_profile("avubench")
