"""The truth record reproduces its own spot from its fields alone (issue 12, item 3)."""

from __future__ import annotations

import json

import pytest

from avubench.bench.config import load_bench
from avubench.bench.studies.dataset import offsets_for_spot
from avubench.bench.truth import truth_record
from avubench.optics.camera import Camera
from avubench.optics.forward import predict_spot
from avubench.optics.geometry import Geometry, GimbalAngles
from avubench.optics.units import ARCSEC, DEG, MM, UM


def spot_from_record(t: dict) -> tuple[float, float]:
    """The analytic spot (px) rebuilt from a truth record's fields and the project's optics only."""
    geom = Geometry(
        nominal_A=t["nominal_A_deg"] * DEG,
        nominal_h=t["nominal_h_deg"] * DEG,
        nominal_beta=t["nominal_beta_deg"] * DEG,
        alpha=t["alpha_arcsec"] * ARCSEC,
        gamma=t["gamma_arcsec"] * ARCSEC,
        beta_f=t["beta_f_arcsec"] * ARCSEC,
        ke_A=t["ke_A_arcsec"] * ARCSEC,
        ke_h=t["ke_h_arcsec"] * ARCSEC,
        rho_psi=t["rho_psi_arcsec"] * ARCSEC,
        rho_theta=t["rho_theta_arcsec"] * ARCSEC,
    )
    g = GimbalAngles(t["gimbal_phi_deg"] * DEG, t["gimbal_psi_deg"] * DEG, t["gimbal_theta_deg"] * DEG)
    f = t["focal_length_mm"] * MM
    cam = Camera(
        focal_length_m=f,
        pixel_pitch_m=t["pixel_pitch_um"] * UM,
        width_px=t["width_px"],
        height_px=t["height_px"],
        cx_px=t["cx_px"],
        cy_px=t["cy_px"],
        distortion=tuple(t["distortion_k1_k2_p1_p2_k3"]),
        defocus_m=t["image_distance_mm"] * MM - f,
    )
    reticle = (t["reticle_x_um"] * UM, t["reticle_y_um"] * UM)
    return predict_spot(geom, g, cam, reticle).spot_px


@pytest.mark.parametrize("defocus", [True, False])
def test_the_record_alone_reproduces_its_spot_at_the_field_edge(defocus):
    bench = load_bench(
        overrides=[
            f"effects.defocus={str(defocus).lower()}",
            "camera.defocus_um=400",
            "source.reticle_x_um=90",
        ]
    )
    d_phi, d_psi = offsets_for_spot(bench, (1010.0, 15.0))  # near the corner of the 1024² CCD
    t = json.loads(json.dumps(truth_record(bench, bench.gimbal_angles().offset(d_phi, d_psi, 0.0))))
    assert t["defocus_um"] == 400.0 and t["defocus_on"] is defocus
    assert t["image_distance_mm"] == pytest.approx(50.4 if defocus else 50.0, abs=1e-12)
    x, y = spot_from_record(t)
    assert abs(x - t["spot_x_px"]) < 1e-6 and abs(y - t["spot_y_px"]) < 1e-6
    # The plate scale matters: taken as f, the defocused record would be off by δ/f × the offset.
    if defocus:
        t_f = {**t, "image_distance_mm": t["focal_length_mm"]}
        x_f, _ = spot_from_record(t_f)
        assert abs(x_f - t["spot_x_px"]) > 1.0  # 400 µm / 50 mm × 500 px = 4 px


def test_the_record_says_where_the_reticle_sits():
    common = ["gimbal.offset_phi_arcsec=3000", "camera.defocus_um=200"]
    focal = truth_record(load_bench(overrides=common))
    conj = truth_record(load_bench(overrides=[*common, "source.reticle_plane=ccd_conjugate"]))
    f = focal["focal_length_mm"]
    assert focal["reticle_plane"] == "focal" and focal["reticle_distance_mm"] == f
    assert conj["reticle_plane"] == "ccd_conjugate"
    assert f - 0.21 < conj["reticle_distance_mm"] < f - 0.2  # f − δ, less the return path's share
    # The sharp return's offset k·h is larger than the defocused one's clipping bias k·a.
    assert abs(conj["return_shift_x_px"]) > abs(focal["return_shift_x_px"]) > 0.1
    json.dumps(conj, allow_nan=False)


def test_the_record_names_the_objective_and_hashes_the_tables_the_frame_was_made_with(tmp_path):
    import hashlib

    from avubench.optics.spectrum import shipped_spectrum

    plain = truth_record(load_bench())
    assert (plain["objective"], plain["spectrum"]) == ("thin", "mono")
    assert plain["spectrum_csv_sha256"] is None and plain["quantum_efficiency_csv_sha256"] is None
    led = truth_record(load_bench(overrides=['source.spectrum="table"']))
    assert led["spectrum_csv_sha256"] == hashlib.sha256(shipped_spectrum().read_bytes()).hexdigest()
    qe = tmp_path / "qe.csv"
    qe.write_text("nm, qe\n400, 0.5\n900, 0.7\n", encoding="utf-8")
    own = truth_record(load_bench(overrides=[f"sensor.quantum_efficiency_csv={str(qe)!r}"]))
    assert own["quantum_efficiency_csv_sha256"] == hashlib.sha256(qe.read_bytes()).hexdigest()
    qe.write_text("nm, qe\n400, 0.5\n900, 0.8\n", encoding="utf-8")  # the same path, other bytes
    again = truth_record(load_bench(overrides=[f"sensor.quantum_efficiency_csv={str(qe)!r}"]))
    assert again["quantum_efficiency_csv_sha256"] != own["quantum_efficiency_csv_sha256"]
    lens = truth_record(load_bench("star-camera-real-objective"))
    assert lens["objective"] == "double-gauss-50"
