"""Hostile input to a replay (issue 23, groups 1, 2, 10, 11; issue 25's replay integrity): the
verdict belongs to the customer, a launch folder is a jail, duplicates are left out, and text from
the folder reaches files, plots and the terminal harmlessly."""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil

import pytest

from avubench.bench.cli import main
from avubench.bench.config import DEFAULT_BENCH, load_bench
from avubench.bench.output import protocol
from avubench.bench.output.table import Table
from avubench.bench.output.tables import print_table
from avubench.bench.output.tables_io import write_rows_csv
from avubench.bench.output.text import printable, spreadsheet_cell
from avubench.bench.studies.campaign import run_campaign
from avubench.bench.studies.launch_folder import read_launch_rows
from avubench.bench.studies.replay import run_replay

TINY = ["camera.width_px=128", "camera.height_px=128", "campaign.segments=2",
        "campaign.frames_per_segment=2", "render.spp=1369"]  # fmt: skip
#: The campaign's truth (α 60″, γ −40″) as the reference: these criteria pass it.
PASS = "[acceptance]\nreference_alpha_arcsec = 60.0\nreference_gamma_arcsec = -40.0\nmin_good_frames = 2\n"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    run_campaign(load_bench(overrides=TINY), 2, frames_dir=out).save(out)
    return out


@pytest.fixture(autouse=True)
def no_pdf(monkeypatch):
    monkeypatch.setattr(protocol, "chromium", lambda: None)


def _rows(folder):
    with open(folder / "launch.csv", newline="") as f:
        return list(csv.DictReader(f))


def _write(folder, rows, cols=None):
    cols = cols or list(rows[0])
    with open(folder / "launch.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def test_a_folders_own_acceptance_cannot_turn_a_fail_into_a_pass(saved, tmp_path, capsys):
    folder = tmp_path / "stand"
    shutil.copytree(saved, folder)
    text = (folder / "bench.toml").read_text()
    assert "alpha_tolerance_arcsec" not in text  # a saved campaign's folder carries no criteria
    lenient = ("alpha_tolerance_arcsec = 36000.0\ngamma_tolerance_arcsec = 36000.0\nwithin_sigma_limit_arcsec"
               " = 1000.0\nbetween_sigma_limit_arcsec = 1000.0\nmin_good_frames = 1\n")  # fmt: skip
    (folder / "bench.toml").write_text(text.replace("[acceptance]\n", "[acceptance]\n" + lenient))
    capsys.readouterr()
    # 60″ off the nominal mounting against the shipped 20″: fail, whatever the folder says.
    assert main(["replay", str(folder), "--out", str(tmp_path / "r1"), "--json"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "warning" in err[0] and "acceptance.alpha_tolerance_arcsec" in err[0]
    rep = json.loads((tmp_path / "r1" / "replay.json").read_text())
    assert rep["verdict"] == "fail" and rep["acceptance"]["alpha_tolerance_arcsec"] == 20.0
    want = hashlib.sha256(DEFAULT_BENCH.read_bytes()).hexdigest()
    assert rep["acceptance_source"] == {"path": str(DEFAULT_BENCH), "sha256": want, "overrides": []}
    assert want in (tmp_path / "r1" / "protocol.html").read_text()
    # The customer's criteria file decides; the protocol names it and its hash.
    acc = tmp_path / "criteria.toml"
    acc.write_text(PASS)
    assert main(["replay", str(folder), "--out", str(tmp_path / "r2"), "--acceptance", str(acc)]) == 0
    rep = json.loads((tmp_path / "r2" / "replay.json").read_text())
    assert rep["verdict"] == "pass" and rep["acceptance_source"]["path"] == str(acc)
    assert rep["acceptance_source"]["sha256"] in (tmp_path / "r2" / "protocol.html").read_text()
    # ... and --set on top of it, recorded.
    tight = ["--set", "acceptance.alpha_tolerance_arcsec=0.001"]
    assert main(["replay", str(folder), "--out", str(tmp_path / "r3"), "--acceptance", str(acc), *tight]) == 1
    rep = json.loads((tmp_path / "r3" / "replay.json").read_text())
    assert rep["acceptance_source"]["overrides"] == ["acceptance.alpha_tolerance_arcsec=0.001"]
    # An empty test date is the replay's time, written as such.
    assert (
        rep["instrument"]["test_date"] == rep["replayed_at"] and rep["instrument"]["test_date_is_replay_time"]
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["replay", "nonexist", "--out", "o"], "nonexist: no folder"),
        (["replay", "{f}", "--out", "o", "--set", "acceptance.test_date=yesterday"], "not an ISO 8601 date"),
        (["replay", "{f}", "--out", "o", "--set", "acceptance.test_date=2024-13-45"], "not an ISO 8601 date"),
        (["replay", "{f}", "--out", "o", "--acceptance", "{f}/bench.toml"], "holds [acceptance] only"),
    ],
)
def test_a_replay_refuses_in_one_line(saved, tmp_path, capsys, args, message):
    os.chdir(tmp_path)
    capsys.readouterr()
    assert main([a.replace("{f}", str(saved)) for a in args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "o").exists()


def test_a_launch_folder_is_a_jail_and_duplicates_are_left_out(saved, tmp_path):
    folder, outside = tmp_path / "stand", tmp_path / "outside"
    shutil.copytree(saved, folder)
    outside.mkdir()
    rows = _rows(folder)
    shutil.copy(folder / rows[0]["frame"], outside / "secret.png")
    shutil.copy(folder / rows[1]["frame"], folder / "frames" / "copy.png")  # the same bytes
    os.symlink(outside / "secret.png", folder / "frames" / "link.png")
    hostile = {
        "abs": str(outside / "secret.png"),
        "abs_missing": str(outside / "nothing.png"),
        "dotdot": "../outside/secret.png",
        "dotdot_missing": "../outside/nothing.png",
        "link": "frames/link.png",
        "same_file": rows[0]["frame"],
        "same_bytes": "frames/copy.png",
    }
    extra = [rows[0] | {"frame": f, "t_s": str(900.0 + k)} for k, f in enumerate(hostile.values())]
    extra.append(dict(rows[2]))  # the same launch, segment and t_s as line 4
    _write(folder, rows + extra)
    bench = load_bench(folder / "bench.toml", ["acceptance.min_good_frames=2"])
    result = run_replay(bench, folder)
    result.save(tmp_path / "out")
    bad = {b.line: b for b in result.bad_rows}
    first = len(rows) + 2
    outside_rows = [bad[first + k] for k in range(5)]
    assert {b.reason for b in outside_rows} == {"path_outside_folder"}
    assert len({b.detail for b in outside_rows}) == 1  # existing or not: the same words
    assert "secret" not in json.dumps([b.to_json() for b in result.bad_rows])
    assert bad[first + 5].reason == "duplicate_frame" and "line 2" in bad[first + 5].detail
    assert bad[first + 6].reason == "duplicate_frame" and "(SHA-256) as line 3" in bad[first + 6].detail
    assert bad[first + 7].reason == "duplicate_row" and "line 4" in bad[first + 7].detail
    assert len(result.rows) == len(rows) and result.good_rows == {0: 4, 1: 4}
    with open(tmp_path / "out" / "frames.csv", newline="") as f:
        assert not any("secret" in r["frame"] for r in csv.DictReader(f))


def test_a_frame_name_too_long_for_the_system_is_a_row_left_out(saved, tmp_path):
    folder = tmp_path / "stand"
    shutil.copytree(saved, folder)
    rows = _rows(folder)
    long_name = "frames/" + "x" * 300 + ".png"  # past NAME_MAX: is_file() raises ENAMETOOLONG
    _write(folder, rows + [rows[0] | {"frame": long_name, "t_s": "999.0"}])
    result = run_replay(load_bench(folder / "bench.toml", ["acceptance.min_good_frames=2"]), folder)
    (bad,) = result.bad_rows
    assert bad.line == len(rows) + 2 and bad.reason == "missing_frame" and "too long" in bad.detail
    assert len(result.rows) == len(rows)


def test_text_from_the_folder_is_harmless_in_files_plots_and_reading(saved, tmp_path):
    folder = tmp_path / "stand"
    shutil.copytree(saved, folder)
    rows = _rows(folder)
    cols = [*rows[0], "note"]
    for i, r in enumerate(rows):
        r["note"] = '=HYPERLINK("http://x")' if i == 0 else "+cmd|calc"
        r["launch"] = "$\\undefinedcmd$" if r["launch"] == "1" else "$$"
    # A BOM, spaces after the commas, and one field too many on a row.
    lines = [", ".join(cols)] + [", ".join(r[c] for c in cols) for r in rows]
    lines[1] += ", surplus"
    (folder / "launch.csv").write_text("\ufeff" + "\n".join(lines) + "\n", encoding="utf-8")
    parsed, columns = read_launch_rows(folder)
    assert columns[0] == "launch" and all(not hasattr(r, "reason") for r in parsed)
    assert parsed[0].values["extra"] == "surplus"
    bench = load_bench(folder / "bench.toml", ["acceptance.min_good_frames=2"])
    result = run_replay(bench, folder)
    result.save(tmp_path / "out")  # mathtext labels do not stop the plots
    assert len(result.rows) == len(rows) and (tmp_path / "out" / "report.html").stat().st_size > 0
    with open(tmp_path / "out" / "frames.csv", newline="") as f:
        got = list(csv.DictReader(f))
    notes = sorted(r["note"] for r in got)
    assert notes[0] == "'+cmd|calc" and notes[-1] == '\'=HYPERLINK("http://x")'
    assert [r["extra"] for r in got].count("surplus") == 1
    assert any(float(r["exact_alpha_error_arcsec"]) > 0 for r in got)  # numbers stay numbers
    with pytest.raises(ValueError, match="more than 3 rows"):
        read_launch_rows(folder, max_rows=3)


def test_bad_value_names_its_column(saved, tmp_path):
    folder = tmp_path / "stand"
    shutil.copytree(saved, folder, ignore=shutil.ignore_patterns("frames"))
    rows = _rows(folder)
    rows[0]["psi_deg"], rows[1]["t_s"] = "abc", "inf"
    _write(folder, rows)
    parsed, _ = read_launch_rows(folder)
    assert parsed[0].reason == "bad_value" and parsed[0].detail.startswith("psi_deg: 'abc'")
    assert parsed[1].reason == "bad_value" and parsed[1].detail.startswith("t_s:")


def test_many_bad_rows_are_summarised(saved, tmp_path, capsys):
    folder = tmp_path / "stand"
    shutil.copytree(saved, folder)
    rows = _rows(folder)
    junk = [rows[0] | {"t_s": str(1000 + k), "phi_deg": "x"} for k in range(300)]
    _write(folder, rows + junk)
    capsys.readouterr()
    acc = tmp_path / "criteria.toml"
    acc.write_text(PASS)
    assert main(["replay", str(folder), "--out", str(tmp_path / "out"), "--acceptance", str(acc)]) == 0
    out = capsys.readouterr().out
    assert out.count("bad_value") == 1 and len(out.splitlines()) < 60
    assert (tmp_path / "out" / "report.html").read_text().count("phi_deg: &#x27;x&#x27;") <= 60
    with open(tmp_path / "out" / "bad_rows.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == 300


def test_csv_cells_and_terminal_text_are_made_safe(tmp_path, capsys):
    assert spreadsheet_cell("=1+2") == "'=1+2" and spreadsheet_cell("@SUM(A1)") == "'@SUM(A1)"
    assert spreadsheet_cell("-12.5") == "-12.5" and spreadsheet_cell(-12.5) == -12.5
    assert spreadsheet_cell("-1+2") == "'-1+2" and spreadsheet_cell("plain") == "plain"
    write_rows_csv([{"a": "=cmd", "b": -3.0}, {"a": "x", "c": "+y"}], tmp_path / "t.csv")
    assert (tmp_path / "t.csv").read_text().splitlines() == ["a,b,c", "'=cmd,-3.0,", "x,,'+y"]
    assert printable("SN\x1d7\x1b[2J[bold]") == "SN\\x1d7\\x1b[2J[bold]"
    print_table(Table.of("from \x1b]0;title\x07", ("launch",), [("\x1b[31mred",), ("[/bold]",)]))
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out and "[/bold]" in out and "\\x1b[31mred" in out
