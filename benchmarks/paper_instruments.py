"""The paper's two instruments as shipped benches against the paper's table, inside its intervals.

    .venv/bin/python benchmarks/paper_instruments.py [--launches N] [--workers K] [--set KEY=VALUE ...]

For ``paper-instrument-1`` and ``paper-instrument-2`` (``bench/benches/``, fitted by ``avubench
fit-table --paper-table``) a campaign of ``--launches`` launches of the paper's protocol is run
(``avubench.api.campaign``: every frame rendered, read by the detector, measured and solved), and
each of the paper's four cells of that instrument (METHOD.md §8: σ within a launch and launch to
launch of α and γ, у.е. at 1 у.е. = 1″) is printed beside the campaign's σ (exact solver) and its
95 % interval (χ², the σ's degrees of freedom), with whether the paper's figure lies inside.
The fit is exactly determined, so a cell outside would say the simulation does not do what the
fit's linear model assumes; inside says only that it does, within this many launches.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import avubench as ab
from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.bench.studies.launch import PAPER_TABLE


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--launches", type=int, default=10)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    head = f"{'instrument':11s} {'cell':14s} {'paper, у.е.':>11s} {'campaign, у.е.':>14s}"
    print(f"{head} {'95 % interval':>18s} inside")
    for inst in ("1", "2"):
        bench = load_bench(f"paper-instrument-{inst}", args.sets)
        camp = ab.campaign(bench, args.launches, workers=args.workers)
        stats, ue = camp.statistics, camp.statistics.ue_arcsec
        for kind in ("within", "between"):
            for ang in ("alpha", "gamma"):
                st = stats["exact"][ang]
                ci = st.ci95_arcsec(kind)
                paper = PAPER_TABLE[inst][f"{kind}_{ang}"]
                got = getattr(st, f"{kind}_ue")
                inside = ci is not None and ci[0] <= paper * ue <= ci[1]
                where = "—" if ci is None else f"[{ci[0] / ue:.3f}, {ci[1] / ue:.3f}]"
                print(f"{inst:11s} {f'{kind} {ang}':14s} {paper:11.3f} {got:14.3f} {where:>18s} "
                      f"{'yes' if inside else 'NO'}")  # fmt: skip
    print(f"{args.launches} launches each ({', '.join(args.sets) or 'the shipped benches as they are'}); "
          f"{time.perf_counter() - t0:.0f} s; machine: {machine_description()}")  # fmt: skip


if __name__ == "__main__":
    main()
