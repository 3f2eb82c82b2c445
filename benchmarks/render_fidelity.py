"""The render's fidelity figures of issue 12, as docs/RENDER.md quotes them.

Run: ``.venv/bin/python benchmarks/render_fidelity.py`` (GalSim needed: the ``test`` extra)

1. Diffraction against GalSim (``galsim.Airy`` ⊗ ``galsim.TopHat``, drawn with its pixel):
   encircled energy at 1, 2, 3 px and the second moments, default f/2 objective and 13 µm
   pixels, 0.5 µm pinhole at focus; then the whole-frame centroid of a resolved point source
   (f/50, 4 µm pixels) against GalSim's on the same frame, at six sub-pixel phases. The tests'
   own cases (``tests/scenes/test_diffraction.py``), printed.
2. Where the reticle sits (``tests/scenes/test_reticle_plane.py``'s case: 3000″ off the design
   attitude, 200 µm of defocus, a Gaussian reticle spot): the render's centroid off the chief
   ray, vignetting on and off, against the analytic lit-pupil shift, for both planes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.output.machine import machine_description
from avubench.scenes.lit import vignetting_shift_px
from tests.scenes.test_diffraction import ee_and_moments, phase_error, render_and_galsim
from tests.scenes.test_reticle_plane import offsets


def main() -> int:
    print(f"machine: {machine_description()}")
    print()
    img, ref, c = render_and_galsim(["camera.width_px=96", "camera.height_px=96"])
    (ee, m), (ee_ref, m_ref) = ee_and_moments(img, c), ee_and_moments(ref, c)
    print("diffraction, default f/2, 13 µm pixels, 0.5 µm pinhole at focus: render / GalSim")
    for r, got, want in zip((1, 2, 3), ee, ee_ref, strict=True):
        print(f"  EE({r} px)  {got:.5f} / {want:.5f}  ({got / want - 1:+.2%})")
    for axis, got, want in zip("xy", m, m_ref, strict=True):
        print(f"  <d{axis}²> (11 × 11 px)  {got:.5f} / {want:.5f} px²  ({got / want - 1:+.2%})")
    print()
    print("the same spot's second moments against GalSim's over render seeds (the draws' Monte Carlo noise)")
    for draws, seeds in ((1 << 19, range(1, 9)), (1 << 23, range(1, 5))):
        ratios = []
        for seed in seeds:
            sets = ["camera.width_px=96", "camera.height_px=96", f"render.seed={seed}",
                    f"render.diffraction_draws={draws}"]  # fmt: skip
            img, ref, c = render_and_galsim(sets)
            ratios.append([g / w - 1 for g, w in zip(ee_and_moments(img, c)[1], ee_and_moments(ref, c)[1],
                                                     strict=True)])  # fmt: skip
        r = np.array(ratios)
        print(f"  2^{draws.bit_length() - 1} draws, seeds {seeds.start}–{seeds.stop - 1}:"
              f"  <dx²> {r[:, 0].min():+.1%} … {r[:, 0].max():+.1%},"
              f"  <dy²> {r[:, 1].min():+.1%} … {r[:, 1].max():+.1%},"
              f"  mean {r[:, 0].mean():+.2%}, {r[:, 1].mean():+.2%}")  # fmt: skip
    print()
    print("resolved point source, f/50, 4 µm pixels: |centroid − GalSim's| per sub-pixel phase (px)")
    errors = [phase_error(j) for j in range(6)]
    print("  " + "  ".join(f"{e:.5f}" for e in errors) + f"   max {max(errors):.5f} (≤ 0.002)")
    print()
    print("reticle plane, 3000″ off, δ = 200 µm: centroid − chief-ray spot (px), vignetting on / off")
    for plane in ("focal", "ccd_conjugate"):
        off, inst = offsets(plane)
        shift = np.array(vignetting_shift_px(inst, at_ccd=True))
        bias = off[True] - off[False]
        print(
            f"  {plane:>13}: on ({off[True][0]:+.4f}, {off[True][1]:+.4f})  off ({off[False][0]:+.4f}, "
            f"{off[False][1]:+.4f})  clipping bias |on − off| {np.hypot(*bias):.4f}  analytic shift "
            f"({shift[0]:+.4f}, {shift[1]:+.4f})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
