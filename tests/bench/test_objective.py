"""``[camera] objective``: the thin lens by default, or a lens prescription whose EFL and entrance
pupil the bench derives (issue 26, the bench side)."""

from __future__ import annotations

import math

import pytest

from avubench.bench.cli import main
from avubench.bench.config import FROM_DERIVED, BenchError, load_bench
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import load_lens

LENS = "double-gauss-50"
SHIPPED = "benches/star-camera-real-objective.toml"


def test_the_default_objective_is_the_thin_lens():
    b = load_bench()
    assert b.camera.objective == "thin" and b.instrument().objective is None
    assert b.camera.focal_length_mm == 50.0 and b.origin_of("camera.focal_length_mm") == "default"


@pytest.mark.parametrize("wavelength_nm", [650.0, 550.0])
def test_a_lens_gives_the_focal_length_and_the_pupil_at_the_source_wavelength(wavelength_nm):
    b = load_bench(set={"camera.objective": LENS, "source.wavelength_nm": wavelength_nm})
    par = paraxial_figures(load_lens(LENS), wavelength_nm)
    assert b.camera.focal_length_mm == pytest.approx(par.efl_m * 1e3, rel=1e-12)
    assert b.camera.entrance_pupil_mm == pytest.approx(par.entrance_pupil_diameter_m * 1e3, rel=1e-12)
    for key in ("camera.focal_length_mm", "camera.entrance_pupil_mm"):
        assert b.origin_of(key) == FROM_DERIVED
    inst = b.instrument()
    assert inst.objective == load_lens(LENS)
    assert inst.camera.focal_length_m == pytest.approx(par.efl_m, rel=1e-12)
    assert inst.entrance_pupil_m == pytest.approx(par.entrance_pupil_diameter_m, rel=1e-12)


def test_the_two_wavelengths_derive_different_focal_lengths():
    # Chromatic: the derivation follows source.wavelength_nm, it is not the file's 50 mm.
    f = [load_bench(set={"camera.objective": LENS, "source.wavelength_nm": w}).camera.focal_length_mm
         for w in (500.0, 700.0)]  # fmt: skip
    assert f[0] != f[1] and all(abs(v - 50.0) < 0.5 for v in f)


@pytest.mark.parametrize(
    "how",
    [
        {"overrides": [f'camera.objective="{LENS}"', "camera.focal_length_mm=50"]},
        {"set": {"camera.objective": LENS, "camera.entrance_pupil_mm": 25.0}},
    ],
)
def test_a_derived_key_set_beside_a_lens_is_refused_in_one_line(how):
    with pytest.raises(BenchError, match=r"camera\.(focal_length|entrance_pupil)_mm = .* is derived from "
                       r"camera\.objective = 'double-gauss-50': leave it out") as info:  # fmt: skip
        load_bench(**how)
    assert "\n" not in str(info.value)


def test_a_derived_key_in_a_bench_file_beside_a_lens_is_refused(tmp_path):
    path = tmp_path / "b.toml"
    path.write_text(f'[camera]\nobjective = "{LENS}"\nfocal_length_mm = 50.0\n', encoding="utf-8")
    with pytest.raises(BenchError, match=r"b\.toml: camera\.focal_length_mm = 50\.0 is derived"):
        load_bench(path)
    # A --set of the shipped bench's own value is refused too: the lens gives it.
    with pytest.raises(BenchError, match=r"is derived from camera\.objective"):
        load_bench(SHIPPED, [f"camera.focal_length_mm={load_bench(SHIPPED).camera.focal_length_mm!r}"])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("camera.objective=no-such-lens", r"camera\.objective = 'no-such-lens': lens 'no-such-lens': no such "
         r"file, nor a shipped lens \(cooke-triplet-50, double-gauss-50\)"),
        ("camera.distortion_k1=0.01", r"camera\.distortion_k1 = 0\.01 does not combine with camera\.obj"),
        ("effects.stray_light=true", r"effects\.stray_light = true does not combine with camera\.objective"),
    ],
)  # fmt: skip
def test_what_a_lens_does_not_combine_with_is_refused_in_one_line(override, message):
    overrides = [] if override.startswith("camera.objective") else [f"camera.objective={LENS}"]
    with pytest.raises(BenchError, match=message) as info:
        load_bench(overrides=[*overrides, override])
    assert "\n" not in str(info.value)


def test_a_bad_lens_file_is_refused_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[[surface]]\nradius_mm = 10.0\n', encoding="utf-8")
    with pytest.raises(BenchError, match=r"camera\.objective = '.*bad\.toml': .*surface 1: thickness_mm: "
                       "missing") as info:  # fmt: skip
        load_bench(set={"camera.objective": str(bad)})
    assert "\n" not in str(info.value)


def test_a_lens_file_by_path_and_its_edits_are_read(tmp_path):
    path = tmp_path / "lens.toml"
    lens = load_lens(LENS)
    path.write_text(lens.to_toml(), encoding="utf-8")
    f = load_bench(set={"camera.objective": str(path)}).camera.focal_length_mm
    assert f == pytest.approx(load_bench(SHIPPED).camera.focal_length_mm, rel=1e-12)
    path.write_text(lens.scaled(2.0).to_toml(), encoding="utf-8")  # the same file, edited: read again
    assert load_bench(set={"camera.objective": str(path)}).camera.focal_length_mm == pytest.approx(2 * f)


def test_a_lens_bench_round_trips_without_its_derived_keys(tmp_path):
    b = load_bench(SHIPPED, ["source.wavelength_nm=600"])
    assert "focal_length_mm" not in b.to_dict()["camera"] and "entrance_pupil_mm" not in b.to_dict()["camera"]
    path = tmp_path / "resolved.toml"
    path.write_text(b.to_toml(), encoding="utf-8")
    again = load_bench(path)
    assert again.camera == b.camera and again.source == b.source
    assert again.resolved_dict() == b.resolved_dict()
    assert again.origin_of("camera.focal_length_mm") == FROM_DERIVED


def test_back_to_the_thin_lens_the_declared_values_return():
    thin = load_bench(SHIPPED).with_values({"camera.objective": "thin"})
    assert thin.camera.focal_length_mm == 50.0 and thin.camera.entrance_pupil_mm == 25.0
    assert thin.origin_of("camera.focal_length_mm") == "default"
    # ... and a thin bench takes them from the user again.
    assert thin.with_values({"camera.focal_length_mm": 60.0}).camera.focal_length_mm == 60.0


def test_the_shipped_bench_by_path_and_by_name(capsys):
    by_path, by_name = load_bench(SHIPPED), load_bench("star-camera-real-objective")
    assert by_path.camera == by_name.camera and by_path.camera.objective == LENS
    assert math.isclose(by_path.camera.focal_length_mm, 50.0788, abs_tol=1e-4)  # lens show's EFL at 650 nm
    # Every other key is the default bench's.
    default, shipped = load_bench().to_dict(), by_path.to_dict()
    changed = {f"{s}.{k}" for s, t in default.items() for k, v in t.items() if shipped[s].get(k) != v}
    assert changed == {"camera.objective", "camera.focal_length_mm", "camera.entrance_pupil_mm"}
    assert main(["bench", "show", SHIPPED]) == 0
    out = capsys.readouterr().out
    line = next(s for s in out.splitlines() if s.startswith("camera.focal_length_mm"))
    assert "50.078790" in line and FROM_DERIVED in line
    assert main(["bench", "show", SHIPPED, "--set", "camera.focal_length_mm=50"]) == 2
    err = capsys.readouterr().err.strip()
    assert "is derived from camera.objective" in err and "\n" not in err
