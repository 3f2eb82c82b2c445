"""Start-up time of the command line: ``avubench --version`` and ``avubench bench show`` beside
``python -c pass``, each the median of N fresh processes (the wall clock around ``subprocess``,
and the child's CPU time).

Run: ``.venv/bin/python benchmarks/cli_startup.py [--runs N]``

Target (issue 27): both commands in at most 0.25 s. The CLI builds its parser from
``bench/cli/`` alone and a command imports its study only when it runs, so these two load no
renderer, no fitter, no Dask and no rich (``tests/bench/test_cli_imports.py``); what remains is
Python, numpy and the bench file.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from avubench.bench.output.machine import machine_description

#: The commands timed, as argument lists after the interpreter.
COMMANDS = {
    "python -c pass": ["-c", "pass"],
    "avubench --version": ["-m", "avubench", "--version"],
    "avubench bench show": ["-m", "avubench", "bench", "show"],
}


def median_s(argv: list[str], runs: int) -> tuple[float, float]:
    """The median wall time and the median CPU time (user + system) of ``runs`` fresh
    ``python argv`` processes, output discarded. On a busy machine the wall time waits for the
    cores; the CPU time is what the process itself spent."""
    wall, cpu = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *argv], check=True, stdout=subprocess.DEVNULL)
        wall.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return statistics.median(wall), statistics.median(cpu)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=11, help="processes per command (default 11)")
    runs = ap.parse_args().runs
    for argv in COMMANDS.values():  # one warm-up each: bytecode caches, the file system's
        subprocess.run([sys.executable, *argv], check=True, stdout=subprocess.DEVNULL)
    print(f"machine: {machine_description()}")
    print(f"median of {runs} fresh processes: wall clock, CPU (user + system)")
    for name, argv in COMMANDS.items():
        wall, cpu = median_s(argv, runs)
        print(f"  {name:<22} {wall:6.3f} s  {cpu:6.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
