"""The return shift and its correction: α, γ errors off the design attitude with and without it.

    .venv/bin/python benchmarks/return_shift.py [--spp N]

At gimbal offsets of 0, 300″, 1000″ and 3000″ from the design autocollimation attitude (on φ, then
on ψ) the default bench's frame is rendered (no detector noise: the centroid is the centre of the
frame's noise-free light, ``light_x_px``, ``light_y_px``, so no centroid algorithm's error enters)
and solved by the exact solver twice: as measured, and with the return shift the known geometry
predicts taken off first (``[pipeline] correct_return_shift``, ``--correct-return-shift``). The
columns: the light's shift off the chief ray (render, px), the predicted shift (px), what remains
(render minus prediction, px), and Δα, Δγ (arcsec, solved minus the bench's true mounting)
without and with the correction. The ROI render takes a few seconds a frame.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import avubench as ab
from avubench.bench.output.machine import machine_description
from avubench.pipeline.solve import predicted_return_shift_px, solve_spot

OFFSETS_ARCSEC = (0.0, 300.0, 1000.0, 3000.0)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--spp", type=int, default=None, help="samples per pixel (default the bench's)")
    args = p.parse_args(argv)
    base = ab.load_bench(set={"render.spp": args.spp} if args.spp else None)
    print(f"default bench, exact solver, render.spp = {base.render.spp}; shifts px, errors arcsec")
    head = ("axis", "offset″", "shift x", "shift y", "pred. x", "pred. y", "left x", "left y",
            "Δα as is", "Δγ as is", "Δα corr.", "Δγ corr.")  # fmt: skip
    print(" ".join(f"{h:>9s}" for h in head))
    for axis in ("phi", "psi"):
        for off in OFFSETS_ARCSEC:
            if axis == "psi" and off == 0.0:
                continue
            bench = base.with_values({f"gimbal.offset_{axis}_arcsec": off})
            frame = ab.render(bench, seed=1)
            t = frame.truth
            light = (t["light_x_px"], t["light_y_px"])
            shift = (light[0] - t["spot_x_px"], light[1] - t["spot_y_px"])
            inst = bench.instrument()
            pred = predicted_return_shift_px(inst)
            errs = []
            for corr in (False, True):
                ex = solve_spot(inst, light, correct_return_shift=corr).solutions["exact"]
                errs += [ex.alpha_error_arcsec, ex.gamma_error_arcsec]
            row = [shift[0], shift[1], pred[0], pred[1], shift[0] - pred[0], shift[1] - pred[1], *errs]
            print(f"{'φ' if axis == 'phi' else 'ψ':>9s} {off:9.0f} " + " ".join(f"{v:+9.4f}" for v in row))
    print(f"machine: {machine_description()}")


if __name__ == "__main__":
    main()
