"""The lens tracer against optiland: the table of ours, the reference and the difference.

    .venv/bin/python benchmarks/lens_validation.py

Both shipped designs (``double-gauss-50``, ``cooke-triplet-50``) at the default bench's source
wavelength, at the axis, mid-field and corner of the default CCD: the cases of
``tests/optics/test_lens_optiland.py`` (``tests/optics/lens_reference.py``), with their
tolerances, the PSF's rows (encircled energy, centroid) included; then the spectrum's rows (the
shipped red LED in bands: the polychromatic centroid at each field point, the corner's lateral
colour). No timings: accuracy only.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.output.machine import machine_description
from tests.optics.lens_reference import DESIGNS, WAVELENGTH_NM, led_bands, validation_rows


def main() -> None:
    from importlib.metadata import version

    nm, w = led_bands()
    bands = ", ".join(f"{a:.1f} nm {b:.3f}" for a, b in zip(nm, w, strict=True))
    print(f"lens validation against optiland {version('optiland')} at {WAVELENGTH_NM:g} nm")
    print(f"polychromatic rows: the shipped red LED in {len(nm)} bands (wavelength, weight): {bands}")
    print(f"{'design':18s} {'quantity':40s} {'unit':4s} {'ours':>18s} {'optiland':>18s} {'difference':>11s} "
          f"{'tolerance':>9s} ok")  # fmt: skip
    for design in DESIGNS:
        for r in validation_rows(design):
            tol = f"{r.tolerance:.0e}{' rel' if r.relative else ''}"
            print(f"{r.design:18s} {r.quantity:40s} {r.unit:4s} {r.ours:18.10f} {r.reference:18.10f} "
                  f"{r.difference:+11.2e} {tol:>9s} {'yes' if r.holds else 'NO'}")  # fmt: skip
    print(f"machine: {machine_description()}")


if __name__ == "__main__":
    main()
