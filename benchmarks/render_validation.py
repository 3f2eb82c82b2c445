"""The render against its analytic references: the figures quoted in docs/RENDER.md.

Run: ``.venv/bin/python benchmarks/render_validation.py``

On a 160 × 160 CCD of the default objective, at 67² samples per pixel (the tests' settings):
the position grid (75 frames: 5 × 5 mirror tilts over the field at 3 defocus values), the
default pinhole at the 3 defocus values, the flux lost to vignetting against the beam's
geometric overlap, the flux against the source's power times that overlap (energy conservation,
on the default CCD), and the coatings' reflectance against Fresnel's equations.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.config import load_bench
from avubench.bench.output.machine import machine_description
from avubench.scenes.materials import conductor_ior, normal_reflectance
from avubench.scenes.render import render_frame
from avubench.scenes.validate import POSITION_GRID, geometric_fraction, position_error, position_grid

SMALL = ["camera.width_px=160", "camera.height_px=160", "render.spp=4489", "sensor_models.diffraction=false"]


def bench(*overrides: str):
    return load_bench(overrides=[*SMALL, *overrides])


def flux(b) -> float:
    return float(render_frame(*b.render_inputs()).irradiance.astype(np.float64).sum())


def main() -> int:
    print(f"machine: {machine_description()}")
    grid = position_grid(*bench().render_inputs())
    print(f"\nposition, Gaussian reticle, {len(grid['cases'])} frames over the field at defocus", end=" ")
    print(f"{POSITION_GRID['defocus_um']} µm: max {grid['max_px']:.5f} px, RMS {grid['rms_px']:.5f} px")
    for d in POSITION_GRID["defocus_um"]:
        err, _ = position_error(
            *bench("effects.vignetting=false", f"camera.defocus_um={d}", "gimbal.offset_phi_arcsec=800",
                  "gimbal.offset_psi_arcsec=-800").render_inputs(),
            n_sub=32,
        )  # fmt: skip
        print(f"position, default pinhole, defocus {d:+.0f} µm: {err:.5f} px")
    print("\nvignetting: rendered flux / unclipped flux against the geometric overlap")
    unclipped = flux(bench("effects.reflectance=false", "effects.vignetting=false"))
    for label, ov in [
        ("disk mirror 25 mm off the beam", ["mirror.offset_x_mm=25"]),
        ("20 mm mirror, 25 mm beam", ["mirror.diameter_mm=20"]),
        (
            "20 mm square mirror, 8 mm off",
            ['mirror.shape="square"', "mirror.diameter_mm=20", "mirror.offset_y_mm=8"],
        ),
        ("3000″ tilt: the return shears off the pupil", ["gimbal.offset_phi_arcsec=3000"]),
    ]:
        b = bench("effects.reflectance=false", *ov)
        got, want = flux(b) / unclipped, geometric_fraction(b.instrument())
        print(f"  {label:<46} {got:.4f} vs {want:.4f} ({(got / want - 1) * 100:+.2f} %)")
    print("\nenergy: rendered flux / source power against the geometric overlap (default 1024² CCD,")
    print("Gaussian reticle, 199² samples a pixel: the flux's render noise 0.04 %)")
    for label, ov in [
        ("3000″ on ψ: the spot 110 px off axis", ["gimbal.offset_psi_arcsec=3000"]),
        ("3000″ on φ", ["gimbal.offset_phi_arcsec=3000"]),
    ]:
        b = load_bench(
            overrides=[
                SMALL[-1],
                "effects.reflectance=false",
                'source.reticle_shape="gaussian"',
                "render.spp=39601",
                *ov,
            ]
        )
        inst = b.instrument()
        got = flux(b) * inst.camera.pixel_pitch_m**2 / (b.source.power_nw * 1e-9)
        want = geometric_fraction(inst)
        print(f"  {label:<46} {got:.4f} vs {want:.4f} ({(got / want - 1) * 100:+.2f} %)")
    print("\nreflectance at 650 nm: rendered flux ratio against ((n−1)² + k²)/((n+1)² + k²)")
    perfect = flux(bench("effects.reflectance=false"))
    for m in ("Al", "Ag", "Au", "Cu", "Cr"):
        got = flux(bench(f'mirror.material="{m}"')) / perfect
        want = normal_reflectance(*conductor_ior(m, 650.0))
        print(f"  {m}: {got:.5f} vs {want:.5f} ({(got / want - 1) * 100:+.3f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
