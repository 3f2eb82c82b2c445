"""Anyone's centroid algorithm through the pipeline: Python plug-ins, registered ones, outside programs."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap
from importlib.metadata import EntryPoint

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.studies.methods import method_of
from avubench.pipeline import plugins
from avubench.pipeline.measure import measure
from avubench.pipeline.plugins import Plugin, resolve_method
from avubench.scenes.detector import detect_frame
from avubench.scenes.render import render_frame

HERE = "tests.pipeline.plugin_examples"
SMALL = ["camera.width_px=96", "camera.height_px=96", "render.spp=529"]


@pytest.fixture(scope="module")
def frame():
    bench = load_bench(overrides=SMALL)
    inst = bench.instrument()
    rendered = render_frame(*bench.render_inputs())
    return bench, inst, detect_frame(inst, rendered.irradiance, rendered.seed).dn


def test_a_plug_in_sees_the_frame_in_dn_and_the_detected_candidate(frame):
    _, inst, dn = frame
    seen = {}

    def spy(f, hint):
        seen["frame"], seen["hint"] = f, hint
        return hint

    m = measure(dn, inst, Plugin("spy", spy))
    assert seen["frame"].dtype == np.float64 and np.array_equal(seen["frame"], dn)  # DN, not electrons
    assert seen["hint"] == (m.spot.x, m.spot.y) and (m.centroid.x, m.centroid.y) == seen["hint"]


def test_a_biased_plug_in_costs_its_bias_in_alpha(frame):
    # A +0.1 px bias in x is 0.1 × 26.8″ = 2.68″ in α through the exact solver (half a pixel's angle).
    _, inst, dn = frame
    fair = measure(dn, inst, resolve_method(f"{HERE}:unbiased"))
    bias = measure(dn, inst, resolve_method(f"{HERE}:biased"))
    assert bias.centroid.x - fair.centroid.x == pytest.approx(0.1, abs=1e-12)
    assert fair.centroid.sigma_x == 0.02 and bias.centroid.method == f"{HERE}:biased"
    d_alpha = bias.solution.solutions["exact"].alpha_arcsec - fair.solution.solutions["exact"].alpha_arcsec
    assert d_alpha == pytest.approx(2.68, abs=0.05)


@pytest.mark.parametrize(
    ("name", "why"), [("broken", "lost its calibration table"), ("not_finite", "non-finite")]
)
def test_a_failing_plug_in_is_a_failed_frame_not_a_crash(frame, name, why):
    _, inst, dn = frame
    m = measure(dn, inst, resolve_method(f"{HERE}:{name}"))
    assert "method_failed" in m.flags and np.isnan(m.centroid.x) and m.solution is None
    assert any(n.startswith("method_failed: ") and why in n for n in m.notes)


def test_registered_plug_ins_and_bad_names(monkeypatch):
    ep = EntryPoint("my-firmware", f"{HERE}:biased", plugins.ENTRY_POINT_GROUP)
    monkeypatch.setattr(plugins, "_registered", lambda: {"my-firmware": ep})
    got = resolve_method("my-firmware")
    assert isinstance(got, Plugin) and got.fn((), (1.0, 2.0)) == (1.1, 2.0)
    assert resolve_method("mle") == "mle"
    for spec, message in (
        ("nonesuch", "unknown centroid method 'nonesuch'"),
        ("no_such_module:fn", "cannot import module 'no_such_module'"),
        (f"{HERE}:nothing", f"module '{HERE}' has no 'nothing'"),
        ("exec:", "exec: needs a command"),
    ):
        with pytest.raises(ValueError, match=message):
            method_of(spec)


def test_an_outside_program_gets_the_frame_as_pgm_and_the_hint(frame, tmp_path):
    # A program in any language: it reads the 16-bit PGM it is given and prints one JSON object.
    _, inst, dn = frame
    prog = tmp_path / "centroider.py"
    prog.write_text(
        textwrap.dedent("""
        import json, os, sys
        data = open(sys.argv[-1], "rb").read()
        magic, w, h, top, pixels = data.split(maxsplit=4)
        assert magic == b"P5" and int(top) == 65535 and len(pixels) == 2 * int(w) * int(h)
        x, y = float(os.environ["AVUBENCH_HINT_X_PX"]), float(os.environ["AVUBENCH_HINT_Y_PX"])
        print("reading", sys.argv[-1], file=sys.stderr)
        print(json.dumps({"x_px": x + 0.25, "y_px": y, "sigma_px": 0.5}))
    """)
    )
    m = measure(dn, inst, method_of(f"exec:{sys.executable} {prog}"))
    assert m.centroid.x == pytest.approx(m.spot.x + 0.25, abs=1e-12) and m.centroid.sigma_x == 0.5
    bad = tmp_path / "fails.py"
    bad.write_text("import sys\nprint('no calibration', file=sys.stderr)\nsys.exit(3)\n")
    m = measure(dn, inst, method_of(f"exec:{sys.executable} {bad}"))
    assert "method_failed" in m.flags and any("exited with 3: no calibration" in n for n in m.notes)


def test_the_cli_takes_plug_ins(frame, tmp_path, capsys):
    _, _, dn = frame
    np.save(tmp_path / "f.npy", dn)
    sets = [a for o in SMALL for a in ("--set", o)]
    assert main(["solve", str(tmp_path / "f.npy"), "--method", f"{HERE}:biased", "--json", *sets]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["method"] == f"{HERE}:biased" and rep["centroid"]["x"] == pytest.approx(rep["spot"]["x"] + 0.1)
    assert main(["centroid", str(tmp_path / "f.npy"), "--method", f"{HERE}:broken", "--json"]) == 1
    out, err = capsys.readouterr()
    assert "method_failed" in json.loads(out)["flags"] and err.count("\n") == 1
    assert main(["centroid", str(tmp_path / "f.npy"), "--method", "nonesuch"]) == 2
    assert "unknown centroid method 'nonesuch'" in capsys.readouterr().err
    # The synthetic sweep takes plug-ins too (tests/bench/test_centroid_eval.py); a bad name is one line.
    assert main(["centroid-eval", "--out", str(tmp_path / "ev"), "--methods", "com", f"{HERE}:nothing"]) == 2
    assert f"module '{HERE}' has no 'nothing'" in capsys.readouterr().err


def test_the_example_in_pipeline_md_runs_from_the_current_folder(frame, tmp_path, monkeypatch, capsys):
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "PIPELINE.md").read_text(encoding="utf-8")
    code = (
        doc.split("## Bring your own centroid algorithm", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    )
    (tmp_path / "my_centroid.py").write_text(code, encoding="utf-8")
    _, _, dn = frame
    np.save(tmp_path / "f.npy", dn)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    assert main(["centroid", "f.npy", "--method", "my_centroid:windowed_com", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["method"] == "my_centroid:windowed_com"
    assert np.hypot(rep["centroid"]["x"] - rep["spot"]["x"], rep["centroid"]["y"] - rep["spot"]["y"]) < 0.2


@pytest.mark.parametrize(("name", "within_px"), [("photutils-2dg", 0.08), ("sep-windowed", 0.03)])
def test_the_reference_methods_are_registered_and_agree_with_the_mle(frame, name, within_px):
    # photutils' and SEP's centroids, through the same entry points a user's package would use.
    pytest.importorskip(name.split("-")[0])
    _, inst, dn = frame
    m = measure(dn, inst, resolve_method(name))
    ref = measure(dn, inst, "mle")
    assert not m.notes or "method_failed" not in " ".join(m.notes)
    # Same pixel convention (an off-by-half would show as 0.5 px); photutils fits a Gaussian sampled at
    # pixel centres, not integrated over them, so on this narrow spot it keeps a phase bias (0.04 px in x).
    assert (m.centroid.x, m.centroid.y) == pytest.approx((ref.centroid.x, ref.centroid.y), abs=within_px)


def test_a_method_whose_modules_are_missing_is_refused_when_named(monkeypatch):
    def needs(frame, hint):
        return hint

    needs.__avubench_requires__ = ("no_such_package_xyz",)
    monkeypatch.setattr(plugins, "_registered", lambda: {"needy": EntryPoint("needy", "x:y", "g")})
    monkeypatch.setattr(EntryPoint, "load", lambda self: needs)
    with pytest.raises(ValueError, match=r"needs no_such_package_xyz, which is not installed \(pip install"):
        resolve_method("needy")


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_the_c_example_in_pipeline_md_runs_behind_exec(frame, tmp_path):
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "PIPELINE.md").read_text(encoding="utf-8")
    code = doc.split("## Bring your own centroid algorithm", 1)[1].split("```c\n", 1)[1].split("```", 1)[0]
    (tmp_path / "com.c").write_text(code, encoding="utf-8")
    subprocess.run(["cc", "-O2", "-o", str(tmp_path / "com"), str(tmp_path / "com.c"), "-lm"], check=True)
    _, inst, dn = frame
    c_side = measure(dn, inst, method_of(f"exec:{tmp_path / 'com'}"))
    assert not c_side.notes or "method_failed" not in " ".join(c_side.notes)
    ref = measure(dn, inst, "com")
    assert (c_side.centroid.x, c_side.centroid.y) == pytest.approx((ref.centroid.x, ref.centroid.y), abs=0.05)


def test_a_plug_in_answer_off_the_ccd_is_a_flagged_frame_not_a_crash(frame):
    _, inst, dn = frame
    m = measure(dn, inst, Plugin("off", lambda f, hint: (5000.0, hint[1])))
    assert "centroid_off_ccd" in m.flags and m.solution is None and m.centroid.x == 5000.0
