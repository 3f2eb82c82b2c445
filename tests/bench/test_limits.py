"""One table of count limits (bench/limits.py): the library names the parameter, the CLI its flag."""

from __future__ import annotations

import pytest

from avubench.bench.cli import main
from avubench.bench.limits import LIMITS, CountError, check_count


def test_check_count_names_the_parameter():
    assert check_count("launches", 1) == 1 and check_count("launches", LIMITS["launches"]) == 10_000
    with pytest.raises(CountError, match=r"^launches = 0 must be at least 1$") as low:
        check_count("launches", 0)
    assert (low.value.name, low.value.value, low.value.lo, low.value.top) == ("launches", 0, 1, None)
    with pytest.raises(ValueError, match=r"^launches = 20000 is more than the 10,000 allowed$") as high:
        check_count("launches", 20_000)
    assert high.value.top == 10_000
    assert check_count("mc_launches", 2, lo=2) == 2
    with pytest.raises(CountError, match="mc_launches = 1 must be at least 2"):
        check_count("mc_launches", 1, lo=2)
    assert check_count("workers", 10**6) == 10**6  # no upper limit for a name not in the table


def test_the_two_kinds_of_draws_have_their_own_limits():
    assert LIMITS["method_error_draws"] == 1_000_000 and LIMITS["compare_draws"] == 100_000
    check_count("method_error_draws", 200_000)
    with pytest.raises(CountError):
        check_count("compare_draws", 200_000)


def test_the_studies_check_the_same_table():
    from avubench.bench.config import load_bench
    from avubench.bench.studies.cluster import Tasks
    from avubench.bench.studies.dataset import MAX_FRAMES, plan_frames

    assert LIMITS["frames"] == MAX_FRAMES
    with pytest.raises(CountError, match="frames = 0 must be at least 1"):
        plan_frames(load_bench(), 0, "grid")
    with pytest.raises(CountError, match="workers = 0 must be at least 1"):
        Tasks(0)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["campaign", "--launches", "20000", "--out", "D"],
         "--launches 20000 is more than the 10,000 that avubench campaign takes"),
        (["compare", "--instruments", "10001", "--out", "D"], "--instruments 10001 is more than the 10,000"),
        (["centroid-eval", "--phases", "1001", "--out", "D"], "--phases 1001 is more than the 1,000"),
        (["fit-table", "--paper-table", "--mc-launches", "10001", "--out", "D"],
         "--mc-launches 10001 is more than the 10,000"),
        (["campaign", "--launches", "0", "--out", "D"], "--launches must be at least 1; got 0"),
        (["compare", "--draws", "0", "--out", "D"], "--draws must be at least 1; got 0"),
        (["centroid-eval", "--trials", "0", "--out", "D"], "--trials must be at least 1; got 0"),
        (["dataset", "--frames", "2", "--workers", "0", "--out", "D"], "--workers must be at least 1; got 0"),
        (["fit-table", "--paper-table", "--workers", "0", "--out", "D"],
         "--workers must be at least 1; got 0"),
        (["fit-table", "--paper-table", "--mc-launches", "-1", "--out", "D"],
         "--mc-launches must be 0 (no refinement) or at least 2; got -1"),
        (["render", "--spp", "0", "--out", "D"], "--spp must be at least 1; got 0"),
    ],
)  # fmt: skip
def test_the_cli_names_its_flag_before_any_work(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("avubench: error: ") and message in err
    assert not list(tmp_path.iterdir())
