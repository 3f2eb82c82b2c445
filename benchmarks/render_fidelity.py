"""The render's fidelity figures of issue 12, as docs/RENDER.md quotes them.

Run: ``.venv/bin/python benchmarks/render_fidelity.py [--plot DIR]`` (GalSim needed: the ``test``
extra; ``--plot`` also writes ``DIR/clipped_pupil.png``: the lit pupil, the render's and GalSim's
spot on a log scale, and cuts through it beside the full pupil's Airy draws)

1. Diffraction against GalSim (``galsim.Airy`` ⊗ ``galsim.TopHat``, drawn with its pixel):
   encircled energy at 1, 2, 3 px and the second moments, default f/2 objective and 13 µm
   pixels, 0.5 µm pinhole at focus; then the whole-frame centroid of a resolved point source
   (f/50, 4 µm pixels) against GalSim's on the same frame, at six sub-pixel phases. The tests'
   own cases (``tests/scenes/test_diffraction.py``), printed.
2. The clipped pupil's own far field (``tests/scenes/test_farfield.py``'s cases): the full
   circle through the table against the exact Airy encircled energy; the lit pupil's lost share
   against the forward trace and two disks; a resolved point source with 27 % of the pupil
   sheared off against GalSim's optical PSF of that pupil (``pupil_plane_im``), with the full
   pupil's Airy draws for contrast; its whole-frame centroid against GalSim's at two phases.
3. Where the reticle sits (``tests/scenes/test_reticle_plane.py``'s case: 3000″ off the design
   attitude, 200 µm of defocus, a Gaussian reticle spot): the render's centroid off the chief
   ray, vignetting on and off, against the analytic lit-pupil shift, for both planes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import math

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.scenes.layout import layout
from avubench.scenes.lit import lit_pupil, vignetting_shift_px
from tests.scenes.test_diffraction import ee_and_moments, phase_error, render_and_galsim
from tests.scenes.test_farfield import (
    RADII,
    RESOLVED,
    centred_centroids,
    clipped_point_source,
    full_circle_errors,
    lit_pupil_shares,
)
from tests.scenes.test_reticle_plane import offsets


def plot_clipped(path: Path, mask: np.ndarray, img: np.ndarray, ref: np.ndarray, airy: np.ndarray, c) -> None:
    """The clipped point source: its lit pupil, the render and GalSim (log scale), and cuts."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, y = round(c[0]), round(c[1])
    h = 40
    box = (slice(y - h, y + h + 1), slice(x - h, x + h + 1))
    fig, ax = plt.subplots(1, 4, figsize=(17, 4))
    ax[0].imshow(mask, origin="upper", cmap="gray", extent=(-1, 1, 1, -1))
    ax[0].set_title("lit pupil (X_PO →, Y_PO ↓), pupil radii")
    lo = 1e-6
    for a, im, title in ((ax[1], img, "render, lit pupil's draws"), (ax[2], ref, "GalSim OpticalPSF")):
        shown = a.imshow(np.log10(np.maximum(im[box], lo)), origin="upper", vmin=-6, vmax=-1.5,
                         extent=(-h - 0.5, h + 0.5, h + 0.5, -h - 0.5))  # fmt: skip
        a.set_title(f"{title}: log10 flux/px", fontsize=10)
        a.set_xlabel("column − spot, px")
    fig.colorbar(shown, ax=ax[2])
    d = np.arange(-h, h + 1)
    for im, style, label in (
        (img, "-", "render, lit pupil"),
        (ref, "--", "GalSim"),
        (airy, ":", "render, full pupil's Airy"),
    ):
        ax[3].semilogy(d, np.maximum(im[y, x - h : x + h + 1], lo), style, label=f"{label}: row")
        ax[3].semilogy(
            d, np.maximum(im[y - h : y + h + 1, x], lo), style, label=f"{label}: column", alpha=0.6
        )
    ax[3].set_xlabel("px from the spot")
    ax[3].set_title("cuts through the spot")
    ax[3].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def clipped_pupil(plot: Path | None = None) -> None:
    """Section 2 of the module docstring, printed (and plotted into ``plot``)."""
    print("clipped pupil: the full circle through the table, draws' EE − Airy's (2^22 draws)")
    print("  radius (λz/D)  " + "  ".join(f"{r:>8g}" for r in RADII))
    for unit in (0.1, 8.0):
        errs, ff = full_circle_errors(unit)
        print(
            f"  unit {unit:>4} px    "
            + "  ".join(f"{e:+.1e}" for e in errs)
            + f"   (τ = {ff.tail_fraction:.5f})"
        )
    lost, forward, disks = lit_pupil_shares()
    print(
        f"  lost share of the sheared 1 mm pupil: lit_pupil {lost:.4f}, forward trace {forward:.4f},"
        f" two disks {disks:.4f}"
    )
    print()
    print("clipped point source (f/50, 4 µm pixels, 27 % sheared off), 2^22 draws: render / GalSim")
    (_, img), ref, (_, full), c = clipped_point_source()
    got, want, airy = ee_and_moments(img, c), ee_and_moments(ref, c), ee_and_moments(full, c)
    if plot is not None:
        inst = load_bench(overrides=RESOLVED).instrument()
        plot_clipped(plot / "clipped_pupil.png", lit_pupil(inst, layout(inst), 256), img, ref, full, c)
    for i, r in enumerate((1, 2, 3)):
        g, w, a = got[0][i], want[0][i], airy[0][i]
        print(
            f"  EE({r} px)  {g:.5f} / {w:.5f}  ({g / w - 1:+.2%});"
            f"  full pupil's Airy draws {a:.5f} ({a / w - 1:+.1%})"
        )
    for i, axis in enumerate("xy"):
        g, w, a = got[1][i], want[1][i], airy[1][i]
        print(
            f"  <d{axis}²> (11 × 11 px)  {g:.4f} / {w:.4f} px²  ({g / w - 1:+.2%});"
            f"  full pupil's Airy draws {a:.4f} ({a / w - 1:+.1%})"
        )
    print()
    print(
        "the same spot at the frame's centre: whole-frame centroid − GalSim's (px), seeds 1–3 and their mean"
    )
    for phase in (0, 2):
        cents, want_c, f = centred_centroids(phase)
        errs = [math.hypot(*(cc - want_c)) for cc in cents]
        mean = math.hypot(*(cents.mean(axis=0) - want_c))
        truth = math.hypot(*(want_c - np.array(f.spots["main"])))
        print(
            f"  phase ({phase / 3:.3f}, {-phase / 6:.3f}) px:  " + "  ".join(f"{e:.5f}" for e in errs)
            + f"   mean {mean:.5f} (≤ 0.002);  GalSim's − truth {truth:.5f}"
        )  # fmt: skip


def main() -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", type=Path, metavar="DIR", help="also write DIR/clipped_pupil.png")
    args = ap.parse_args()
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
    clipped_pupil(args.plot)
    print()
    print("reticle plane, 3000″ off, δ = 200 µm, 199² samples a pixel: centroid − chief-ray spot (px)")
    print("against the analytic shift (scenes.lit.vignetting_shift_px), vignetting on / off")
    for plane in ("focal", "ccd_conjugate"):
        off, inst = offsets(plane, "render.spp=39601")
        row = []
        for vig in (True, False):
            got, want = off[vig], np.array(vignetting_shift_px(inst[vig]))
            rel = np.hypot(*(got - want)) / np.hypot(*want)
            row.append(f"({got[0]:+.4f}, {got[1]:+.4f}) vs ({want[0]:+.4f}, {want[1]:+.4f}) ({rel:.2%})")
        print(f"  {plane:>13}: on {row[0]}  off {row[1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
