"""The command line loads what a command uses, after parsing (issue 27: a quick command line).

``--version``, ``--help`` and ``bench show`` build the whole parser and read the bench, and must
load no fitter (scipy.optimize), no renderer (mitsuba, drjit), no Dask, no plotting, no image
or table library, no study and, for the thin lens's bench, not even numpy (0.12 s of a 0.3 s
start: the bench's sections build the SI objects of :mod:`avubench.optics` only when asked):
each is checked in a fresh interpreter's ``sys.modules``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

HEAVY = (
    "scipy.optimize", "rich", "mitsuba", "drjit", "dask", "distributed", "matplotlib", "cv2",
    "pyarrow", "threadpoolctl", "avubench.bench.studies",
    # the version is package/_version.py's: importlib.metadata (and the email parser under it)
    # cost 0.2 s of the start-up
    "importlib.metadata", "email",
    "numpy",
)  # fmt: skip

PROBE = """
import io, json, sys, contextlib
from avubench.bench.cli import main
with contextlib.redirect_stdout(io.StringIO()) as out:
    code = main({argv!r})
print(json.dumps({{"code": code, "out": out.getvalue(), "modules": sorted(sys.modules)}}))
"""


def _run(argv: list[str]) -> dict:
    from avubench.bench.threads import THREAD_VARIABLES

    # Without the thread variables (the suite's process sets them): pin_threads() then loads
    # threadpoolctl exactly when a command computes.
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    r = subprocess.run(
        [sys.executable, "-c", PROBE.format(argv=argv)], capture_output=True, text=True, timeout=120, env=env
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["bench", "show"], ["bench", "show", "--json"]])
def test_the_quick_commands_load_no_heavy_module(argv):
    seen = _run(argv)
    assert seen["code"] == 0 and seen["out"]
    loaded = [m for m in seen["modules"] if any(m == h or m.startswith(h + ".") for h in HEAVY)]
    assert not loaded, loaded


def test_the_probe_sees_a_heavy_module_when_a_command_loads_one():
    # The check can fail: predict runs a study, which loads the studies package (and pins threads).
    seen = _run(["predict", "--json"])
    assert seen["code"] == 0 and "avubench.bench.studies" in seen["modules"]
    assert "threadpoolctl" in seen["modules"]


def test_the_version_is_the_installed_distributions():
    """package/_version.py is the one place the version is written; pyproject reads it."""
    from importlib.metadata import version

    import avubench

    assert avubench.__version__ == version("avubench")
