"""``avubench lens show`` and ``lens list`` (issue 26): the prescription, its paraxial figures, a drawing."""

from __future__ import annotations

import json

import pytest

from avubench.bench.cli import main
from avubench.optics.lens.paraxial import paraxial_figures
from avubench.optics.lens.prescription import load_lens


def test_lens_show_prints_the_paraxial_figures_and_writes_the_drawing(tmp_path, capsys):
    assert main(["lens", "show", "cooke-triplet-50", "--out", str(tmp_path), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    par = paraxial_figures(load_lens("cooke-triplet-50"), 650.0)
    assert shown["paraxial"]["effective focal length (EFL)"] == pytest.approx(par.efl_m * 1e3, rel=1e-12)
    assert shown["paraxial_units"]["f-number"] == "" and len(shown["surfaces"]) == 6
    assert [s["stop"] for s in shown["surfaces"]].count(True) == 1
    assert json.loads((tmp_path / "lens.json").read_text()) == shown
    assert (tmp_path / "lens.png").read_bytes().startswith(b"\x89PNG")
    assert "paraxial figures at 650 nm" in (tmp_path / "lens.html").read_text()
    # The terminal's tables name the figures the issue asks for.
    assert main(["lens", "show", "double-gauss-50", "--wavelength-nm", "550"]) == 0
    out = capsys.readouterr().out
    for words in (
        "effective focal length (EFL)",
        "back focal length",
        "f-number",
        "entrance pupil",
        "exit pupil",
    ):
        assert words in out
    assert main(["lens", "list"]) == 0
    assert capsys.readouterr().out.split() == ["cooke-triplet-50", "double-gauss-50"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["lens", "show", "no-such-lens"], "no such file, nor a shipped lens"),
        (["lens", "show", "cooke-triplet-50", "--wavelength-nm", "nan"], "--wavelength-nm must be between"),
    ],
)
def test_a_bad_lens_is_one_line(argv, message, capsys, tmp_path):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_lens_file_that_is_not_toml_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n[[surface]\n")
    assert main(["lens", "show", str(bad)]) == 2
    assert "not a TOML file" in capsys.readouterr().err
