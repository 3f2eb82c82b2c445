"""Lens prescriptions: the TOML format, its validation, the shipped lenses and the Zemax importer."""

from __future__ import annotations

import copy
import math

import pytest

from avubench.optics.lens.prescription import load_lens, parse_lens, shipped_lenses
from avubench.optics.lens.zemax import parse_zmx, read_zmx

TRIPLET = {
    "name": "Cooke triplet, f = 50 mm",
    "surface": [
        {"radius_mm": 21.48, "thickness_mm": 2.0, "glass": "N-SK16", "semi_diameter_mm": 7.0},
        {"radius_mm": math.inf, "thickness_mm": 3.0, "glass": "air", "semi_diameter_mm": 7.0, "stop": True},
        {"radius_mm": -30.0, "thickness_mm": 40.0, "glass": "air", "semi_diameter_mm": 7.0, "conic": -0.5,
         "aspheric": [1e-5, -2e-8]},
    ],
}  # fmt: skip


def _with(path: tuple, value: object) -> dict:
    d = copy.deepcopy(TRIPLET)
    target = d
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return d


def test_the_issue_format_parses_in_metres():
    p = parse_lens(TRIPLET)
    s = p.surfaces[0]
    assert (s.radius_m, s.thickness_m, s.semi_diameter_m) == pytest.approx((21.48e-3, 2e-3, 7e-3), rel=1e-15)
    assert s.glass == "N-SK16"
    assert p.stop_index == 1 and math.isinf(p.surfaces[1].radius_m) and p.surfaces[1].curvature == 0.0
    # a4 in mm^-3 → m^-3: the sag at r = 5 mm is the same number of millimetres either way.
    a4, a6 = p.surfaces[2].aspheric
    assert a4 * (5e-3) ** 4 * 1e3 == pytest.approx(1e-5 * 5**4, rel=1e-12)
    assert a6 * (5e-3) ** 6 * 1e3 == pytest.approx(-2e-8 * 5**6, rel=1e-12)
    assert p.vertices_m == pytest.approx((0.0, 2e-3, 5e-3))


def test_to_toml_reads_back_to_the_same_prescription():
    import tomllib

    p = parse_lens(TRIPLET)
    q = parse_lens(tomllib.loads(p.to_toml()))
    assert q.name == p.name
    for a, b in zip(p.surfaces, q.surfaces, strict=True):
        assert a.radius_m == pytest.approx(b.radius_m, rel=1e-14) or math.isinf(a.radius_m)
        assert (a.glass, a.stop, a.conic) == (b.glass, b.stop, b.conic)
        assert a.aspheric == pytest.approx(b.aspheric, rel=1e-14)


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("surface", 1, "stop"), False, r"lens: stop: exactly one surface must be the stop, found 0"),
        (("surface", 0, "stop"), True, r"found 2 \(1, 2\)"),
        (("surface", 0, "glass"), "BK7", r"lens: surface 1: glass: unknown glass 'BK7'"),
        (("surface", 2, "glass"), "N-BK7", r"surface 3: glass: the image space must be air"),
        (("surface", 0, "radius_mm"), 0.0, r"surface 1: radius_mm: 0 is not a radius"),
        (("surface", 0, "radius_mm"), "flat", r"surface 1: radius_mm: a number expected, got 'flat'"),
        (("surface", 1, "thickness_mm"), -1.0, r"surface 2: thickness_mm: must be ≥ 0"),
        (("surface", 1, "thickness_mm"), math.inf, r"surface 2: thickness_mm: a finite number expected"),
        (("surface", 2, "semi_diameter_mm"), 0.0, r"surface 3: semi_diameter_mm: must be > 0"),
        (
            ("surface", 0, "semi_diameter_mm"),
            30.0,
            r"surface 1: semi_diameter_mm: 30.0 mm is beyond the edge",
        ),
        (("surface", 0, "semi_diameter_mm"), KeyError, r"surface 1: semi_diameter_mm: missing"),
        (("surface", 2, "aspheric"), [1e-5, "x"], r"surface 3: aspheric\[1\]: a number expected"),
        (("surface", 2, "stop"), "yes", r"surface 3: stop: true or false expected"),
        (("surface", 0, "radius"), 1.0, r"surface 1: unknown key 'radius'"),
        (("name",), "", r"lens: name: a non-empty string expected"),
        (("surface",), [], r"lens: surface: at least one \[\[surface\]\] table expected"),
        (("focal_mm",), 50.0, r"lens: unknown key 'focal_mm'"),
    ],
)
def test_a_wrong_value_is_refused_in_one_line_naming_surface_and_key(path, value, message):
    with pytest.raises(ValueError, match=message) as e:
        parse_lens(_with(path, value))
    assert "\n" not in str(e.value)


def test_the_shipped_lenses_load_by_name_with_their_source():
    assert {"double-gauss-50", "cooke-triplet-50"} <= set(shipped_lenses())
    for name in shipped_lenses():
        p = load_lens(name)
        assert p.source and len(p.surfaces) >= 3


def test_a_missing_or_oversized_file_is_refused(tmp_path):
    with pytest.raises(
        ValueError, match=r"lens 'nope': no such file, nor a shipped lens \(.*double-gauss-50"
    ):
        load_lens("nope")
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (2 << 20))
    with pytest.raises(ValueError, match=r"big.toml: 2097152 bytes, a lens file is at most"):
        load_lens(big)
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(ValueError, match=r"bad.toml: not a TOML file"):
        load_lens(bad)


# --- Zemax ----------------------------------------------------------------------------------


def test_the_shipped_zmx_twin_imports_to_the_same_prescription():
    from importlib.resources import files

    zmx = files("avubench.optics").joinpath("data/lenses/double-gauss-50.zmx")
    assert zmx.read_bytes()[:2] == b"\xff\xfe"  # UTF-16, as Zemax writes it
    a, b = read_zmx(str(zmx)), load_lens("double-gauss-50")
    assert a.name == b.name
    assert len(a.surfaces) == len(b.surfaces) == 11
    for s, t in zip(a.surfaces, b.surfaces, strict=True):
        assert (s.glass, s.stop, s.conic, s.aspheric) == (t.glass, t.stop, t.conic, t.aspheric)
        assert s.thickness_m == pytest.approx(t.thickness_m, rel=1e-15)
        assert s.semi_diameter_m == pytest.approx(t.semi_diameter_m, rel=1e-15)
        assert s.radius_m == pytest.approx(t.radius_m, rel=1e-14) or math.isinf(s.radius_m) == math.isinf(
            t.radius_m
        )


ZMX = """VERS 140124
MODE SUDS
NAME An asphere, inches
UNIT {unit} X W X CM MR CPMM
SURF 0
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  DISZ INFINITY
SURF 1
  STOP
  TYPE EVENASPH
  CURV 0.05 0 0 0 0 ""
  PARM 1 {parm1}
  PARM 2 1.0E-4
  PARM 3 -2.0E-6
  DISZ 0.2
  GLAS N-BK7 0 0 1.5168 64.17 0 0 0 0 0 0
  DIAM 0.5 1 0 0 1 ""
  CONI -1.2
SURF 2
  TYPE {type2}
  CURV -0.01
  DISZ 2.0
  DIAM 0.5
SURF 3
  TYPE STANDARD
  DISZ 0
"""


def _zmx(unit: str = "MM", parm1: object = 0, type2: str = "STANDARD") -> str:
    return ZMX.format(unit=unit, parm1=parm1, type2=type2)


def test_evenasph_units_and_conic_are_read():
    p = parse_zmx(_zmx(unit="IN"))
    s = p.surfaces[0]
    assert p.name == "An asphere, inches" and s.stop and s.glass == "N-BK7" and p.surfaces[1].glass == "air"
    assert s.radius_m == pytest.approx(20 * 25.4e-3) and s.thickness_m == pytest.approx(0.2 * 25.4e-3)
    assert s.semi_diameter_m == pytest.approx(0.5 * 25.4e-3) and s.conic == -1.2
    # The sag's asphere part at r = 0.3 in, in inches and in metres.
    r_in = 0.3
    sag_in = 1e-4 * r_in**4 - 2e-6 * r_in**6
    r = r_in * 25.4e-3
    assert s.aspheric[0] * r**4 + s.aspheric[1] * r**6 == pytest.approx(sag_in * 25.4e-3, rel=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (_zmx(unit="FURLONG"), r"zmx: line 4: UNIT: one of MM, CM, METER, IN"),
        (_zmx(parm1=0.1), r"zmx: line 9 \(surface 1\): PARM 1: the r² term"),
        (_zmx(type2="TOROIDAL"), r"zmx: line 20 \(surface 2\): TYPE TOROIDAL: only"),
        (_zmx(parm1="x"), r"line 13 \(surface 1\): PARM 1: a number expected"),
        (_zmx().replace("DISZ INFINITY", "DISZ 100"),
         r"\(surface 0\): DISZ: the object must be at infinity"),
        (_zmx().replace("N-BK7", "UNOBTAINIUM"),
         r"zmx: surface 1: glass: unknown glass 'UNOBTAINIUM'"),
        ("SURF 0\n", r"zmx: 1 SURF blocks"),
    ],
)  # fmt: skip
def test_a_bad_zmx_is_refused_in_one_line(text, message):
    with pytest.raises(ValueError, match=message) as e:
        parse_zmx(text)
    assert "\n" not in str(e.value)


def test_an_oversized_zmx_is_refused(tmp_path):
    f = tmp_path / "big.zmx"
    f.write_bytes(b" " * (2 << 20))
    with pytest.raises(ValueError, match=r"big.zmx: 2097152 bytes"):
        load_lens(f)
