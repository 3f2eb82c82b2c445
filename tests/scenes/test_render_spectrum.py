"""The render with the source's spectrum, thin lens: each lit sample's diffraction at its own wavelength.

A narrow line at 1300 nm beside a design wavelength of 650 nm must diffract as a single line at
1300 nm does (the Airy pattern scaled by λ/λ₀ = 2), not as 650 nm: the frames' spread within a
fixed radius agrees with the first to the line's own width (±0.4 % in λ) and differs from the
second by far more; and the choice of the clipped pupil's own far field (vignetting) is made for the
spectrum's longest wavelength, as for the single line there. The mirror's coating is off (its
reflectance, at the design wavelength, would only scale the frames).
"""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import load_bench
from avubench.scenes.render import light_centre_px, render_frame

SMALL = [
    "camera.width_px=96",
    "camera.height_px=96",
    "effects.reflectance=false",
    'source.reticle_plane="ccd_conjugate"',
]


def _spread_px(irradiance, radius_px: float = 12.0) -> float:
    """RMS distance (px) of the light within ``radius_px`` of its centre from that centre."""
    im = irradiance.astype(np.float64)
    cx, cy = light_centre_px(im)
    rows, cols = np.indices(im.shape)
    r2 = (cols - cx) ** 2 + (rows - cy) ** 2
    w = np.where(r2 <= radius_px**2, im, 0.0)
    return float(np.sqrt(np.sum(w * r2) / w.sum()))


@pytest.mark.parametrize("trace", ["footprint", "roi"])
def test_a_line_diffracts_at_its_own_wavelength_not_the_design_one(tmp_path, trace):
    line = tmp_path / "line.csv"
    line.write_text("nm, relative_power\n1295, 0\n1300, 1\n1305, 0\n", encoding="utf-8")
    over = [*SMALL, f'render.trace="{trace}"']
    table = load_bench(None, [*over, 'source.spectrum="table"', f"source.spectrum_csv={str(line)!r}"])
    at_1300 = load_bench(None, [*over, "source.wavelength_nm=1300"])
    at_650 = load_bench(None, over)
    s_table, s_1300, s_650 = (
        _spread_px(render_frame(*b.render_inputs()).irradiance) for b in (table, at_1300, at_650)
    )
    # The line's half-width, 5 nm of 1300 (0.4 %), bounds how far its draws' scale strays from 1300 nm's.
    assert s_table == pytest.approx(s_1300, rel=0.004)
    assert s_table - s_650 > 10.0 * abs(s_table - s_1300)


def test_the_wavelengths_are_the_seeds():
    b = load_bench(None, [*SMALL, 'source.spectrum="gaussian"', "source.fwhm_nm=150"])
    inst, settings = b.render_inputs()
    one = render_frame(inst, settings).irradiance
    assert np.array_equal(render_frame(inst, settings).irradiance, one)
    assert not np.array_equal(render_frame(inst, settings, seed=settings.seed + 1).irradiance, one)
    # The spectrum's light is the line's: the frame's power does not depend on the wavelengths drawn.
    mono = render_frame(*load_bench(None, SMALL).render_inputs()).irradiance
    assert one.sum(dtype=np.float64) == pytest.approx(mono.sum(dtype=np.float64), rel=1e-3)
