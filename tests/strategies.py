"""Hypothesis strategies for random bench geometries (angles in rad)."""

from __future__ import annotations

from hypothesis import strategies as st

from avubench.optics.geometry import Geometry
from avubench.optics.units import arcsec, deg

geometries = st.builds(
    Geometry,
    nominal_A=st.floats(deg(-180), deg(180)),
    nominal_h=st.floats(deg(-70), deg(70)),
    nominal_beta=st.floats(deg(-180), deg(180)),
    alpha=st.floats(arcsec(-1000), arcsec(1000)),
    gamma=st.floats(arcsec(-1000), arcsec(1000)),
    beta_f=st.floats(arcsec(-1000), arcsec(1000)),
    ke_A=st.floats(arcsec(-600), arcsec(600)),
    ke_h=st.floats(arcsec(-600), arcsec(600)),
    rho_psi=st.floats(arcsec(-60), arcsec(60)),
    rho_theta=st.floats(arcsec(-60), arcsec(60)),
)

#: Gimbal offsets from the design attitude, rad (up to 0.5°, the spot stays on a 15° field).
offsets = st.tuples(*(st.floats(deg(-0.5), deg(0.5)) for _ in range(3)))

#: Reticle points in the plane conjugate to the CCD, metres.
reticles = st.tuples(st.floats(-2e-3, 2e-3), st.floats(-2e-3, 2e-3))
