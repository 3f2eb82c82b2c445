"""Naming a centroid method on the command line: built-in, a Python plug-in, or an outside program.

:func:`method_of` turns ``--method`` text into what :func:`avubench.pipeline.measure.measure`
takes: a built-in name or a plug-in (:mod:`avubench.pipeline.plugins`: ``MODULE:FUNCTION`` or a
name registered under ``avubench.centroiders``), or, for ``exec:COMMAND``, an outside program.

``exec:COMMAND`` runs ``COMMAND`` (split as a shell would, not run by one) once per frame with the
frame's path appended as its last argument: the frame in DN as a 16-bit binary PGM (``P5``,
maxval 65535, big-endian; DN rounded and clipped to 0…65535), a format any language reads in a
few lines. The detected candidate's position is in the environment, ``AVUBENCH_HINT_X_PX`` and
``AVUBENCH_HINT_Y_PX``. The program prints one JSON object, ``{"x_px": …, "y_px": …}`` with an
optional ``"sigma_px"``, as the last line of its standard output. A non-zero exit, no JSON, or
a run past ``timeout_s`` is that frame's failure, its standard error's last line in the reason.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from avubench.pipeline.plugins import Plugin, resolve_method

__all__ = ["EXEC_PREFIX", "exec_method", "method_name", "method_of"]

EXEC_PREFIX = "exec:"


def exec_method(command: str, timeout_s: float = 60.0) -> Plugin:
    """The outside program ``command`` as a centroid method (module docstring)."""
    argv = shlex.split(command)
    if not argv:
        raise ValueError("exec: needs a command, e.g. --method exec:'./my_centroider --fast'")

    def run(frame: NDArray[np.float64], hint: tuple[float, float]) -> tuple[float, ...]:
        import cv2

        with tempfile.TemporaryDirectory(prefix="avubench-exec-") as tmp:
            path = Path(tmp) / "frame.pgm"
            if not cv2.imwrite(str(path), np.clip(np.rint(np.nan_to_num(frame)), 0, 65535).astype(np.uint16)):
                raise OSError(f"cannot write the frame for {argv[0]}")
            env = {**os.environ, "AVUBENCH_HINT_X_PX": repr(hint[0]), "AVUBENCH_HINT_Y_PX": repr(hint[1])}
            try:
                r = subprocess.run(
                    [*argv, str(path)], capture_output=True, text=True, timeout=timeout_s, env=env
                )
            except subprocess.TimeoutExpired:
                raise TimeoutError(f"{argv[0]} ran past {timeout_s:g} s") from None
            except OSError as e:
                raise OSError(f"cannot run {argv[0]}: {e.strerror or e}") from None
        said = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""
        if r.returncode != 0:
            raise RuntimeError(f"{argv[0]} exited with {r.returncode}" + (f": {said}" if said else ""))
        lines = r.stdout.strip().splitlines()
        try:
            obj: dict[str, Any] = json.loads(lines[-1])
            x, y = float(obj["x_px"]), float(obj["y_px"])
        except (IndexError, ValueError, KeyError, TypeError):
            raise ValueError(f"{argv[0]} printed no JSON object with x_px and y_px") from None
        return (x, y, float(obj["sigma_px"])) if "sigma_px" in obj else (x, y)

    return Plugin(f"{EXEC_PREFIX}{command}", run)


def method_of(spec: str) -> str | Plugin:
    """What ``--method spec`` names (module docstring); a one-line :class:`ValueError` if nothing."""
    if spec.startswith(EXEC_PREFIX):
        return exec_method(spec[len(EXEC_PREFIX) :])
    return resolve_method(spec)


def method_name(method: str | Plugin) -> str:
    """The name a method is reported under."""
    return method.name if isinstance(method, Plugin) else method
