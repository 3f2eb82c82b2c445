"""The CLI's image commands: ``avubench centroid IMAGE`` and ``avubench solve IMAGE [BENCH]``.

A frame written by avubench carries its bench and truth in its EXR header: then the DN are
turned into photo-electrons with that bench's gain, the spot is looked for near the truth's
spot, and α, γ are solved at the truth's gimbal readings. The render's irradiance EXR (its
header's ``units`` is W/m^2) is measured in W/m² as it is. Any other image is taken as it is:
pixel values as counts, the brightest spot, and (for ``solve``) the given or default bench. The
report's ``counts_unit`` says which (``e-``, ``DN`` or ``W/m^2``). Both return an
:class:`ImageReport`; ``solve --spot`` a :class:`SpotReport`. Pixel positions in px (METHOD.md §7),
angles in arcsec.

A frame must have its bench's size: one whose shape is not the header bench's camera, or (for
``solve``) not the camera of the bench it is solved with, is refused
(:func:`avubench.pipeline.images.check_frame_shape`, ``frame_size_mismatch``), never measured in
another camera's pixels (a 128² frame on the 1024² bench would be solved 3° off).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from avubench.bench.config import BenchConfig, bench_from_toml, load_bench
from avubench.bench.output.result import Result
from avubench.bench.output.table import Table
from avubench.bench.studies.flat import frame_flat
from avubench.bench.studies.methods import method_name
from avubench.pipeline.images import check_frame_shape, load_image
from avubench.pipeline.measure import Measurement, gimbal_of_truth, measure
from avubench.pipeline.plugins import Plugin
from avubench.pipeline.solve import SpotSolution, solve_spot
from avubench.scenes.render import IRRADIANCE_UNIT

__all__ = [
    "ImageReport",
    "SpotReport",
    "centroid_report",
    "solution_table",
    "solve_image_report",
    "solve_report",
]


def solution_table(solution: SpotSolution, solvers: tuple[str, ...] = ("paper", "exact")) -> Table:
    """φ_PZS, ψ_PZS, α, γ and their errors against the bench's truth, one column per solver."""
    keys = list(next(iter(solution.solutions.values())).to_dict())
    rows = [(k, *(solution.solutions[name].to_dict()[k] for name in solvers)) for k in keys]
    return Table.of("solution (errors against the bench's truth)", ("quantity", *solvers), rows)


def _kv(title: str, values: dict[str, Any]) -> Table:
    return Table.of(title, ("quantity", "value"), list(values.items()))


@dataclass(frozen=True)
class ImageReport(Result):
    """The spot found in an image (``centroid``) and, for ``solve IMAGE``, α, γ from it: the image,
    its shape and dtype, the method, the bench used (``None``: none), the non-finite pixels, the
    unit its counts were read in, the pipeline's :class:`~avubench.pipeline.measure.Measurement`,
    and where the image's header has a truth, the truth's spot and the centroid minus it (px)."""

    image: str
    shape: tuple[int, int]
    dtype: str
    method: str
    bench: str | None
    nonfinite_px: int
    counts_unit: str
    measurement: Measurement
    solve: bool
    truth_spot_px: tuple[Any, Any] | None = None
    centroid_minus_truth_px: tuple[float, float] | None = None

    @property
    def measured(self) -> bool:
        """Whether a spot was found and centroided (a finite centroid)."""
        c = self.measurement.centroid
        return c is not None and math.isfinite(c.x)

    def to_json(self) -> dict[str, Any]:
        """What ``avubench centroid --json`` (``solve IMAGE --json``) prints."""
        rep: dict[str, Any] = {
            "image": self.image,
            "shape": list(self.shape),
            "dtype": self.dtype,
            "method": self.method,
            "bench": self.bench,
            "nonfinite_px": self.nonfinite_px,
            "counts_unit": self.counts_unit,
            **self.measurement.to_dict(),
        }
        if not self.solve:
            rep.pop("solution")
        if self.truth_spot_px is not None:
            rep["truth_spot_px"] = list(self.truth_spot_px)
        if self.centroid_minus_truth_px is not None:
            rep["centroid_minus_truth_px"] = list(self.centroid_minus_truth_px)
        return rep

    def tables(self) -> list[Table]:
        """The spot: image, shape, flags, notes, candidates, background, centroid ± σ (and centroid −
        truth); for ``solve``, the solution."""
        m, c = self.measurement, self.measurement.centroid
        rows: dict[str, Any] = {
            "image": self.image,
            "shape, dtype": f"{self.shape[1]}×{self.shape[0]}, {self.dtype}",
            "flags": ", ".join(m.flags) or "none",
            "notes": ", ".join(m.notes) or "none",
            "candidates": m.candidates,
            f"background, {self.counts_unit}": m.background_counts,
        }
        if c is not None:
            rows |= {
                f"x_px ± σ ({c.method})": f"{c.x:.4f} ± {c.sigma_x:.4f}",
                f"y_px ± σ ({c.method})": f"{c.y:.4f} ± {c.sigma_y:.4f}",
            }
        if self.centroid_minus_truth_px is not None:
            rows["centroid − truth, px"] = list(self.centroid_minus_truth_px)
        out = [_kv("spot", rows)]
        if self.solve and m.solution is not None:
            out.append(solution_table(m.solution))
        return out

    def files(self) -> dict[str, Any]:
        """``centroid.json`` or ``solve.json`` (the command writes no file; its ``--json`` prints this)."""
        from avubench.bench.output.files import json_text

        return {f"{'solve' if self.solve else 'centroid'}.json": json_text(self.to_json()) + "\n"}


@dataclass(frozen=True)
class SpotReport(Result):
    """α, γ from a given spot (``solve --spot``): the solution, by the solvers asked for."""

    solution: SpotSolution
    solvers: tuple[str, ...] = ("paper", "exact")

    def to_json(self) -> dict[str, Any]:
        """What ``avubench solve --spot X Y --json`` prints (:meth:`SpotSolution.to_dict`)."""
        return self.solution.to_dict()

    def tables(self) -> list[Table]:
        """The input (the spot, the readings in deg) and the solution per solver."""
        rep = self.to_json()
        return [
            _kv("input", {"spot_x_px": rep["spot_x_px"], "spot_y_px": rep["spot_y_px"], **rep["gimbal"]}),
            solution_table(self.solution, self.solvers),
        ]

    def files(self) -> dict[str, Any]:
        """``solve.json`` (``avubench solve --spot`` writes no file; its ``--json`` prints this)."""
        from avubench.bench.output.files import json_text

        return {"solve.json": json_text(self.to_json()) + "\n"}


def solve_report(
    bench: BenchConfig,
    spot_px: tuple[float, float],
    solvers: tuple[str, ...] = ("paper", "exact"),
    beta_f_arcsec: float = 0.0,
) -> SpotReport:
    """α, γ from the spot ``spot_px`` (px) at the bench's gimbal readings, by ``solvers``; the exact
    solver assumes β_f = ``beta_f_arcsec``."""
    shift = bench.pipeline.correct_return_shift
    return SpotReport(
        solve_spot(bench.instrument(), spot_px, solvers, beta_f_arcsec, correct_return_shift=shift), solvers
    )


def _camera_shape(bench: BenchConfig) -> tuple[int, int]:
    """The bench camera's ``(rows, cols)``."""
    return bench.camera.height_px, bench.camera.width_px


def _frame_bench(img: Any) -> BenchConfig | None:
    """The bench of the frame's header, which must have the frame's size (module docstring)."""
    text = img.metadata.get("bench")
    if not text:
        return None
    bench = bench_from_toml(text, f"{img.path} (header)")
    check_frame_shape(img.data.shape, _camera_shape(bench), img.path, "the camera of the bench in its header")
    return bench


def _expected(img: Any) -> tuple[float, float] | None:
    truth = img.metadata.get("truth") or {}
    if "spot_x_px" in truth and "spot_y_px" in truth:
        return float(truth["spot_x_px"]), float(truth["spot_y_px"])
    return None


def _report(img: Any, bench: BenchConfig | None, method: str | Plugin, solve: bool) -> ImageReport:
    truth = img.metadata.get("truth") or {}
    gimbal = gimbal_of_truth(truth) if truth else None
    inst = bench.instrument(gimbal) if bench is not None else None
    # An irradiance EXR (the render's own, W/m²) is measured in its own units: the detector's
    # gain and offset are for DN frames. α, γ then come from its centroid as from any other.
    irradiance = img.metadata.get("units") == IRRADIANCE_UNIT
    known = None if irradiance else inst
    flat = frame_flat(bench, known, img.data.shape) if known is not None and bench is not None else None
    m = measure(img.data, known, method, _expected(img), solve=False, flat=flat)
    if solve and inst is not None and m.centroid is not None and math.isfinite(m.centroid.x):
        shift = bench.pipeline.correct_return_shift  # type: ignore[union-attr]
        m = dataclasses.replace(
            m, solution=solve_spot(inst, (m.centroid.x, m.centroid.y), correct_return_shift=shift)
        )
    units = IRRADIANCE_UNIT if irradiance else ("e-" if inst is not None and inst.sensor.on("adc") else "DN")
    truth_spot = minus = None
    if truth and m.centroid is not None:
        truth_spot = (truth.get("spot_x_px"), truth.get("spot_y_px"))
        minus = (m.centroid.x - truth["spot_x_px"], m.centroid.y - truth["spot_y_px"])
    return ImageReport(
        image=img.path,
        shape=tuple(img.data.shape),
        dtype=img.dtype,
        method=method_name(method),
        bench=bench.origin if bench is not None else None,
        nonfinite_px=img.nonfinite,
        counts_unit=units,
        measurement=m,
        solve=solve,
        truth_spot_px=truth_spot,
        centroid_minus_truth_px=minus,
    )


def centroid_report(path: str, method: str | Plugin = "mle") -> ImageReport:
    """The spot and its centroid in the image at ``path``."""
    img = load_image(path)
    return _report(img, _frame_bench(img), method, solve=False)


def solve_image_report(
    path: str, bench_path: str | None, overrides: list[str], method: str | Plugin = "mle"
) -> ImageReport:
    """The spot, its centroid and α, γ by both solvers, from the image at ``path``; the frame must
    have the size of the bench's camera (module docstring)."""
    given = load_bench(bench_path, overrides) if bench_path is not None else None
    img = load_image(path, shape=_camera_shape(given) if given is not None else None)
    header = _frame_bench(img)
    bench = given
    if bench is None:
        bench = header.with_overrides(overrides) if header is not None else load_bench(None, overrides)
        whose = "the bench in its header" if header is not None else f"bench {bench.origin}"
        whose = f"the camera of {whose}{' with --set' if overrides else ''}"
        check_frame_shape(img.data.shape, _camera_shape(bench), img.path, whose)
    return _report(img, bench, method, solve=True)
