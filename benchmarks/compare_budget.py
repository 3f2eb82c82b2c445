"""What each method's error is made of, side by side: autocollimation's and the legacy stand's budgets.

Run: ``.venv/bin/python benchmarks/compare_budget.py [--draws N]`` (docs/CAMPAIGN.md)

1. Autocollimation, by the exact solver's sensitivities at the default bench's attitude
   (:func:`avubench.bench.studies.budget.sensitivities`, drjit autodiff): each source's σ of a
   launch's mean α̂, γ̂ against truth, arcsec. Fixed per instrument (the passport, the bores'
   knowledge, the sensors' zero: one draw per instrument, shared by its launches) they pass
   whole; per frame (sensor noise and quantisation) divided by √(frames per launch); the jitter,
   drift, re-stabilisation, thermal change and wander move the truth with the estimate and cost
   only the centroid's pixel phase (the budget's Monte Carlo: ``avubench budget``).
2. The stand, by its Monte Carlo (:func:`avubench.bench.studies.legacy.stand_monte_carlo`, every
   star rendered and measured): at the bench's alignment error, and with it 0 (the stand's floor:
   its centroids and the detector), σ and the limiting error |mean| + 3σ of α, γ.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.bench.output.table import Table
from avubench.bench.output.tables import print_table
from avubench.bench.studies.budget import sensitivities
from avubench.bench.studies.legacy import stand_monte_carlo


def autocollimation_table() -> Table:
    """Each source's σ of a launch mean, α and γ, arcsec (module docstring, 1)."""
    bench = load_bench()
    c = bench.campaign
    jac = sensitivities(bench)["exact"].best
    frames = c.segments * c.frames_per_segment
    noise = (c.sensor_noise_arcsec, bench.resolved("campaign.sensor_noise_psi_arcsec"),
             c.sensor_noise_arcsec)  # fmt: skip
    sources = [  # (source, how it is drawn, [(parameter, σ)])
        ("mirror passport A_KE, h_KE", "fixed per instrument",
         [("passport_A", c.passport_sigma_arcsec),
          ("passport_h", bench.resolved("campaign.passport_h_sigma_arcsec"))]),
        ("knowledge of the bores ρψ, ρθ", "fixed per instrument",
         [("bore_rho_psi", c.bore_knowledge_arcsec), ("bore_rho_theta", c.bore_knowledge_arcsec)]),
        ("angle sensors' zero φ, ψ, θ", "fixed per instrument",
         [(f"reading_{ax}", c.sensor_zero_arcsec) for ax in ("phi", "psi", "theta")]),
        (f"angle-sensor noise, mean of {frames} frames", "per frame",
         [(f"reading_{ax}", s / math.sqrt(frames))
          for ax, s in zip(("phi", "psi", "theta"), noise, strict=True)]),
        (f"quantisation q/√12, mean of {frames} frames", "per frame",
         [(f"reading_{ax}", c.sensor_quantum_arcsec / math.sqrt(12 * frames))
          for ax in ("phi", "psi", "theta")]),
    ]  # fmt: skip
    rows, total = [], {"alpha": 0.0, "gamma": 0.0}
    for name, kind, terms in sources:
        sig = {a: math.sqrt(sum((jac[a][p] * s) ** 2 for p, s in terms)) for a in total}
        for a in total:
            total[a] += sig[a] ** 2
        rows.append((name, kind, sig["alpha"], sig["gamma"]))
    rss = {a: math.sqrt(v) for a, v in total.items()}
    rows.append(("root sum of squares (σ over instruments)", "—", rss["alpha"], rss["gamma"]))
    rows.append(("limiting error 3σ (zero mean)", "—", 3 * rss["alpha"], 3 * rss["gamma"]))
    return Table.of(
        "autocollimation: σ of a launch's α̂, γ̂ against truth, arcsec (exact solver, sensitivities)",
        ("source", "drawn", "α", "γ"),
        rows,
    )


def stand_table(draws: int) -> Table:
    """The stand's σ and limiting error at the bench's alignment and at 0, arcsec (module docstring, 2)."""
    bench = load_bench()
    rows = []
    floor = bench.with_values({"legacy.alignment_sigma_arcsec": 0.0})
    for label, b in (
        (f"alignment {bench.legacy.alignment_sigma_arcsec:g}″ per axis, fixed per stand", bench),
        ("alignment 0: the floor (centroids, detector)", floor),
    ):
        e = stand_monte_carlo(b, draws).errors
        sd = {
            a: math.sqrt(max(e[a].rms_arcsec ** 2 - e[a].mean_arcsec ** 2, 0.0)) for a in ("alpha", "gamma")
        }
        rows.append((label, sd["alpha"], sd["gamma"], e["alpha"].limit_arcsec, e["gamma"].limit_arcsec))
    return Table.of(
        f"legacy stand: {draws} draws, arcsec",
        ("source", "σ α", "σ γ", "limiting α", "limiting γ"),
        rows,
        note="σ here: the RMS about the mean (ddof 0); the limiting error |mean| + 3σ uses ddof 1",
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--draws", type=int, default=20, help="stand draws per row (default 20)")
    args = p.parse_args()
    print_table(autocollimation_table())
    print_table(stand_table(args.draws))
    print(f"machine: {machine_description()}")


if __name__ == "__main__":
    main()
