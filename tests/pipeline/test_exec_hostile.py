"""Issue 23, group 8: an ``exec:`` program that hangs, floods, is mistyped or writes escapes."""

from __future__ import annotations

import os
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.output.text import printable
from avubench.bench.studies.methods import EXEC_STDOUT_BYTES, method_of

_Y, _X = np.mgrid[0:32, 0:32]
#: A spot at (15.3, 16.6) px on a noisy background: the pipeline finds it and hands it on.
FRAME = 100.0 + 5000.0 * np.exp(-((_X - 15.3) ** 2 + (_Y - 16.6) ** 2) / 4.0)
FRAME += np.random.default_rng(1).normal(0.0, 3.0, FRAME.shape)


def _program(tmp_path: Path, name: str, body: str) -> str:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return f"exec:{sys.executable} {path}"


def _gone(pid: int) -> bool:
    """Whether ``pid`` no longer runs (gone, or a zombie its new parent has not reaped yet)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return True
    return state in ("Z", "X")


def _wait_gone(pid: int, within_s: float = 5.0) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        if _gone(pid):
            return True
        time.sleep(0.05)
    return False


FORKS = """
    import os, sys, time
    pid = os.fork()
    if pid == 0:  # the child: sleeps on, its stdout closed so that no pipe waits for it
        os.close(1); os.close(2)
        time.sleep(300)
        os._exit(0)
    open(sys.argv[1], "w").write(str(pid))
    {after}
"""


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_a_hung_program_is_killed_with_its_child_after_the_timeout(tmp_path):
    pidfile = tmp_path / "child.pid"
    spec = _program(tmp_path, "hangs.py", FORKS.format(after="time.sleep(300)"))
    plugin = method_of(f"{spec} {pidfile}", exec_timeout_s=1.0)
    t0 = time.monotonic()
    c, why = plugin.measure(FRAME, (7.0, 8.0))
    assert time.monotonic() - t0 < 5.0
    assert "method_failed" in c.flags and "ran past 1 s" in why
    assert _wait_gone(int(pidfile.read_text()))


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_a_child_left_behind_by_a_program_that_ended_is_killed(tmp_path):
    pidfile = tmp_path / "child.pid"
    spec = _program(tmp_path, "leaves.py", FORKS.format(after='print(\'{"x_px": 7.0, "y_px": 8.0}\')'))
    c, why = method_of(f"{spec} {pidfile}").measure(FRAME, (7.0, 8.0))
    assert why is None and (c.x, c.y) == (7.0, 8.0)
    assert _wait_gone(int(pidfile.read_text()))


def test_a_flood_on_stdout_is_refused_without_holding_it(tmp_path):
    import tracemalloc

    spec = _program(
        tmp_path,
        "floods.py",
        """
        import sys
        block = b"x" * 65536
        for _ in range(400):  # 26 MB, far past the cap
            sys.stdout.buffer.write(block)
        """,
    )
    tracemalloc.start()
    try:
        c, why = method_of(spec).measure(FRAME, (7.0, 8.0))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "method_failed" in c.flags and f"more than {EXEC_STDOUT_BYTES:,} bytes" in why
    assert peak < 4 * EXEC_STDOUT_BYTES


def test_a_command_that_cannot_run_is_refused_up_front(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plain.txt").write_text("not a program\n")
    os.chmod(tmp_path / "plain.txt", 0o644)
    cases = [("exec:./nope", "'./nope' is not a file"), ("exec:no-such-program-xyz", "not found on PATH")]
    if os.geteuid() != 0:  # root may run any file
        cases.append(("exec:./plain.txt", "is not executable"))
    for spec, message in cases:
        with pytest.raises(ValueError, match=message):
            method_of(spec)
    t0 = time.monotonic()
    assert main(["campaign", "--launches", "1", "--out", str(tmp_path / "c"), "--method", "exec:./nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'./nope' is not a file" in err
    assert not (tmp_path / "c").exists() and time.monotonic() - t0 < 10.0


def test_control_characters_in_stderr_are_escaped(tmp_path):
    spec = _program(
        tmp_path,
        "shouts.py",
        """
        import sys
        sys.stderr.write("\\x1b[2J\\x1b]0;owned\\x07 bad calibration\\n")
        sys.exit(4)
        """,
    )
    c, why = method_of(spec).measure(FRAME, (7.0, 8.0))
    assert "method_failed" in c.flags and "exited with 4" in why
    assert "\x1b" not in why and "\x07" not in why and "\\x1b[2J" in why and "bad calibration" in why
    assert printable("plain Ω text") == "plain Ω text"


def test_the_cli_takes_exec_timeout(tmp_path, capsys):
    np.save(tmp_path / "f.npy", FRAME)
    spec = _program(tmp_path, "slow.py", "import time\ntime.sleep(30)\n")
    rc = main(["centroid", str(tmp_path / "f.npy"), "--method", spec, "--exec-timeout", "0.5", "--json"])
    assert rc == 1 and "ran past 0.5 s" in capsys.readouterr().out  # not the default 60 s
    assert main(["centroid", str(tmp_path / "f.npy"), "--method", spec, "--exec-timeout", "0"]) == 2
    assert "--exec-timeout must be more than 0 s" in capsys.readouterr().err
