"""Benchmark suites: named, versioned dataset presets, so that two users' scores compare.

``avubench dataset --suite NAME --out DIR [--seed S]`` renders the suite's plan: the shipped
default bench (``bench/default.toml``) with the suite's own bench values, its frame count,
sampling and sweeps. A suite fixes everything but the seed (default 1) and where the frames
are rendered (workers, scheduler), so the same suite, version and seed give the same frames
byte for byte on any machine (:mod:`avubench.bench.studies.dataset`). A bench file, ``--set``,
``--sampling``, ``--sweep`` or ``--dark-frames`` beside ``--suite`` is refused: the set would no
longer be the suite. ``--frames N`` takes the suite in part: the first N frames of its plan, the
very frames (the same targets, seeds and bytes) the whole suite begins with. The set's
``plan.json`` names the suite (``{"name", "version", "seed"}``, and for a part ``"frames": N,
"plan_frames": M``) and ``avubench score`` reports it ("N of M frames").

A suite's version changes whenever what it renders changes (its values, or a change of the
renderer or detector that changes its frames); the table below is the current one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from avubench.bench.config import BenchConfig, BenchError, load_bench
from avubench.bench.studies.dataset import FrameSpec, plan_frames

__all__ = ["SUITES", "Suite", "suite_plan"]


@dataclass(frozen=True)
class Suite:
    """A dataset preset: name, version, what it probes, the bench values it sets on the default
    bench (``section.key`` → value), its frames (per sweep value), sampling and sweeps."""

    name: str
    version: int
    about: str
    values: tuple[tuple[str, Any], ...]
    frames: int
    sampling: str = "random"
    sweeps: tuple[str, ...] = ()

    def bench(self) -> BenchConfig:
        """The default bench with the suite's values."""
        return load_bench().with_values(dict(self.values))

    def tag(self, seed: int, frames: int | None = None, plan_frames: int | None = None) -> dict[str, Any]:
        """What a set records of its suite: ``{"name", "version", "seed"}``, and for the first
        ``frames`` of the ``plan_frames`` of its plan, those two counts."""
        tag: dict[str, Any] = {"name": self.name, "version": self.version, "seed": seed}
        if frames is not None and plan_frames is not None and frames < plan_frames:
            tag |= {"frames": frames, "plan_frames": plan_frames}
        return tag


#: The suites, by name (module docstring).
SUITES = {
    s.name: s
    for s in (
        Suite("nominal", 1, "the default bench over its lit field: about 2.6e5 e⁻, in focus to spec", (), 100,
              "grid"),
        Suite("low-snr", 1, "a faint source: about 5e3 e⁻ in the spot, where read and dark noise count",
              (("source.power_nw", 0.0002),), 100),
        Suite("defocus-sweep", 1, "the CCD 0 … 100 µm behind the focal plane, 16 spots at each of 6 steps",
              (), 16, "grid", ("camera.defocus_um=0:100:6",)),
        Suite("ghost-and-hot-pixels", 1,
              "the objective's second-surface ghost, stray light and 200 hot pixels beside the spot",
              (("effects.second_surface", True), ("effects.stray_light", True),
               ("sensor.hot_pixel_count", 200)), 100),
        Suite("field-edge", 1, "spots in the field's outer band, where vignetting and distortion act",
              (), 100, "edge"),
        Suite("saturation", 1, "a 4× longer exposure: the spot's core over the full well, blooming",
              (("sensor.exposure_ms", 40.0),), 50),
    )
}  # fmt: skip


def suite_plan(
    name: str, seed: int = 1, frames: int | None = None
) -> tuple[Suite, BenchConfig, list[FrameSpec], dict[str, Any]]:
    """The suite ``name``, its bench, its frames for ``seed`` (the first ``frames`` of them, default
    all) and the tag the set records (:meth:`Suite.tag`); one-line errors for a name not known and
    for more frames than the plan has."""
    if name not in SUITES:
        raise BenchError(f"unknown suite {name!r}; the suites are {', '.join(SUITES)}")
    suite = SUITES[name]
    bench = suite.bench()
    specs = plan_frames(bench, suite.frames, suite.sampling, seed, list(suite.sweeps))
    if frames is not None and not 1 <= frames <= len(specs):
        raise BenchError(
            f"--frames {frames}: the suite {name} has {len(specs)} frames; take 1 to {len(specs)}"
        )
    part = specs if frames is None else specs[:frames]
    return suite, bench, part, suite.tag(seed, len(part), len(specs))
