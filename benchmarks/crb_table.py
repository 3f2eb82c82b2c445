"""The Cramér–Rao bound beside its closed forms: the table in docs/PIPELINE.md.

Run: ``.venv/bin/python benchmarks/crb_table.py``. σ, px; N, b in photo-electrons; r, e⁻;
the closed forms take the read noise as background variance (b + r²).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.pipeline.crb import crb, mortensen_lsq, mortensen_mle, thompson

CASES = [(1.5, 1e4, 10, 3), (1.0, 1e3, 5, 3), (0.7, 2000, 2, 0), (2.0, 5e4, 50, 5), (0.5, 1e3, 1, 2)]


def main() -> int:
    print("| σ px | N e⁻ | b e⁻ | r e⁻ | bound px | Mortensen MLE | Mortensen LSQ | Thompson |")
    print("|---|---|---|---|---|---|---|---|")
    for s, N, b, r in CASES:
        v = (
            crb(s, N, b, r)[0],
            mortensen_mle(s, N, b + r * r),
            mortensen_lsq(s, N, b + r * r),
            thompson(s, N, b + r * r),
        )
        print(f"| {s} | {N:g} | {b:g} | {r:g} | " + " | ".join(f"{x:.5f}" for x in v) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
