"""Campaign speed: the 10-launch campaign of the paper's protocol with its error budget, the code
of this tree on Dask workers beside an older commit's code, side by side in one run.

Run: ``.venv/bin/python benchmarks/campaign.py [--launches N] [--workers K] [--set KEY=VALUE ...]
[--old REV]``

``avubench.bench.studies.campaign.run_campaign`` (every frame rendered with ROI and diffraction,
read by the detector as a 1024² frame, measured by the pipeline; then the budget's runs, one per
error source that is on, the floor and all together; the report and the files) is timed from
its call to its return, the cluster's start included:

- this tree: each launch and each budget run one task on ``--workers`` local processes (default
  2), one thread each, drjit's pool split between them;
- ``--old REV`` (e.g. the commit before the speed work): that commit's code, exported with
  ``git archive`` into a temporary folder and run in a subprocess, one frame after another as it
  did (its own ``run_campaign``).

Both runs' ``campaign.json`` are compared (all but the machine): the same launches, budget and
sensitivities to the last digit, or the differences are named. ``--launches`` and ``--set``
shrink the campaign (the ratio, not the figure, is then what carries over).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.bench.studies.campaign import run_campaign

REPO = Path(__file__).resolve().parents[1]
#: The package layout of pyproject.toml's package-dir, for an exported tree.
LAYOUT = {"__init__.py": "package/__init__.py", "optics": "optics", "scenes": "scenes",
          "pipeline": "pipeline", "bench": "bench"}  # fmt: skip

OLD_RUN = """
import json, sys, time
from avubench.bench.config import load_bench
from avubench.bench.studies.campaign import run_campaign
bench = load_bench(overrides=json.loads(sys.argv[1]))
t0 = time.perf_counter()
run_campaign(bench, int(sys.argv[2]), sys.argv[3])
print(time.perf_counter() - t0)
"""


def old_campaign(rev: str, launches: int, sets: list[str], out: Path, tmp: Path) -> float:
    """Seconds of ``rev``'s ``run_campaign`` (exported, in a subprocess), its files in ``out``."""
    tree, pkg = tmp / "tree", tmp / "site" / "avubench"
    tree.mkdir()
    pkg.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", rev], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    for name, where in LAYOUT.items():
        (pkg / name).symlink_to(tree / where)
    env = {**os.environ, "PYTHONPATH": str(pkg.parent)}
    done = subprocess.run(
        [sys.executable, "-c", OLD_RUN, json.dumps(sets), str(launches), str(out)],
        check=True, capture_output=True, text=True, env=env, cwd=tmp,
    )  # fmt: skip
    return float(done.stdout.split()[-1])


def differences(a: object, b: object, where: str = "") -> list[str]:
    """The JSON paths where ``a`` and ``b`` differ (the machine left out)."""
    if isinstance(a, dict) and isinstance(b, dict):
        keys = (set(a) | set(b)) - {"machine"}
        return [d for k in sorted(keys) for d in differences(a.get(k), b.get(k), f"{where}.{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [
            d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in differences(x, y, f"{where}[{i}]")
        ]
    return [] if a == b else [where]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--launches", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a bench override")
    ap.add_argument("--old", metavar="REV", help="an older commit to time beside this tree")
    args = ap.parse_args()
    bench = load_bench(overrides=args.set)
    print(f"machine: {machine_description()}")
    frames = args.launches * bench.campaign.segments * bench.campaign.frames_per_segment
    print(f"campaign: {args.launches} launches, {frames} frames, with its budget; overrides: {args.set}")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_campaign(bench, args.launches, budget=True, workers=args.workers).save(Path(tmp) / "new")
        new = time.perf_counter() - t0
        print(f"this tree, {args.workers} workers: {new:.1f} s ({new / 60:.2f} min)")
        if args.old:
            old = old_campaign(args.old, args.launches, args.set, Path(tmp) / "old", Path(tmp))
            print(f"{args.old}, one process:  {old:.1f} s ({old / 60:.2f} min)")
            print(f"speed-up: {old / new:.2f}× (target ≥ 2×)")
            a, b = (json.loads((Path(tmp) / d / "campaign.json").read_text()) for d in ("new", "old"))
            diff = differences(a, b)
            print("campaign.json: identical to the old code's" if not diff else
                  f"campaign.json differs at {len(diff)} places, e.g. {', '.join(diff[:5])}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
