"""The stand replay (issue 16): a saved campaign, handed over as a stand would, replays to its means;
bad rows are left out with their reason; acceptance, protocol, history and --simulate."""

from __future__ import annotations

import csv
import json
import random
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import avubench as ab
from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.bench.output import protocol
from avubench.bench.studies.acceptance import judge
from avubench.bench.studies.history import RUN, control_chart
from avubench.bench.studies.launch import launch_statistics
from avubench.pipeline.images import ImageError, RawLayout, load_image

#: 2 launches × 2 segments × 2 frames on a 128² CCD: 8 frames, about a second.
TINY = [
    "camera.width_px=128",
    "camera.height_px=128",
    "campaign.segments=2",
    "campaign.frames_per_segment=2",
    "render.spp=1369",
]
#: Acceptance that this campaign passes: its truth as the reference, 2 good rows a launch.
PASS = [
    "acceptance.reference_alpha_arcsec=60",
    "acceptance.reference_gamma_arcsec=-40",
    "acceptance.min_good_frames=2",
]


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A tiny campaign saved with its frames, and its campaign.json."""
    out = tmp_path_factory.mktemp("campaign")
    ab.campaign(load_bench(overrides=TINY), 2, frames_dir=out).save(out)
    return out, json.loads((out / "campaign.json").read_text())


def _replay(bench, folder, out, **kw):
    """The replay of ``folder`` on ``bench`` through the API, saved into ``out``."""
    result = ab.replay(folder, bench, **kw)
    result.save(out)
    return result


@pytest.fixture
def no_pdf(monkeypatch):
    """No Chromium: the protocol is HTML only (the browser's test prints the PDF)."""
    monkeypatch.setattr(protocol, "chromium", lambda: None)


def _read(folder):
    with open(folder / "launch.csv", newline="") as f:
        return list(csv.DictReader(f))


def _write(folder, rows, columns=None):
    cols = columns or list(rows[0])
    with open(folder / "launch.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def _as_stand(saved, dest):
    """The saved campaign as a stand hands it over: rows shuffled, frames as 16-bit TIFF, FITS,
    EXR (float32) and .npy in turn, an extra column, the bench beside it."""
    import cv2
    from astropy.io import fits

    from avubench.bench.output.files import write_exr

    src, _ = saved
    (dest / "img").mkdir(parents=True)
    rows = _read(src)
    for i, r in enumerate(rows):
        dn = cv2.imread(str(src / r["frame"]), cv2.IMREAD_UNCHANGED)
        assert dn.dtype == np.uint16
        kind = ("tif", "fits", "exr", "npy")[i % 4]
        name = f"img/frame_{i:03d}.{kind}"
        if kind == "tif":
            assert cv2.imwrite(str(dest / name), dn)
        elif kind == "fits":
            fits.PrimaryHDU(dn).writeto(dest / name)
        elif kind == "exr":
            write_exr(dest / name, dn.astype(np.float32), {"units": "DN"})
        else:
            np.save(dest / name, dn)
        r["frame"], r["operator_note"] = name, f"row {i}"
    random.Random(4).shuffle(rows)
    _write(dest, rows)
    shutil.copy(src / "bench.toml", dest / "bench.toml")
    return rows


def test_a_saved_campaign_handed_over_as_a_stand_would_replays_to_its_means(saved, tmp_path, no_pdf):
    _, camp = saved
    stand = tmp_path / "stand"
    _as_stand(saved, stand)
    # What the stand knows: the passport, not the truth of the mounting.
    known = load_bench(stand / "bench.toml")
    assert (known.mounting.alpha_arcsec, known.mounting.gamma_arcsec) == (0.0, 0.0)
    sets = [a for s in PASS for a in ("--set", s)]
    assert main(["replay", str(stand), "--out", str(tmp_path / "ok"), *sets, "--json"]) == 0
    rep = json.loads((tmp_path / "ok" / "replay.json").read_text())
    assert rep["verdict"] == "pass" and rep["reasons"] == [] and rep["excluded_rows"] == 0
    assert [m["launch"] for m in rep["launch_means"]] == [0, 1] == [m["launch"] for m in camp["launch_means"]]
    for got, want in zip(rep["launch_means"], camp["launch_means"], strict=True):
        assert got["alpha_arcsec"] == pytest.approx(want["alpha_arcsec"], abs=1e-3)
        assert got["gamma_arcsec"] == pytest.approx(want["gamma_arcsec"], abs=1e-3)
    # The campaign's schema: the same statistics, σ within and between launches per solver.
    for solver in ("paper", "exact"):
        for ang in ("alpha", "gamma"):
            for k in ("within_arcsec", "between_arcsec"):
                assert rep[solver][ang][k] == pytest.approx(camp[solver][ang][k], abs=1e-6)
    assert rep["seed_table_ue"] == camp["seed_table_ue"] and rep["frames"] == 8
    # Per-frame residuals about the launch means; the input's own column kept.
    with open(tmp_path / "ok" / "residuals.csv", newline="") as f:
        res = list(csv.DictReader(f))
    assert len(res) == 8
    for k in (0, 1):
        assert abs(sum(float(r["exact_alpha_residual_arcsec"]) for r in res if r["launch"] == str(k))) < 1e-9
    with open(tmp_path / "ok" / "frames.csv", newline="") as f:
        assert all(r["operator_note"].startswith("row ") for r in csv.DictReader(f))
    page = (tmp_path / "ok" / "protocol.html").read_text()
    assert "Verdict: PASS" in page and rep["inputs_sha256"]["launch.csv"] in page and "@media print" in page
    assert "60 ± 20″" in page and "σ launch to launch, α and γ, at most" in page
    # Tolerances tighter than the launches' scatter about the truth: fail, exit 1, with the reasons.
    tight = [*sets, "--set", "acceptance.alpha_tolerance_arcsec=0.001"]
    assert main(["replay", str(stand), "--out", str(tmp_path / "no"), *tight, "--json"]) == 1
    rep = json.loads((tmp_path / "no" / "replay.json").read_text())
    # Each launch's mean, then the result α̂ (the simple decision rule), each off by more than 0.001″.
    assert rep["verdict"] == "fail" and len(rep["reasons"]) == 3 and rep["decision_rule"] == "simple"
    assert all("mean α" in r and "tolerance ±0.001″" in r for r in rep["reasons"][:2])
    assert rep["reasons"][2].startswith("α̂ ") and "tolerance ±0.001″" in rep["reasons"][2]
    assert "Verdict: FAIL" in (tmp_path / "no" / "protocol.html").read_text()


def test_bad_rows_are_left_out_with_their_reason_and_a_thin_launch_is_flagged(saved, tmp_path, no_pdf):
    src, camp = saved
    folder = tmp_path / "bad"
    shutil.copytree(src, folder)
    rows = _read(folder)
    (folder / "frames" / "dark.npy").parent.mkdir(exist_ok=True)
    np.save(folder / "frames" / "dark.npy", np.full((128, 128), 500, dtype=np.uint16))
    (folder / "frames" / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    for k, r in enumerate((rows[0], rows[4])):  # other bytes (one corner pixel), the same spot
        dn = load_image(folder / r["frame"]).data.astype(np.uint16)
        dn[0, 0] += 1
        np.save(folder / "frames" / f"copy{k}.npy", dn)
    extra = [
        rows[0] | {"frame": "frames/nowhere.png"},
        rows[0] | {"frame": "frames/corrupt.png"},
        rows[0] | {"frame": "frames/dark.npy"},
        rows[0] | {"phi_deg": str(float(rows[0]["phi_deg"]) + 5.0), "frame": "frames/copy0.npy"},
        rows[0] | {"psi_deg": "abc"},
        rows[4] | {"launch": "2", "frame": "frames/copy1.npy"},  # a third launch of one good row
    ]
    for k, r in enumerate(extra):  # each its own time: not a duplicate row
        r["t_s"] = str(1000.0 + k)
    _write(folder, rows + extra)
    bench = load_bench(folder / "bench.toml", ["acceptance.min_good_frames=2"])
    result = _replay(bench, folder, tmp_path / "out")
    reasons = sorted(b.reason for b in result.bad_rows)
    assert reasons == ["bad_value", "missing_frame", "no_spot", "reading_out_of_range", "unreadable_image"]
    assert {b.line for b in result.bad_rows} == set(range(10, 15))
    assert result.good_rows == {0: 4, 1: 4, 2: 1} and result.flagged_launches == [
        {"launch": 2, "good_rows": 1}
    ]
    rep = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert rep["excluded_rows"] == 5 and rep["rows_read"] == 14 and rep["verdict"] == "fail"
    assert any("launch 2: 1 good rows, fewer than the 2" in r for r in rep["reasons"])
    # The bad rows did not move the good launches' means.
    for got, want in zip(rep["launch_means"][:2], camp["launch_means"], strict=True):
        assert got["alpha_arcsec"] == pytest.approx(want["alpha_arcsec"], abs=1e-9)


def test_a_head_that_reports_spots_replays_to_the_same_means(saved, tmp_path, no_pdf):
    src, camp = saved
    folder = tmp_path / "spots"
    folder.mkdir()
    with open(src / "frames.csv", newline="") as f:
        spots = {(r["launch"], r["segment"], r["frame"]): r for r in csv.DictReader(f)}
    rows = []
    for r in _read(src):
        s = spots[(r["launch"], r["segment"], r["frame_index"])]
        rows.append(
            {k: v for k, v in r.items() if k != "frame"} | {"spot_x_px": s["x_px"], "spot_y_px": s["y_px"]}
        )
    _write(folder, rows)
    result = _replay(load_bench(src / "bench.toml"), folder, tmp_path / "out")
    for got, want in zip(result.statistics.means, camp["launch_means"], strict=True):
        assert got.alpha_arcsec == pytest.approx(want["alpha_arcsec"], abs=1e-9)
        assert got.gamma_arcsec == pytest.approx(want["gamma_arcsec"], abs=1e-9)
    assert result.previews == () and "The spot" not in (tmp_path / "out" / "report.html").read_text()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda f: (f / "launch.csv").unlink(), "no launch.csv"),
        (
            lambda f: (f / "launch.csv").write_text("launch,segment,t_s,frame\n0,0,0,x.png\n"),
            "missing column",
        ),
        (lambda f: (f / "bench.toml").unlink(), "no bench file"),
        (
            lambda f: (f / "launch.csv").write_text("launch,segment,t_s,frame,phi_deg,psi_deg,theta_deg\n"),
            "no usable row",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(saved, tmp_path, capsys, edit, message):
    folder = tmp_path / "f"
    shutil.copytree(saved[0], folder, ignore=shutil.ignore_patterns("frames"))
    edit(folder)
    assert main(["replay", str(folder), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_frames_in_fits_extensions_and_raw_binary(tmp_path):
    from astropy.io import fits

    a = (np.arange(12, dtype=np.uint16).reshape(3, 4) * 5000).astype(np.uint16)
    fits.HDUList([fits.PrimaryHDU(), fits.ImageHDU(a)]).writeto(tmp_path / "ext.fits")
    assert np.array_equal(load_image(tmp_path / "ext.fits").data, a)
    a.astype(">u2").tofile(tmp_path / "f.raw")
    img = load_image(tmp_path / "f.raw", RawLayout(4, 3, "uint16", "big"))
    assert img.dtype == "uint16" and np.array_equal(img.data, a)
    with pytest.raises(ImageError, match="24 bytes, but 4×4 uint16"):
        load_image(tmp_path / "f.raw", RawLayout(4, 4, "uint16", "big"))
    with pytest.raises(ImageError, match="needs its shape"):
        load_image(tmp_path / "f.raw")
    fits.HDUList(
        [fits.PrimaryHDU(), fits.BinTableHDU.from_columns([fits.Column("x", "E", array=[1.0])])]
    ).writeto(tmp_path / "table.fits")
    with pytest.raises(ImageError, match="no image HDU"):
        load_image(tmp_path / "table.fits")


def test_the_verdict_follows_each_limit():
    rows = []
    for launch, mean in ((0, 10.0), (1, 14.0)):
        for v in (mean - 1.0, mean + 1.0):
            rows.append(
                {
                    "launch": launch,
                    **{f"{s}_{a}_arcsec": v for s in ("paper", "exact") for a in ("alpha", "gamma")},
                    **{f"{s}_{a}_error_arcsec": v for s in ("paper", "exact") for a in ("alpha", "gamma")},
                }
            )
    stats = launch_statistics(rows, 1.0)  # within √2, between 2√2, means 10 and 14
    acc = load_bench(overrides=["acceptance.min_good_frames=2"]).acceptance
    base = {
        "alpha_tolerance_arcsec": 15.0,
        "gamma_tolerance_arcsec": 15.0,
        "within_sigma_limit_arcsec": 1.5,
        "between_sigma_limit_arcsec": 2.9,
    }
    import dataclasses

    assert judge(stats, {0: 2, 1: 2}, dataclasses.replace(acc, **base)).verdict == "pass"
    for key, value, words in [
        ("alpha_tolerance_arcsec", 13.0, "launch 1: mean α 14.000″"),
        ("within_sigma_limit_arcsec", 1.4, "σ within a launch of α 1.414″"),
        ("between_sigma_limit_arcsec", 2.8, "σ from launch to launch of γ 2.828″"),
    ]:
        v = judge(stats, {0: 2, 1: 2}, dataclasses.replace(acc, **(base | {key: value})))
        assert v.verdict == "fail" and any(words in r for r in v.reasons), v.reasons
    v = judge(stats, {0: 2, 1: 1}, dataclasses.replace(acc, **base))
    assert v.reasons == ("launch 1: 1 good rows, fewer than the 2 it needs",)


def test_the_control_chart_flags_a_point_beyond_its_limits_and_a_run():
    steady = [0.0, 1.0] * 6
    c = control_chart(steady)
    assert c.centre == 0.5 and c.sigma == pytest.approx(1.0 / 1.128) and not c.drift
    assert control_chart([*steady, 10.0]).beyond == (12,)
    # A small shift, well inside the limits, held for RUN replays: the run rule sees it.
    drifting = [1.2, 0.0] * 5 + [0.9] * RUN
    chart = control_chart(drifting)
    assert chart.run == tuple(range(10, 10 + RUN)) and chart.drift and not chart.beyond
    assert not control_chart(drifting[:-1]).drift


def test_history_over_replays_of_one_instrument(tmp_path, capsys):
    folders = []
    for i in range(12):
        d = tmp_path / f"r{i}"
        d.mkdir()
        alpha = 60.0 + (0.2 if i % 2 else -0.2) + (5.0 if i == 11 else 0.0)
        rep = {
            "launch_means": [{"launch": 0, "alpha_arcsec": alpha, "gamma_arcsec": -40.0}],
            "verdict": "pass",
            "instrument": {"serial_number": "SN-7", "test_date": f"2026-{12 - i:02d}-01"},
        }
        (d / "replay.json").write_text(json.dumps(rep))
        folders.append(str(d))
    assert main(["history", *folders, "--out", str(tmp_path / "h"), "--json"]) == 1
    hist = json.loads((tmp_path / "h" / "history.json").read_text())
    assert hist["drift"] and hist["alpha"]["beyond_limits"] == [0]  # r11 is the earliest date
    assert (
        hist["replays"][0]["folder"].endswith("r11") and (tmp_path / "h" / "history.png").stat().st_size > 0
    )
    assert main(["history", *folders[:-1], "--out", str(tmp_path / "h2")]) == 0
    other = tmp_path / "other"
    other.mkdir()
    (other / "replay.json").write_text(
        json.dumps(
            {
                "launch_means": [{"launch": 0, "alpha_arcsec": 1.0, "gamma_arcsec": 1.0}],
                "instrument": {"serial_number": "SN-8"},
            }
        )
    )
    capsys.readouterr()
    assert main(["history", folders[0], str(other), "--out", str(tmp_path / "h3")]) == 2
    assert "different instruments" in capsys.readouterr().err


def test_simulate_overlays_a_campaign_of_the_same_protocol(saved, tmp_path, no_pdf):
    src, _ = saved
    result = _replay(load_bench(src / "bench.toml", PASS), src, tmp_path / "out", simulate=True)
    assert result.simulated is not None and result.simulated.statistics.launches == 2
    assert result.simulated.statistics.frames == 8
    rep = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert rep["simulated"]["launches"] == 2 and len(rep["simulated"]["launch_means"]) == 2
    page = (tmp_path / "out" / "report.html").read_text()
    assert "simulated beside measured" in page and "Simulated campaign" in page
    # A replay without --simulate into the same folder leaves no earlier simulation beside it.
    again = _replay(load_bench(src / "bench.toml", PASS), src, tmp_path / "out")
    assert again.simulated is None and not (tmp_path / "out" / "simulated").exists()
    assert "simulated" not in json.loads((tmp_path / "out" / "replay.json").read_text())


CHROMIUM = protocol.chromium()


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
def test_the_protocol_prints_in_chromium_as_a_certificate(saved, tmp_path):
    # Issue 25: the PDF's own text (pypdf) holds the result ± U, the software's version, the serial
    # number and "page N of M" on every page, the instrument by meaning, whole words in its tables.
    import cv2
    import pypdf

    src, _ = saved
    folder = tmp_path / "in"
    shutil.copytree(src, folder)
    (folder / "frames" / "L000_S00_F0000.png").write_bytes(b"not an image")  # line 2, left out
    serial = 'SN-0042/7 "β"'  # a quote, a slash, a Greek letter: through the running header's CSS
    extra = [f"acceptance.serial_number={serial}", "acceptance.operator=Иванов И.И."]
    result = _replay(load_bench(folder / "bench.toml", [*PASS, *extra]), folder, tmp_path / "out")
    pdf = tmp_path / "out" / "protocol.pdf"
    assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 20_000  # the plots are in it
    pages = [p.extract_text() for p in pypdf.PdfReader(pdf).pages]
    assert len(pages) >= 2
    for i, page in enumerate(pages, 1):
        assert f"Calibration protocol: ПО АВУ {serial}" in page and f"page {i} of {len(pages)}" in page
        assert f"avubench {ab.__version__}" in page
    text = " ".join(" ".join(pages).split())  # lines joined: a word broken across lines stays broken
    exact = result.results["exact"]
    for sym, e in (("α̂", exact.alpha), ("γ̂", exact.gamma)):
        assert f"{sym} = {e.value:.3f}″ ± {e.U:.3f}″ (k = {e.k:.2f})" in text
    assert "95 % coverage (GUM)" in text and "Decision rule: simple acceptance" in text
    assert "centroid method mle" in text and result.inputs["bench.toml"] in text
    assert "nominal mounting angle A 45 deg" in text and "nominal_A_deg" not in text
    assert (
        "passport angle h_KE of the mirror normal -30 arcsec" in text
        and "pixel pitch (square pixels) 13 µm" in text
    )
    assert "unreadable_image" in text and "paper, instrument 1: α" in text  # no mid-word breaks
    assert "И.И.." not in text  # one full stop after a name that ends in one
    # The first good frame's spot, zoomed, in the protocol and the report (line 2's frame was bad).
    assert [t.split(":")[0] for t, _ in result.previews] == ["DN frame, line 3 of launch.csv"]
    assert "line 3 of launch.csv" in text and "The spot" in (tmp_path / "out" / "report.html").read_text()
    assert "operator ran the test Иванов И.И." in text and "reviewer checked this protocol" in text
    assert "the offset from the reference" in text  # what "bias" means, in words
    shot = tmp_path / "shot.png"
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--hide-scrollbars",
        "--window-size=1000,1400",
        f"--screenshot={shot}",
        (tmp_path / "out" / "protocol.html").resolve().as_uri(),
    ]
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    img = cv2.imread(str(shot))
    assert img is not None and img.shape[:2] == (1400, 1000)
    green = np.all(np.abs(img.astype(int) - (0x37, 0x7F, 0x1A)) < 40, axis=2).sum()  # the PASS box, BGR
    assert green > 500


def test_a_replay_states_the_result_with_its_uncertainty_from_the_users_side(saved, tmp_path):
    # Issue 25: α̂ ± U, γ̂ ± U with the budget; the Type-B magnitudes are the user's, not the folder's.
    folder, camp = saved
    rep = ab.replay(folder)
    mine = rep.results["exact"]
    assert mine.launches == 2 and mine.alpha.U > 0 and mine.gamma.U > 0
    # The same frames: the campaign's result, value and U, to the frames' 16-bit rounding.
    for ang in ("alpha", "gamma"):
        got, want = rep.to_json()["result"][f"{ang}_arcsec"], camp["result"][f"{ang}_arcsec"]
        assert got["value"] == pytest.approx(want["value"], abs=1e-3)
        assert got["U"] == pytest.approx(want["U"], rel=1e-3)
    assert rep.to_json()["uncertainty_budget"] == [r.to_json() for r in mine.budget]
    # A folder that states its own passport uncertainty as 0 is not heard (one warning) ...
    shutil.copytree(folder, tmp_path / "f")
    text = (tmp_path / "f" / "bench.toml").read_text()
    assert "\n[campaign]\n" in text and "passport_sigma_arcsec" not in text  # written without it
    text = text.replace("\n[campaign]\n", "\n[campaign]\npassport_sigma_arcsec = 0.0\n", 1)
    (tmp_path / "f" / "bench.toml").write_text(text)
    with pytest.warns(UserWarning, match=r"campaign\.passport_sigma_arcsec ignored"):
        theirs = ab.replay(tmp_path / "f")
    assert pytest.approx(mine.alpha.U, rel=1e-9) == theirs.results["exact"].alpha.U
    # ... the user's side is: --set campaign.passport_sigma_arcsec=0 leaves less U.
    out = tmp_path / "out"
    assert main(["replay", str(folder), "--out", str(out), "--set", "campaign.passport_sigma_arcsec=0"]) in (
        0,
        1,
    )
    assert json.loads((out / "replay.json").read_text())["result"]["alpha_arcsec"]["U"] < 0.9 * mine.alpha.U


def test_a_stand_s_launch_is_not_flat_fielded_with_the_sensor_model_s_pattern(saved, tmp_path, capsys):
    # The simulator's PRNU pattern is not the stand's sensor's: one line, exit 2, nothing written.
    src, _ = saved
    out = tmp_path / "out"
    assert main(["replay", str(src), "--out", str(out), "--set", "pipeline.flat_field=sensor"]) == 2
    err = capsys.readouterr().err.strip()
    assert "pipeline.flat_field = 'sensor'" in err and "\n" not in err
    assert not out.exists()


def test_each_frame_is_read_once_and_the_preview_shows_the_pixels_measured(saved, tmp_path, monkeypatch):
    # The spot preview is drawn from the pixels the pipeline measured, not from the folder read
    # again (where the file may since have changed): every frame is decoded once.
    from avubench.bench.studies import replay

    stand = tmp_path / "stand"
    rows = _as_stand(saved, stand)
    reads = []
    real = replay.load_image

    def counted(path, *args, **kwargs):
        reads.append(Path(path).name)
        return real(path, *args, **kwargs)

    monkeypatch.setattr(replay, "load_image", counted)
    drawn = []
    monkeypatch.setattr(
        replay.ReplayResult, "spot_preview", lambda self, row, image: drawn.append((row, image)) or ()
    )
    result = ab.replay(stand, load_bench(stand / "bench.toml", PASS))
    assert sorted(reads) == sorted(Path(r["frame"]).name for r in rows) and len(set(reads)) == len(reads)
    ((row, image),) = drawn
    first = min(result.rows, key=replay._sort_key)
    assert row is first and image.shape == (128, 128)
    assert np.array_equal(image, real(stand / first["frame"]).data)


def test_a_frame_rewritten_after_the_screen_is_left_out_as_changed(saved, tmp_path, monkeypatch, no_pdf):
    # The protocol signs the bytes measured: a frame rewritten between the screen's SHA-256 and its
    # read (here as the reader opens it) is not measured under the old hash.
    from avubench.bench.studies import replay

    stand = tmp_path / "stand"
    rows = _as_stand(saved, stand)
    target = next(r["frame"] for r in rows if r["frame"].endswith(".npy"))
    real = replay.load_image

    def rewriting(path, *args, **kwargs):
        if Path(path).name == Path(target).name:
            dn = np.load(path)
            np.save(path, dn + np.uint16(1))  # the same size and kind: only its hash tells
        return real(path, *args, **kwargs)

    monkeypatch.setattr(replay, "load_image", rewriting)
    result = ab.replay(stand, load_bench(stand / "bench.toml", PASS))
    changed = [b for b in result.bad_rows if b.reason == "changed_frame"]
    assert len(changed) == 1 and "its bytes changed while the replay read it" in changed[0].detail
    assert target not in {r["frame"] for r in result.rows}
    # Every measured row's hash is its file's bytes as they are now (untouched since).
    assert all(r["frame_sha256"] == replay.sha256_of(stand / r["frame"]) for r in result.rows if r["frame"])
