"""Coverage of the self-calibration's U over seeds: how often the truth lies within each estimate ± U
(the whole error: the fit's σ, the centroid's systematic at each attitude, the bench's
per-instrument errors; ``bench/studies/selfcal_uncertainty.py``), beside the fit's σ alone.

    .venv/bin/python benchmarks/selfcal_coverage.py [--seeds N] [--frames F] [--set KEY=VALUE ...]

Each run is the default bench's self-calibration (``[selfcal]``: a 3 × 3 raster of 3000″ steps,
``--frames`` frames per attitude, default 25, the default plan) with its own ``selfcal.seed``: every
frame rendered, read by the detector, measured by the pipeline (``mle``) and fitted
(``avubench.api.selfcal``). The frames carry the platform's jitter, the angle sensors' noise and
quantisation and the source's flicker; not the passport's, bores' or sensor zeros' errors, which
the budget charges for a real stand: so the coverage of U here is the conservative side of 95 %,
and the column "fit σ" shows what the noise's part alone would have covered (with k = 2).
Printed per parameter: the fit's mean error, its mean σ and how often the fit lies within ±2σ of
the truth; then the result's (the fit corrected for the centroid's systematic): the correction's
mean size, the mean error and RMS, the mean U and how often the truth lies within ±U, with Wilson
intervals.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

import avubench as ab
from avubench.bench.output.machine import machine_description
from avubench.bench.statistics import wilson_interval

KEYS = ("alpha_arcsec", "gamma_arcsec", "beta_f_arcsec")
SYSTEMATIC = "centroid systematic"


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--frames", type=int, default=25)
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args(argv)
    from avubench.bench.config import load_bench

    base = load_bench(None, [f"selfcal.frames_per_attitude={args.frames}", *args.sets])
    cols: dict[str, dict[str, list[float]]] = {
        k: {c: [] for c in ("err", "fit_err", "sigma", "sys", "U")} for k in KEYS
    }
    t0 = time.perf_counter()
    for i in range(args.seeds):
        rep = ab.selfcal(base.with_values({"selfcal.seed": 31 + i})).to_json()
        sys_row = next(r for r in rep["uncertainty_budget"] if r["source"].startswith(SYSTEMATIC))
        for k in KEYS:
            est, res = rep["estimates"][k], rep["result"][k]
            cols[k]["err"].append(res["value"] - est["truth"])  # the result: the fit corrected
            cols[k]["fit_err"].append(est["value"] - est["truth"])
            cols[k]["sigma"].append(est["sigma"])
            cols[k]["sys"].append(sys_row[f"contribution_{k}"])
            cols[k]["U"].append(res["U"])
        print(
            f"seed {31 + i}: β_f error: fit {cols['beta_f_arcsec']['fit_err'][-1]:+.2f}″, result "
            f"{cols['beta_f_arcsec']['err'][-1]:+.2f}″ ± U {cols['beta_f_arcsec']['U'][-1]:.2f}″ "
            f"({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
    n = args.seeds
    print(f"\nself-calibration, default plan, {args.frames} frames per attitude, {n} seeds (31…{30 + n})")
    print(
        f"{'parameter':14} {'fit err':>8} {'fit σ':>7} {'fit in ±2σ':>16} │ {'correct.':>8} "
        f"{'err':>8} {'RMS err':>8} {'U':>7} {'in ±U':>16}"
    )
    for k in KEYS:
        c = {a: np.array(v) for a, v in cols[k].items()}
        in_u = int(np.sum(np.abs(c["err"]) <= c["U"]))
        in_s = int(np.sum(np.abs(c["fit_err"]) <= 2 * c["sigma"]))
        lo_u, hi_u = wilson_interval(in_u, n)
        lo_s, hi_s = wilson_interval(in_s, n)
        print(
            f"{k:14} {c['fit_err'].mean():+8.3f} {c['sigma'].mean():7.3f} "
            f"{in_s:3d}/{n} [{lo_s:.2f}, {hi_s:.2f}] │ "
            f"{c['sys'].mean():8.3f} {c['err'].mean():+8.3f} {np.sqrt(np.mean(c['err'] ** 2)):8.3f} "
            f"{c['U'].mean():7.3f} {in_u:3d}/{n} [{lo_u:.2f}, {hi_u:.2f}]"
        )
    print(f"arcsec; {time.perf_counter() - t0:.0f} s; machine: {machine_description()}")


if __name__ == "__main__":
    main()
