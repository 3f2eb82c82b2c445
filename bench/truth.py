"""The truth record: the exact state behind every simulated output, as a flat JSON object.

Every later output (EXR header, JSON sidecar, dataset manifest row) carries it. Keys carry
their units; angles of the bench are in the bench file's units; pixel positions follow
METHOD.md §7 (column, row; integer at pixel centres). ``returned_fraction`` is the share of the
source's beam that the mirror and the pupil send back (:mod:`avubench.scenes.lit`; 1 with
vignetting off), and ``spot_lit`` says whether any of it lands on the CCD: a spot can be in the
frame (``spot_in_frame``) and dark.

The record reproduces its own spot: the camera is ``focal_length_mm`` (f, which also places
the reticle's collimating plane), ``image_distance_mm`` (the lens-to-CCD distance ``f + δ``,
the plate scale of METHOD.md §7; ``f`` when ``defocus_on`` is false), ``pixel_pitch_um``, the
principal point and the distortion; ``defocus_um`` is the bench's CCD defocus δ, applied only
when ``defocus_on``. ``reticle_plane`` says where the reticle sits (``source.reticle_plane``),
``reticle_distance_mm`` its distance behind the lens (``f`` in the focal plane, about ``f − δ``
conjugate to the CCD); ``return_shift_x_px``, ``return_shift_y_px`` how far the return's
geometry moves the spot's centroid off ``spot_x_px, spot_y_px`` (the chief ray): for a focal
reticle the clipping's bias, the beam's cos⁴ profile weighting it (without vignetting, the sheared
profile's own, a little), the sharp image's offset ``k·h`` for a conjugate one
(:func:`avubench.scenes.lit.vignetting_shift_px`; NaN when nothing comes back).

A rendered frame's record (:mod:`avubench.bench.studies.render_job`: its EXR header, JSON sidecar
and dataset manifest row) adds the frame's second truth, the centre of its noise-free light on the
CCD, ``light_x_px``, ``light_y_px`` (:func:`avubench.scenes.render.light_centre_px`): the truth an
algorithm's centroid is judged by, where ``spot_x_px, spot_y_px`` is the one the solver needs
(their difference is the return's shift, about ``return_shift_x_px, return_shift_y_px``).

What the optics were: ``objective`` (``camera.objective``: ``"thin"``, a shipped lens's name or a
lens file's path as the bench wrote it), ``spectrum`` (``source.spectrum``), and the SHA-256 of
the tables the frame was made with, so that a set records the bytes and not only their paths:
``spectrum_csv_sha256`` (the spectrum's table, the shipped red LED's where ``spectrum = "table"``
names none; null for a line or a Gaussian) and ``quantum_efficiency_csv_sha256`` (null for the
scalar QE).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from avubench.bench.config import BenchConfig
from avubench.optics.forward import SpotPrediction, predict_spot
from avubench.optics.geometry import GimbalAngles
from avubench.optics.units import MM, to_arcsec, to_deg
from avubench.scenes.layout import layout
from avubench.scenes.lit import returned_fraction_at, vignetting_shift_px
from avubench.scenes.source import CollimatedSource

__all__ = ["TRUTH_SCHEMA", "truth_record"]


def _table_sha256(name: str | Path | None) -> str | None:
    """The SHA-256 of the table file ``name`` (None for none), read afresh for each record: a table
    rewritten within a timestamp's granularity must not keep an old hash (the files are small,
    1 MiB at most)."""
    if name is None:
        return None
    from avubench.bench.output.files import sha256_file

    return sha256_file(name)


#: Version tag of the record's layout.
TRUTH_SCHEMA = "avubench.truth/1"


def truth_record(
    bench: BenchConfig, gimbal: GimbalAngles | None = None, spot: SpotPrediction | None = None
) -> dict[str, Any]:
    """The truth record for ``bench`` at gimbal angles ``gimbal`` (rad; default: the bench's own).

    ``spot`` is the analytic prediction at that state; it is computed when not given.
    """
    g = bench.gimbal_angles() if gimbal is None else gimbal
    cam = bench.camera_model()
    if spot is None:
        spot = predict_spot(bench.geometry(), g, cam, bench.reticle_m())
    m, k, gs, c, s = bench.mounting, bench.mirror, bench.gimbal, bench.camera, bench.source
    cx, cy = cam.c_px
    inst = bench.instrument(g)
    lit = returned_fraction_at(inst)
    source = CollimatedSource.of(inst, layout(inst))
    reticle_mm = (source.reticle_distance_m or inst.source.reticle.focal_length_m) / MM
    shift = vignetting_shift_px(inst)
    return {
        "schema": TRUTH_SCHEMA,
        "alpha_arcsec": m.alpha_arcsec,
        "gamma_arcsec": m.gamma_arcsec,
        "beta_f_arcsec": m.beta_f_arcsec,
        "nominal_A_deg": m.nominal_A_deg,
        "nominal_h_deg": m.nominal_h_deg,
        "nominal_beta_deg": m.nominal_beta_deg,
        "ke_A_arcsec": k.ke_A_arcsec,
        "ke_h_arcsec": k.ke_h_arcsec,
        "ke_diameter_mm": k.diameter_mm,
        "ke_distance_mm": k.distance_mm,
        "rho_psi_arcsec": gs.rho_psi_arcsec,
        "rho_theta_arcsec": gs.rho_theta_arcsec,
        "gimbal_phi_deg": to_deg(g.phi),
        "gimbal_psi_deg": to_deg(g.psi),
        "gimbal_theta_deg": to_deg(g.theta),
        "focal_length_mm": c.focal_length_mm,
        "defocus_um": c.defocus_um,
        "defocus_on": bool(bench.effects.defocus),
        "image_distance_mm": cam.image_distance_m / MM,
        "entrance_pupil_mm": c.entrance_pupil_mm,
        "pixel_pitch_um": c.pixel_pitch_um,
        "width_px": c.width_px,
        "height_px": c.height_px,
        "cx_px": cx,
        "cy_px": cy,
        "distortion_k1_k2_p1_p2_k3": list(cam.distortion),
        "reticle_x_um": s.reticle_x_um,
        "reticle_y_um": s.reticle_y_um,
        "reticle_diameter_um": s.reticle_diameter_um,
        "wavelength_nm": s.wavelength_nm,
        "objective": c.objective,
        "spectrum": s.spectrum,
        "spectrum_csv_sha256": _table_sha256(s.spectrum_table()),
        "quantum_efficiency_csv_sha256": _table_sha256(bench.sensor.quantum_efficiency_csv),
        "reticle_plane": s.reticle_plane,
        "reticle_distance_mm": reticle_mm,
        "return_shift_x_px": shift[0],
        "return_shift_y_px": shift[1],
        "phi_pzs_arcsec": to_arcsec(spot.phi_pzs),
        "psi_pzs_arcsec": to_arcsec(spot.psi_pzs),
        "spot_x_px": spot.spot_px[0],
        "spot_y_px": spot.spot_px[1],
        "spot_in_frame": cam.in_frame(spot.spot_px),
        "returned_fraction": lit,
        "spot_lit": bool(lit > 0.0 and cam.in_frame(spot.spot_px)),
    }
