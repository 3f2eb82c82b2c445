"""The bench file: defaults, units in key names, round trip, overrides and validation."""

from __future__ import annotations

import re

import pytest

from avubench.bench.config import (
    DEFAULT_BENCH,
    BenchConfig,
    BenchError,
    bench_from_toml,
    bench_table,
    default_toml,
    load_bench,
)

UNIT_SUFFIXES = (
    "_deg",
    "_arcsec",
    "_mm",
    "_um",
    "_nm",
    "_nw",
    "_px",
    "_ms",
    "_e",
    "_e_per_s",
    "_percent",
    "_e_per_dn",
    "_dn",
    "_bits",
    "_s",
    "_arcsec_per_s",
    "_nw_per_m2",
    "_bytes",
    "_ppm",
)


def test_default_bench_loads_and_resolves():
    b = load_bench()
    assert b.origin == "default"
    cam = b.camera_model()
    assert cam.c_px == ((cam.width_px - 1) / 2, (cam.height_px - 1) / 2)
    assert b.gimbal.attitude == "design"
    assert b.gimbal_angles() == b.design_gimbal()


def test_every_key_carries_its_unit():
    for section, specs in BenchConfig.specs().items():
        for key, spec in specs.items():
            if spec.choices:  # a word, not a quantity
                assert spec.unit == "", f"{section}.{key}"
            elif spec.unit == "1":  # dimensionless numbers, said so in their meaning
                assert "dimensionless" in spec.doc, f"{section}.{key}"
            elif spec.unit == "text":  # free text (a serial number, a name), printed as given
                assert not spec.choices, f"{section}.{key}"
            elif spec.unit == "bool":  # an on/off switch
                assert section == "effects" or spec.allowed() == "true or false", f"{section}.{key}"
            else:
                assert key.endswith(UNIT_SUFFIXES), f"{section}.{key}"
                unit = spec.unit.lower().replace("/", "_per_").replace("%", "percent")
                assert key.endswith("_" + unit), f"{section}.{key}: unit {spec.unit}"


def test_resolved_toml_round_trips(tmp_path):
    b = load_bench(overrides=["camera.focal_length_mm=60", "gimbal.offset_phi_arcsec=300"])
    path = tmp_path / "resolved.toml"
    path.write_text(b.to_toml())
    assert load_bench(path).to_dict() == b.to_dict()


def test_a_partial_file_overlays_the_default(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[camera]\nfocal_length_mm = 80.0\n[mounting]\nalpha_arcsec = -12\n")
    b = load_bench(path)
    assert b.camera.focal_length_mm == 80.0
    assert b.mounting.alpha_arcsec == -12.0 and isinstance(b.mounting.alpha_arcsec, float)
    assert b.camera.pixel_pitch_um == load_bench().camera.pixel_pitch_um
    assert b.origin == str(path)


def test_overrides_parse_toml_values_and_words():
    b = load_bench(overrides=["gimbal.attitude=absolute", "gimbal.phi_deg=12.5", "camera.width_px=640"])
    assert b.gimbal.attitude == "absolute" and b.gimbal.phi_deg == 12.5 and b.camera.width_px == 640
    assert b.gimbal_angles().phi == pytest.approx(0.2181661564992912)
    assert b.camera_model().c_px[0] == 319.5


def test_absolute_and_offset_attitudes():
    base = load_bench()
    off = load_bench(overrides=["gimbal.offset_psi_arcsec=3600"])
    d = off.gimbal_angles().psi - base.gimbal_angles().psi
    assert d == pytest.approx(3600 / 206264.80624709636, rel=1e-12)


BAD_OVERRIDES = [
    (
        "camera.focal_length_mm=-5",
        r"camera\.focal_length_mm = -5\.0 is out of range; allowed: 0 < value ≤ 10000 mm",
    ),
    ("camera.focal_length_mm=0", r"camera\.focal_length_mm = 0\.0 is out of range"),
    ("camera.width_px=1.5", r"camera\.width_px = 1\.5 must be an integer; allowed: 2 ≤ value ≤ 65536 px"),
    ("camera.width_px=abc", r"camera\.width_px = 'abc' must be an integer"),
    ("camera.width_px=1", r"camera\.width_px = 1 is out of range"),
    ("mounting.alpha_arcsec=true", r"mounting\.alpha_arcsec = True must be a number"),
    ("mounting.alpha_arcsec=nan", r"mounting\.alpha_arcsec = nan must be finite"),
    (
        "mounting.nominal_h_deg=91",
        r"mounting\.nominal_h_deg = 91\.0 is out of range; allowed: -90 ≤ value ≤ 90 deg",
    ),
    (
        "gimbal.attitude=sideways",
        r"gimbal\.attitude = 'sideways' is not allowed; allowed: one of 'design', 'absolute'",
    ),
    (
        "camera.focal_mm=50",
        r"unknown key 'camera\.focal_mm'; keys of \[camera\]: objective, focal_length_mm, ",
    ),
    (
        "lens.focal_length_mm=50",
        r"unknown section \[lens\]; sections: mounting, mirror, gimbal, camera, source",
    ),
    ("camera.focal_length_mm", r"expected section\.key=value"),
    ("focal_length_mm=50", r"the key must be section\.key"),
]


@pytest.mark.parametrize(("override", "message"), BAD_OVERRIDES)
def test_bad_overrides_give_one_line_naming_the_key(override, message):
    with pytest.raises(BenchError, match=message) as info:
        load_bench(overrides=[override])
    assert "\n" not in str(info.value)


BAD_FILES = [
    ("[camera]\nfocal_length_mm = -1\n", r"camera\.focal_length_mm = -1\.0 is out of range"),
    ("[camera]\nfocal_length_mm = '50'\n", r"camera\.focal_length_mm = '50' must be a number"),
    ("[camera]\nfocal = 50\n", r"unknown key 'camera\.focal'"),
    ("[optics]\nf = 1\n", r"unknown section \[optics\]"),
    ("camera = 5\n", r"\[camera\] must be a table of keys"),
    ("[camera\nfocal_length_mm = 50\n", r"is not valid TOML"),
    (
        "[source]\nwavelength_nm = 10\n",
        r"source\.wavelength_nm = 10\.0 is out of range; allowed: 200 ≤ value ≤ 2000 nm",
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD_FILES)
def test_bad_files_give_one_line_naming_the_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(BenchError, match=message) as info:
        load_bench(path)
    assert "\n" not in str(info.value)
    assert str(path) in str(info.value)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(BenchError, match=r"cannot read bench file '.*nope\.toml': No such file"):
        load_bench(tmp_path / "nope.toml")
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(BenchError, match="is not UTF-8 text"):
        load_bench(binary)


def test_the_shipped_default_is_generated_from_the_declarations():
    # One place declares each value: default.toml is its printout (regenerate it with
    # `python -m avubench.bench.config --write-default`), and reading it back gives the defaults.
    text = DEFAULT_BENCH.read_text(encoding="utf-8")
    assert text == default_toml(), (
        "bench/default.toml is stale: python -m avubench.bench.config --write-default"
    )
    assert load_bench(DEFAULT_BENCH).to_dict() == load_bench().to_dict()
    for section, specs in BenchConfig.specs().items():
        assert f"[{section}]" in text
        for key, spec in specs.items():
            # every key is there: a value, or (an absent optional key) a comment saying what absence means
            form = rf"^# {key} absent: {re.escape(spec.absence)} " if spec.optional else rf"^{key} = "
            assert re.search(form, text, re.M), f"{section}.{key}"


def test_no_sentinels_remain():
    # No −1, 0 or "" that means something else: such keys are optional (absent), and what a 0 still
    # says in a key's meaning is the natural value (no step, an exact passport, any lost share).
    zeros = {
        "render.clipped_pupil_min_px",
        "campaign.sensor_quantum_arcsec",
        "campaign.passport_sigma_arcsec",
    }
    for section, specs in BenchConfig.specs().items():
        for key, spec in specs.items():
            assert "negative" not in spec.doc and "empty" not in spec.doc, f"{section}.{key}"
            assert ("(0:" in spec.doc or "; 0:" in spec.doc) == (f"{section}.{key}" in zeros), (
                f"{section}.{key}"
            )
            if spec.optional:
                assert spec.lo is None or spec.lo >= 0, f"{section}.{key}"  # no room left for a sentinel
    text = DEFAULT_BENCH.read_text(encoding="utf-8")
    assert '= ""' not in text and "= -1" not in text
    shown = load_bench().resolved_dict()
    assert shown["campaign"]["sensor_noise_psi_arcsec"] == shown["campaign"]["sensor_noise_arcsec"] == 1.0
    assert shown["replay"]["raw_width_px"] == 1024 and shown["acceptance"]["test_date"] is None


OLD_STYLE = """
[campaign]
sensor_noise_arcsec = 0.7
sensor_noise_psi_arcsec = -1.0
thermal_arcsec = 2.0
thermal_gamma_arcsec = 0.25
passport_sigma_arcsec = 3.0
passport_h_sigma_arcsec = -1
[replay]
raw_width_px = 0
raw_height_px = 480
[acceptance]
serial_number = ""
operator = "I. Petrov"
test_date = ""
"""


def test_an_old_style_file_loads_unchanged(tmp_path):
    # Written when −1 meant "as the shared key", 0 "the camera's size" and "" "the replay's time".
    path = tmp_path / "old.toml"
    path.write_text(OLD_STYLE, encoding="utf-8")
    for b in (load_bench(path), bench_from_toml(OLD_STYLE, "a frame's header")):
        c = b.campaign
        assert c.sensor_noise_psi_arcsec is None and b.resolved("campaign.sensor_noise_psi_arcsec") == 0.7
        assert c.thermal_gamma_arcsec == 0.25 and b.resolved("campaign.thermal_gamma_arcsec") == 0.25
        assert c.passport_h_sigma_arcsec is None and b.resolved("campaign.passport_h_sigma_arcsec") == 3.0
        assert b.replay.raw_width_px is None and b.resolved("replay.raw_width_px") == b.camera.width_px
        assert b.resolved("replay.raw_height_px") == 480
        assert b.acceptance.test_date is None and b.acceptance.serial_number is None
        assert b.acceptance.operator == "I. Petrov"
        assert b.origin_of("campaign.sensor_noise_psi_arcsec") == "as campaign.sensor_noise_arcsec"
        assert b.origin_of("campaign.thermal_gamma_arcsec") == "file"
        assert b.origin_of("acceptance.test_date") == "absent: the replay's time"
    # The old spelling still works from --set; out of the old range is still refused.
    assert load_bench(overrides=["campaign.thermal_gamma_arcsec=-1"]).campaign.thermal_gamma_arcsec is None
    with pytest.raises(BenchError, match=r"campaign\.thermal_gamma_arcsec = -2\.0 is out of range"):
        load_bench(overrides=["campaign.thermal_gamma_arcsec=-2"])
    # The resolved TOML leaves absent keys out and reads back the same.
    b = load_bench(path)
    assert "sensor_noise_psi_arcsec" not in b.to_toml() and "thermal_gamma_arcsec = 0.25" in b.to_toml()
    assert bench_from_toml(b.to_toml(), "again").to_dict() == b.to_dict()


def test_where_each_value_came_from(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[camera]\nfocal_length_mm = 80.0\n", encoding="utf-8")
    b = load_bench(path, ["camera.width_px=640"], set={"campaign.sensor_noise_arcsec": 0.5})
    assert [b.origin_of(k) for k in ("camera.focal_length_mm", "camera.width_px", "camera.height_px")] == [
        "file",
        "--set",
        "default",
    ]
    assert b.origin_of("campaign.sensor_noise_arcsec") == "set"
    assert b.resolved("campaign.sensor_noise_psi_arcsec") == 0.5
    assert b.resolved("replay.raw_width_px") == 640
    unset = b.with_values({"campaign.sensor_noise_psi_arcsec": 2.0}).with_values(
        {"campaign.sensor_noise_psi_arcsec": None}
    )
    assert unset.campaign.sensor_noise_psi_arcsec is None
    rows = {r[0]: r for r in bench_table(b).rows}
    assert [c.name for c in bench_table(b).columns] == ["key", "value", "from", "unit", "allowed", "meaning"]
    assert rows["campaign.sensor_noise_psi_arcsec"][1:5] == (
        0.5,
        "as campaign.sensor_noise_arcsec",
        "arcsec",
        "0 ≤ value ≤ 3600 arcsec, or absent",
    )
    assert rows["camera.focal_length_mm"][1:3] == (80.0, "file")
    assert len(rows) == sum(len(s) for s in BenchConfig.specs().values())


@pytest.mark.parametrize(
    ("key", "value"),
    [("camera.defocus_um", 30.0), ("effects.vignetting", False), ("render.roi", "full"), ("render.spp", 400)],
)
def test_typed_values_and_their_text_form_agree(key, value):
    from avubench.bench.config import format_override, parse_override

    section, name = key.split(".")
    assert parse_override(format_override(key, value)) == (section, name, value)
    typed, text = load_bench().with_values({key: value}), load_bench(overrides=[format_override(key, value)])
    assert typed.to_dict() == text.to_dict() and getattr(getattr(typed, section), name) == value


def test_typed_values_are_validated_like_a_file():
    with pytest.raises(BenchError, match=r"camera\.pixel_pitch_um = -1\.0 is out of range"):
        load_bench().with_values({"camera.pixel_pitch_um": -1.0})
    with pytest.raises(BenchError, match=r"unknown key 'camera\.pixel'"):
        load_bench().with_values({"camera.pixel": 1.0})


def test_write_default_regenerates_the_shipped_file(tmp_path, monkeypatch, capsys):
    from avubench.bench import config

    target = tmp_path / "default.toml"
    monkeypatch.setattr(config, "DEFAULT_BENCH", target)
    assert config._main(["--write-default"]) == 0
    assert target.read_text(encoding="utf-8") == default_toml() == DEFAULT_BENCH.read_text(encoding="utf-8")
    capsys.readouterr()
    assert config._main([]) == 0 and capsys.readouterr().out == default_toml()


def test_render_settings_come_from_the_render_section_in_one_hop():
    # RenderSettings carries no defaults of its own: every field is the [render] key of its name
    # (roi as full), so a key is declared once, in bench/sections.py.
    import dataclasses

    from avubench.scenes.settings import RenderSettings

    assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(RenderSettings))
    b = load_bench(set={"render.roi": "full", "render.clipped_pupil_min_px": 0.25, "render.spp": 400})
    s = b.render_settings()
    assert s.full and s.clipped_pupil_min_px == 0.25 and s.spp == 400
    fields = {f.name for f in dataclasses.fields(RenderSettings)}
    assert fields == set(BenchConfig.specs()["render"]) - {"roi"} | {"full"}


def test_bench_show_lists_each_switch_with_its_parameters():
    from avubench.bench.sections import SWITCHED

    specs = {f"{s}.{k}": spec for s, table in BenchConfig.specs().items() for k, spec in table.items()}
    keys = [r[0] for r in bench_table(load_bench()).rows]
    assert sorted(keys) == sorted(specs)  # every key once
    for switch, params in SWITCHED.items():
        assert specs[switch].unit == "bool" and all(specs[p].unit != "bool" for p in params)
        at = keys.index(switch)
        assert keys[at + 1 : at + 1 + len(params)] == list(params)
    # the rest keep the file's order
    rest = [k for k in keys if k not in {p for ps in SWITCHED.values() for p in ps}]
    assert rest == [k for k in specs if k in rest]


def test_the_papers_instruments_are_shipped_benches_loaded_by_name(capsys):
    # Issue 25: benches fitted to the paper's table, installed with the package, named by `bench list`.
    from avubench.bench.cli import main
    from avubench.bench.config import shipped_benches

    assert set(shipped_benches()) >= {"paper-instrument-1", "paper-instrument-2"}
    one = load_bench("paper-instrument-1")
    assert one.origin.endswith("paper-instrument-1.toml") and one.campaign.sensor_noise_arcsec == 0.0
    assert one.campaign.wander_alpha_arcsec > 0.5 and one.resolved("campaign.thermal_gamma_arcsec") > 1.5
    assert load_bench("paper-instrument-2").campaign.wander_gamma_arcsec > 1.0
    # Only what the fit changed differs from the default bench.
    default = load_bench().to_dict()
    changed = {f"{s}.{k}" for s, t in one.to_dict().items() for k, v in t.items() if default[s].get(k) != v}
    fitted = ("sensor_noise_arcsec", "sensor_noise_psi_arcsec", "wander_alpha_arcsec", "wander_gamma_arcsec",
              "thermal_arcsec", "thermal_gamma_arcsec")  # fmt: skip
    assert changed == {f"campaign.{k}" for k in fitted}
    assert main(["bench", "list"]) == 0
    listed = capsys.readouterr().out
    assert "paper-instrument-1" in listed and "The paper's instrument 2" in listed
    # A name that is neither a file nor a shipped bench: one line naming the shipped ones.
    with pytest.raises(BenchError, match="nor a shipped bench: paper-instrument-1"):
        load_bench("paper-instrument-9")
