"""Naming a centroid method on the command line: built-in, a Python plug-in, or an outside program.

:func:`method_of` turns ``--method`` text into what :func:`avubench.pipeline.measure.measure`
takes: a built-in name or a plug-in (:mod:`avubench.pipeline.plugins`: ``MODULE:FUNCTION`` or a
name registered under ``avubench.centroiders``), or, for ``exec:COMMAND``, an outside program.

``exec:COMMAND`` runs ``COMMAND`` (split as a shell would, not run by one) once per frame with the
frame's path appended as its last argument: the frame in DN as a 16-bit binary PGM (``P5``,
maxval 65535, big-endian; DN rounded and clipped to 0…65535), a format any language reads in a
few lines. The detected candidate's position is in the environment, ``AVUBENCH_HINT_X_PX`` and
``AVUBENCH_HINT_Y_PX``. The program prints one JSON object, ``{"x_px": …, "y_px": …}`` with an
optional ``"sigma_px"``, as the last line of its standard output. A non-zero exit, no JSON, more
than :data:`EXEC_STDOUT_BYTES` on standard output (read as it comes, never held beyond that), or
a run past ``exec_timeout_s`` (default :data:`EXEC_TIMEOUT_S`) is that frame's failure, its
standard error's last line in the reason, control characters escaped. The program runs in a
process group of its own, which is killed whole when it times out or ends (a child it left
behind goes with it). A command that is not found or not executable is refused when it is
named, before any frame is measured.
"""

from __future__ import annotations

import contextlib
import json
import os
import selectors
import shlex
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.bench.output.text import printable
from avubench.pipeline.method_names import EXEC_TIMEOUT_S
from avubench.pipeline.plugins import Plugin, resolve_method

__all__ = [
    "EXEC_PREFIX",
    "EXEC_STDOUT_BYTES",
    "EXEC_TIMEOUT_S",
    "exec_method",
    "method_name",
    "method_of",
    "run_capped",
]

EXEC_PREFIX = "exec:"
#: How long an ``exec:`` program may take on one frame, s (``--exec-timeout``).
#: The most an ``exec:`` program may print on its standard output (1 MB).
EXEC_STDOUT_BYTES = 1_000_000
#: How much of its standard error is kept: the end, for the last line.
_STDERR_TAIL_BYTES = 8192


def _program(argv0: str) -> str:
    """The executable ``argv0`` names (a path, or a name on ``PATH``); a one-line :class:`ValueError`
    if there is none."""
    if os.sep in argv0:
        if not Path(argv0).is_file():
            raise ValueError(f"exec: {argv0!r} is not a file")
        if not os.access(argv0, os.X_OK):
            raise ValueError(f"exec: {argv0!r} is not executable (chmod +x, or name its interpreter first)")
        return argv0
    found = shutil.which(argv0)
    if found is None:
        raise ValueError(f"exec: command {argv0!r} not found on PATH")
    return found


def _kill_group(pgid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):  # the group is already gone
        os.killpg(pgid, signal.SIGKILL)


def run_capped(
    argv: list[str], timeout_s: float, env: dict[str, str], max_stdout: int = EXEC_STDOUT_BYTES
) -> tuple[int, str, str]:
    """Run ``argv`` in a process group of its own: ``(exit code, stdout, end of stderr)``.

    Standard output is read as it comes and refused past ``max_stdout`` bytes
    (:class:`ValueError`); a run past ``timeout_s`` raises :class:`TimeoutError`. Either way, and
    when the program ends, its whole group is killed: nothing it started outlives the frame.
    The leader is reaped only after that, so that its group's id cannot have been reused."""
    proc = subprocess.Popen(
        argv,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,
    )
    deadline = time.monotonic() + timeout_s
    out, err = bytearray(), bytearray()
    try:
        with selectors.DefaultSelector() as sel:
            assert proc.stdout is not None and proc.stderr is not None
            sel.register(proc.stdout, selectors.EVENT_READ, out)
            sel.register(proc.stderr, selectors.EVENT_READ, err)
            while sel.get_map():
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"{argv[0]} ran past {timeout_s:g} s")
                for key, _ in sel.select(left):
                    chunk = os.read(key.fd, 65536)
                    if not chunk:
                        sel.unregister(key.fileobj)
                        continue
                    key.data.extend(chunk)
                    if key.data is out and len(out) > max_stdout:
                        raise ValueError(
                            f"{argv[0]} printed more than {max_stdout:,} bytes on its standard output"
                        )
                    if key.data is err and len(err) > 2 * _STDERR_TAIL_BYTES:
                        del err[:-_STDERR_TAIL_BYTES]
        # Both pipes closed: wait for the leader to exit, without reaping it yet.
        while os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is None:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{argv[0]} ran past {timeout_s:g} s")
            time.sleep(0.005)
    finally:
        _kill_group(proc.pid)
        proc.wait()
        for f in (proc.stdout, proc.stderr):
            if f is not None:
                f.close()
    tail = bytes(err[-_STDERR_TAIL_BYTES:])
    return proc.returncode, out.decode("utf-8", "replace"), tail.decode("utf-8", "replace")


def exec_method(command: str, timeout_s: float = EXEC_TIMEOUT_S) -> Plugin:
    """The outside program ``command`` as a centroid method (module docstring); a one-line
    :class:`ValueError` when ``command`` names no program that can be run."""
    argv = shlex.split(command)
    if not argv:
        raise ValueError("exec: needs a command, e.g. --method exec:'./my_centroider --fast'")
    if not timeout_s > 0:
        raise ValueError(f"--exec-timeout must be more than 0 s; got {timeout_s:g}")
    _program(argv[0])

    def run(frame: NDArray[np.float64], hint: tuple[float, float]) -> tuple[float, ...]:
        import cv2

        with tempfile.TemporaryDirectory(prefix="avubench-exec-") as tmp:
            path = Path(tmp) / "frame.pgm"
            if not cv2.imwrite(str(path), np.clip(np.rint(np.nan_to_num(frame)), 0, 65535).astype(np.uint16)):
                raise OSError(f"cannot write the frame for {argv[0]}")
            env = {**os.environ, "AVUBENCH_HINT_X_PX": repr(hint[0]), "AVUBENCH_HINT_Y_PX": repr(hint[1])}
            try:
                code, stdout, stderr = run_capped([*argv, str(path)], timeout_s, env)
            except OSError as e:
                raise OSError(f"cannot run {argv[0]}: {e.strerror or e}") from None
        said = printable(stderr.strip().splitlines()[-1][:300]) if stderr.strip() else ""
        if code != 0:
            raise RuntimeError(f"{argv[0]} exited with {code}" + (f": {said}" if said else ""))
        lines = stdout.strip().splitlines()
        try:
            obj: dict[str, Any] = json.loads(lines[-1])
            x, y = float(obj["x_px"]), float(obj["y_px"])
        except (IndexError, ValueError, KeyError, TypeError):
            raise ValueError(f"{argv[0]} printed no JSON object with x_px and y_px") from None
        return (x, y, float(obj["sigma_px"])) if "sigma_px" in obj else (x, y)

    return Plugin(f"{EXEC_PREFIX}{command}", run)


def method_of(spec: str, exec_timeout_s: float = EXEC_TIMEOUT_S) -> str | Plugin:
    """What ``--method spec`` names (module docstring); a one-line :class:`ValueError` if nothing.
    ``exec_timeout_s``: how long an ``exec:`` program may take on a frame (``--exec-timeout``)."""
    if spec.startswith(EXEC_PREFIX):
        return exec_method(spec[len(EXEC_PREFIX) :], exec_timeout_s)
    return resolve_method(spec)


def method_name(method: str | Plugin) -> str:
    """The name a method is reported under."""
    return method.name if isinstance(method, Plugin) else method
