"""Messages (issue 23, group 11's leftovers): any float after ``--spot``, libraries' warnings and
libpng's lines folded into one line."""

from __future__ import annotations

import json
import os
import warnings

import numpy as np
import pytest

from avubench.bench.cli import main, predict
from avubench.bench.output.files import OutputError, write_png


@pytest.mark.parametrize(
    ("spot", "message"),
    [
        (["1e9", "-1e9"], "the spot (1e+09, -1e+09) px is off the 1024×1024 CCD"),
        (["1e300", "-1e300"], "px is off the 1024×1024 CCD"),
        (["513", "-inf"], "spot position must be finite numbers; got (513.0, -inf)"),
        (["-.5e3", "512"], "the spot (-500, 512) px is off"),
    ],
)
def test_spot_takes_any_float_and_refuses_in_one_line(capsys, spot, message):
    assert main(["solve", "--spot", *spot]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "expected 2 arguments" not in err


def test_a_spot_in_exponent_notation_gives_an_honest_result(capsys):
    assert main(["solve", "--spot", "5.1374e2", "-1e-1", "--json"]) == 0  # y = −0.1 px: on the CCD's edge
    assert json.loads(capsys.readouterr().out)


def test_a_librarys_warning_is_one_line(capsys, monkeypatch):
    def warns(args):
        warnings.warn("overflow encountered in multiply\n  return a * b", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(predict, "run", warns)
    with warnings.catch_warnings():
        warnings.simplefilter("default")  # shown, as outside the tests (which make warnings errors)
        assert main(["predict"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == ["avubench: warning: overflow encountered in multiply return a * b (RuntimeWarning)"]


def test_libpngs_lines_go_into_the_one_line_error(tmp_path, monkeypatch):
    import cv2

    def disk_full(path: str, image: np.ndarray) -> bool:
        os.write(2, b"libpng error: Write Error\n")  # what libpng prints on a full disk
        return False

    monkeypatch.setattr(cv2, "imwrite", disk_full)
    with pytest.raises(OutputError, match=r"could not write '.*' \(libpng error: Write Error\)") as e:
        write_png(tmp_path / "a.png", np.zeros((4, 4), np.uint16))
    assert "\n" not in str(e.value) and not list(tmp_path.iterdir())
