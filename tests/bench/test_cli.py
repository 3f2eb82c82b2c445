"""The ``avubench`` command line: tables, JSON, the truth record and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.optics.forward import predict_spot
from tests.words import misworded

TRUTH_FIELDS = [
    *("alpha_arcsec", "gamma_arcsec", "beta_f_arcsec", "nominal_A_deg", "nominal_h_deg"),
    *("nominal_beta_deg", "ke_A_arcsec", "ke_h_arcsec", "rho_psi_arcsec", "rho_theta_arcsec"),
    *("gimbal_phi_deg", "gimbal_psi_deg", "gimbal_theta_deg", "focal_length_mm", "pixel_pitch_um"),
    *("width_px", "height_px", "cx_px", "cy_px", "reticle_x_um", "reticle_y_um", "spot_x_px", "spot_y_px"),
]


def _json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_predict_json_carries_the_truth_record(capsys):
    rep = _json(capsys, "predict", "--json", "--set", "gimbal.offset_theta_arcsec=120")
    truth = rep["truth"]
    assert set(TRUTH_FIELDS) <= set(truth)
    b = load_bench(overrides=["gimbal.offset_theta_arcsec=120"])
    spot = predict_spot(b.geometry(), b.gimbal_angles(), b.camera_model(), b.reticle_m()).spot_px
    assert (truth["spot_x_px"], truth["spot_y_px"]) == pytest.approx(spot, abs=1e-12)
    assert truth["alpha_arcsec"] == 60.0 and truth["cx_px"] == 511.5
    assert rep["gimbal_offset_from_design_arcsec"]["theta_arcsec"] == pytest.approx(120, abs=1e-9)


@pytest.mark.parametrize("offset", ["0", "300"])
def test_solve_recovers_the_truth_from_the_predicted_spot(capsys, offset):
    sets = ["--set", f"gimbal.offset_phi_arcsec={offset}", "--set", f"gimbal.offset_psi_arcsec={offset}"]
    truth = _json(capsys, "predict", "--json", *sets)["truth"]
    rep = _json(capsys, "solve", "--json", "--spot", str(truth["spot_x_px"]), str(truth["spot_y_px"]), *sets)
    exact = rep["solutions"]["exact"]
    # repr() of the spot keeps 17 digits: the chain closes to float64 round-off.
    assert abs(exact["alpha_error_arcsec"]) < 1e-6 and abs(exact["gamma_error_arcsec"]) < 1e-6
    paper = rep["solutions"]["paper"]
    if offset == "0":
        assert abs(paper["alpha_error_arcsec"]) < 1e-6 and abs(paper["gamma_error_arcsec"]) < 1e-6
    else:  # the paper solver's method error shows off the design attitude
        assert max(abs(paper["alpha_error_arcsec"]), abs(paper["gamma_error_arcsec"])) > 1e-3


def test_solve_single_solver_and_table(capsys):
    rep = _json(capsys, "solve", "--json", "--spot", "510", "515", "--solver", "paper")
    assert list(rep["solutions"]) == ["paper"]
    assert main(["solve", "--spot", "510", "515"]) == 0
    out = capsys.readouterr().out
    assert "alpha_arcsec" in out and "paper" in out and "exact" in out


def test_bench_show_forms(capsys, tmp_path):
    data = _json(capsys, "bench", "show", "--json", "--set", "source.wavelength_nm=532")
    assert data["source"]["wavelength_nm"] == 532.0
    assert main(["bench", "show", "--toml"]) == 0
    path = tmp_path / "r.toml"
    path.write_text(capsys.readouterr().out)
    assert load_bench(path).to_dict() == load_bench().to_dict()
    assert main(["bench", "show"]) == 0
    out = capsys.readouterr().out
    assert "camera.focal_length_mm" in out and "arcsec" in out
    assert "as campaign.sensor_noise_arcsec" in out and "0 ≤ value ≤ 3600 arcsec, or absent" in out
    # what bench show and default.toml say of each key keeps issue 22's words (tests/words.py)
    specs = [s for section in load_bench().specs().values() for s in section.values()]
    assert misworded("\n".join(f"{s.doc}\n{s.note}\n{s.absent}" for s in specs)) == []


def test_bench_show_json_holds_no_sentinel(capsys):
    # Every key's resolved value: no −1 for "as the shared key", no 0 for "the camera's", no "".
    data = _json(capsys, "bench", "show", "--json", "--set", "campaign.thermal_arcsec=2.5")
    values = [(f"{s}.{k}", v) for s, table in data.items() for k, v in table.items()]
    assert len(values) == sum(len(s) for s in load_bench().specs().values())
    assert not [kv for kv in values if kv[1] in (-1, "")]
    c = data["campaign"]
    assert (
        c["sensor_noise_psi_arcsec"] == c["sensor_noise_arcsec"] == 1.0 and c["thermal_gamma_arcsec"] == 2.5
    )
    assert data["replay"]["raw_width_px"] == data["camera"]["width_px"]
    # The optional keys that take no other key's value: null, their absence said in bench show.
    assert {k: v for k, v in values if v is None} == dict.fromkeys(
        (
            "source.spectrum_csv",
            "sensor.quantum_efficiency_csv",
            "acceptance.serial_number",
            "acceptance.operator",
            "acceptance.test_date",
        )
    )


def test_predict_table_is_readable(capsys):
    assert main(["predict"]) == 0
    out = capsys.readouterr().out
    for word in ("design autocollimation attitude", "truth record", "spot_x_px", "method error"):
        assert word in out


@pytest.mark.slow
def test_demo_renders_measures_and_solves(capsys, tmp_path):
    # A 256² CCD: the spots of all three attitudes are on it, and the detector and the pipeline
    # run 16× faster than on the default 1024² (the README's first command runs the full demo).
    small = ("--set", "render.spp=529", "--set", "camera.width_px=256", "--set", "camera.height_px=256")
    rep = _json(capsys, "demo", "--json", "--out", str(tmp_path), *small)
    cases = {c["case"]: c for c in rep["cases"]}
    assert len(list(tmp_path.glob("frame_????.exr"))) == len(cases) == 3
    off = cases["design + 1000″ on φ, ψ, θ"]
    analytic = off["from_analytic_spot"]["solutions"]
    assert abs(analytic["paper"]["alpha_error_arcsec"]) > 0.1  # the method error shows ...
    assert abs(analytic["exact"]["alpha_error_arcsec"]) < 1e-6  # ... and the exact solver removes it
    at_bench = cases["bench attitude"]
    # The rendered centre of mass sits within a few hundredths of a pixel of the analytic spot.
    assert np.hypot(*np.subtract(at_bench["rendered_centroid_px"], at_bench["analytic_spot_px"])) < 0.03
    assert at_bench["mitsuba_variant"] in ("llvm_ad_rgb", "cuda_ad_rgb", "scalar_rgb")
    # ... and a short campaign with its budget, and the report.
    camp = rep["campaign"]
    assert camp["launches"] == 2 and camp["frames"] == 2 * 3 * 5
    assert camp["budget"]["protocol"]["frames_per_run"] == 2 * 3 * 3
    page = (tmp_path / "campaign" / "report.html").read_text(encoding="utf-8")
    assert rep["campaign_report"].endswith("report.html") and "Error budget" in page
    assert misworded(page) == []  # the paper, the legacy stand, ПО and КЭ (issue 22)


BAD = [
    (["predict", "--set", "camera.pixel_pitch_um=-1"], "camera.pixel_pitch_um = -1.0 is out of range"),
    (["predict", "--set", "camera.pixel=1"], "unknown key 'camera.pixel'"),
    (["predict", "/nonexistent/bench.toml"], "cannot read bench file '/nonexistent/bench.toml'"),
    (["solve", "--spot", "nan", "3"], "spot position must be finite numbers"),
]


@pytest.mark.parametrize(("argv", "message"), BAD)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("avubench: error: ") and message in err


def test_the_console_script_runs_and_fails_cleanly(tmp_path):
    exe = Path(sys.executable).with_name("avubench")
    assert exe.exists(), "the package is not installed with its console script"
    ok = subprocess.run([exe, "predict", "--json"], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and json.loads(ok.stdout)["truth"]["width_px"] == 1024
    bad = tmp_path / "bad.toml"
    bad.write_text("[mirror]\ndiameter_mm = 0\n")
    r = subprocess.run([exe, "predict", str(bad)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert (
        r.stderr
        == f"avubench: error: {bad}: mirror.diameter_mm = 0.0 is out of range; allowed: 0 < value ≤ 1000 mm\n"
    )
    r = subprocess.run([exe, "solve"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--spot" in r.stderr and "Traceback" not in r.stderr


def test_method_error_study_command(capsys):
    rep = _json(capsys, "method-error", "--json", "--draws", "20", "--seed", "7")
    assert rep["draws"] == 20 and len(rep["cases"]["300″ on φ"]["errors_arcsec"]) == 20
    assert rep["cases"]["design"]["max"] < 1e-9 < rep["cases"]["1000″ on φ, ψ, θ"]["min"]
    assert main(["method-error", "--draws", "0"]) == 2
    assert "--draws must be at least 1" in capsys.readouterr().err


def test_a_spot_off_the_ccd_is_refused(capsys):
    for spot in (("-5000", "-5000"), ("1e300", "5"), ("1024", "3")):
        assert main(["solve", "--spot", *spot]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "is off the 1024×1024 CCD" in err
    assert main(["solve", "--spot", "1023.4", "-0.4", "--json"]) == 0  # the last pixel's edge is on it


def test_json_is_strict_and_nan_is_refused_where_it_is_input(capsys, tmp_path):
    from avubench.bench.output.files import json_text, write_json

    def strict(text):  # as JavaScript's JSON.parse: no NaN, no Infinity
        return json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))

    assert strict(json_text({"a": float("nan"), "b": [float("inf"), 1.5]})) == {"a": None, "b": [None, 1.5]}
    write_json(tmp_path / "r.json", {"x": np.float64("nan"), "y": np.float32(2.0)})
    assert strict((tmp_path / "r.json").read_text()) == {"x": None, "y": 2.0}
    assert main(["solve", "--spot", "513", "512", "--beta-f-arcsec", "nan", "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--beta-f-arcsec must be a finite number" in err


def test_papercuts(capsys, tmp_path):
    from avubench import __version__

    assert main(["--version"]) == 0 and capsys.readouterr().out == f"avubench {__version__}\n"
    # Booleans as the tables print them.
    on = _json(capsys, "bench", "show", "--json", "--set", "effects.second_surface=yes")
    off = _json(capsys, "bench", "show", "--json", "--set", "effects.defocus=no")
    assert on["effects"]["second_surface"] is True and off["effects"]["defocus"] is False
    # A negative seed names its flag; an empty --out is refused; both in one line.
    for argv, message in (
        (["dataset", "--frames", "2", "--out", str(tmp_path), "--seed", "-5"], "--seed must be 0 or more"),
        (["render", "--out", ""], "the output folder's name is empty"),
        (["solve", "--spot", "1", "2", "3"], "cannot read bench file '3'"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("avubench: error: ") and message in err, argv
    assert not list(tmp_path.iterdir())  # nothing was written


def test_every_option_has_help():
    import argparse

    from avubench.bench.cli import _parser

    missing = []

    def walk(parser, name):
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub, p in a.choices.items():
                    walk(p, f"{name} {sub}")
            elif a.help is None:
                missing.append(f"{name} {'/'.join(a.option_strings) or a.dest}")

    walk(_parser(), "avubench")
    assert not missing, missing


def test_progress_is_plain_throttled_lines_off_a_terminal():
    import io

    from avubench.bench.output.progress import plain_lines

    out = io.StringIO()
    progress = plain_lines(out, every_s=3600.0)
    for i in range(1, 101):
        progress("campaign", i, 100)
    assert out.getvalue().splitlines() == ["campaign: 1/100 (1 %)", "campaign: 100/100 (100 %)"]


def test_tables_print_a_missing_figure_as_a_dash():
    from avubench.bench.output.tables import fmt

    assert fmt(float("nan")) == "—" and fmt(None) == "" and fmt(0.5) == "0.500000"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["dataset", "--frames", "1000000000000", "--out", "D"], "--frames 1000000000000 is more than"),
        (["method-error", "--draws", "1000000000000"], "--draws 1000000000000 is more than the 1,000,000"),
        (["campaign", "--launches", "1000000000", "--out", "D"], "--launches 1000000000 is more than"),
        (["compare", "--draws", "100000000", "--out", "D"], "--draws 100000000 is more than the 100,000"),
        (["dataset", "--frames", "4", "--out", "D", "--sweep", "camera.defocus_um=40:50:100000000"],
         "n = 100000000 is more than the 10,000,000 frames"),
        (["dataset", "--frames", "1000", "--out", "D", "--sweep", "camera.defocus_um=40:50:100000"],
         "the plan has 100,000,000 frames"),
    ],
)  # fmt: skip
def test_sizes_past_the_limits_are_refused_at_once(argv, message, capsys, tmp_path, monkeypatch):
    # Issue 11, item 3: these took 10 GB of memory, or ran for ever without a word.
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and not list(tmp_path.iterdir())


def test_help_texts_say_the_paper_and_one_default():
    # Issue 22, words (tests/words.py): the source article is "the paper" ("seed" is a random
    # seed alone), "legacy" is the star-simulator stand alone, ПО and КЭ are spelled in Cyrillic;
    # in every command's whole --help. And centroid-eval --methods names one default.
    import argparse

    from avubench.bench.cli import _parser

    texts, pages = {}, {}

    def walk(parser, name):
        pages[name] = parser.format_help()
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub, p in a.choices.items():
                    walk(p, f"{name} {sub}")
                for choice in a._choices_actions:
                    texts[f"{name} {choice.dest}"] = choice.help
            elif a.help:
                texts[f"{name} {'/'.join(a.option_strings) or a.dest}"] = a.help

    walk(_parser(), "avubench")
    assert "the paper's protocol" in texts["avubench campaign"] and len(pages) > 15
    assert "--seed-table" in pages["avubench fit-table"]  # the old flag's name is still said, once
    assert {k: misworded(t) for k, t in pages.items() if misworded(t)} == {}
    assert "ПО" in texts["avubench compare"]
    methods = texts["avubench centroid-eval --methods"]
    assert methods.count("default") == 1 and "(default mle)" not in methods
