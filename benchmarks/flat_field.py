"""The master flat and the centroids' efficiency on the default bench's campaign frames.

    .venv/bin/python benchmarks/flat_field.py [--frames N] [--methods mle com]

Renders the first N frames the default bench takes in its campaign (the paper's protocol at the
design autocollimation attitude: ``avubench dataset --sampling campaign``; the sensor as shipped,
its PRNU 1 % of each pixel's gain), then scores the methods on them twice: the pixels as read
(``[pipeline] flat_field = "none"``) and the spot's signal divided by the sensor's master flat
(``"sensor"``: ``avubench centroid-eval --dataset SET --flat-field sensor``). Against each frame's
light: the bias (px), the RMS (px), the Cramér–Rao bound of the frames' light (px), the efficiency
CRB/RMS with its 95 % interval (the RMS's χ² sampling error), and the pull RMS. About 1 s a frame.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import avubench as ab
from avubench.bench.output.machine import machine_description
from avubench.bench.studies.centroid_eval import run_dataset_evaluation
from avubench.bench.studies.dataset import plan_frames, run_dataset


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=100, help="campaign frames (default 100)")
    p.add_argument("--methods", nargs="+", default=["mle", "com"], help="built-in methods (default mle com)")
    args = p.parse_args(argv)
    bench = ab.load_bench()
    with tempfile.TemporaryDirectory() as tmp:
        run_dataset(bench, Path(tmp) / "set", plan_frames(bench, args.frames, "campaign"), workers=1)
        cards = {
            f: run_dataset_evaluation(Path(tmp) / "set", args.methods, flat_field=f)
            for f in ("none", "sensor")
        }
    print(f"default bench, {args.frames} campaign frames, against each frame's light; px")
    head = ("method", "flat", "bias x", "bias y", "RMS", "CRB", "CRB/RMS", "95 % lo", "95 % hi", "pull RMS")
    print(" ".join(f"{h:>9s}" for h in head))
    for m in args.methods:
        for f, card in cards.items():
            s = card.methods[m]
            lo, hi = s.efficiency_ci95
            row = (s.light_bias_x_px, s.light_bias_y_px, s.light_rms_px, s.crb_rms_px)
            pull = s.pull_rms if s.pull_rms is not None else float("nan")
            print(f"{m:>9s} {f:>9s} " + " ".join(f"{v:+9.6f}" for v in row)
                  + f" {s.efficiency:9.3f} {lo:9.3f} {hi:9.3f} {pull:9.3f}")  # fmt: skip
    print(f"machine: {machine_description()}")


if __name__ == "__main__":
    main()
