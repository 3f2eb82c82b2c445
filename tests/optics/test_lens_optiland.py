"""The lens tracer against an independent lens code (optiland): both shipped designs, axis,
mid-field and corner of the default CCD (tests/optics/lens_reference.py builds the cases).

Tolerances (the issue's): EFL, BFL (and the other paraxial figures) to 1e-6 relative; the real
chief ray's image to 0.001 px; the spot's centroid to 1 % of its RMS radius, its RMS radius to 1 %;
the same rays stopped by the same apertures; the PSF (the far field of the pupil function) against
optiland's FFT PSF: its encircled energy at 1, 2, 3 px about the chief ray's image to 1 % and its
centroid to 0.002 px (within 5 px of the chief ray's image; tests/optics/lens_reference.py); with the
shipped red LED's spectrum, the polychromatic centroid and the corner's lateral colour to 0.002 px.
"""

from __future__ import annotations

import pytest

pytest.importorskip("optiland")

from tests.optics.lens_reference import DESIGNS, validation_rows

#: optiland's numba kernels warn from numba's own internal checks (NumbaIRAssumptionWarning) when
#: they compile; that is numba's matter, not the comparison's.
pytestmark = pytest.mark.filterwarnings("ignore::numba.core.errors.NumbaIRAssumptionWarning")


@pytest.fixture(scope="module", params=DESIGNS)
def rows(request):
    return validation_rows(request.param)


def test_every_figure_matches_optiland(rows):
    bad = [f"{r.design} {r.quantity}: {r.ours} vs {r.reference} ({r.difference:+.3g} {r.unit})" for r in rows
           if not r.holds]  # fmt: skip
    assert not bad, "\n".join(bad)
    quantities = {r.quantity for r in rows}
    assert {"EFL", "BFL", "corner: chief ray y (from the axis)", "corner: spot RMS radius"} <= quantities
    assert {"corner: PSF encircled energy, 1 px", "mid-field: PSF centroid y"} <= quantities


def test_coma_moves_the_psf_off_the_chief_ray(rows):
    # Off the axis the PSF's centroid leaves the chief ray's image by far more than the tolerance
    # (the comparison can tell a sign or a scale), and the corner's PSF is wider than the axis's.
    by = {r.quantity: r for r in rows}
    assert abs(by["mid-field: PSF centroid y"].reference) > 10 * by["mid-field: PSF centroid y"].tolerance
    assert (
        by["corner: PSF encircled energy, 1 px"].reference < by["axis: PSF encircled energy, 1 px"].reference
    )


def test_the_corner_is_off_axis_and_vignetted(rows):
    by = {r.quantity: r for r in rows}
    assert by["corner: chief ray x (from the axis)"].ours > 500.0  # px: the CCD's corner
    assert by["corner: rays through"].ours < by["axis: rays through"].ours


def test_the_spectrum_rows_see_the_glasses_dispersion(rows):
    by = {r.quantity: r for r in rows}
    for axis in "xy":
        assert by[f"axis: polychromatic centroid {axis}"].holds
        # Lateral colour at the corner: well above the tolerance, so a trace at one wavelength would fail.
        assert by[f"corner: lateral colour {axis}, C − F line"].ours > 0.02
        led = next(r for q, r in by.items() if q.startswith(f"corner: lateral colour {axis}, 6"))
        assert led.ours > 0.01
