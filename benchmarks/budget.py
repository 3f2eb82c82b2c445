"""Error-budget cost, and autodiff against finite differences for the sensitivities, side by side.

Run: ``.venv/bin/python benchmarks/budget.py``

1. Sensitivities of α̂, γ̂ to the 13 errors of ``optics.sensitivity.PARAMETERS`` at the default
   bench's attitude, both solvers: drjit reverse-mode autodiff (two passes, float64, LLVM) and
   central differences (26 forward evaluations on numpy), each timed over repeats after one warm
   call, with the largest difference between them.
2. The default budget (``[budget]``: 3 launches × 3 segments × 5 frames per run, one run per
   error source that is on, plus the floor and all together), every frame rendered, read by the
   detector and measured, timed as a whole, with its table.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.bench.output.tables import print_table
from avubench.bench.studies.budget import error_budget
from avubench.optics.sensitivity import OperatingPoint, jacobian_autodiff, jacobian_finite_difference
from avubench.scenes.variant import autodiff_backend


def _timed(fn, repeats: int = 20) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t0) / repeats


def main() -> int:
    print(f"machine: {machine_description()}")
    bench = load_bench()
    op = OperatingPoint(bench.geometry(), bench.gimbal_angles(), bench.camera_model(), bench.reticle_m())
    backend = autodiff_backend()
    print(f"autodiff backend: {backend}")
    for solver in ("paper", "exact"):
        fd = jacobian_finite_difference(op, solver)
        t_fd = _timed(lambda s=solver: jacobian_finite_difference(op, s))
        if backend is None:
            print(f"{solver}: finite differences {t_fd * 1e3:.2f} ms; no autodiff backend")
            continue
        ad = jacobian_autodiff(op, solver, backend)
        t_ad = _timed(lambda s=solver: jacobian_autodiff(op, s, backend))
        diff = max(abs(ad[a][p] - fd[a][p]) for a in ad for p in ad[a])
        print(
            f"{solver}: autodiff {t_ad * 1e3:.2f} ms, finite differences {t_fd * 1e3:.2f} ms "
            f"(autodiff / FD = {t_ad / t_fd:.2f}); largest |AD − FD| {diff:.2g} arcsec per unit"
        )
    t0 = time.perf_counter()
    budget = error_budget(bench)
    seconds = time.perf_counter() - t0
    pr = budget.protocol
    frames = pr.runs * pr.frames_per_run
    print(f"budget: {pr.runs} runs × {pr.frames_per_run} frames = {frames} frames in {seconds:.1f} s "
          f"({seconds / frames:.3f} s a frame)")  # fmt: skip
    print_table(budget.table())
    print_table(budget.sensitivities.table())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
