"""The ``avubench`` command line.

Every command takes an optional bench file (the shipped default otherwise) and any number
of ``--set section.key=value`` overrides, and prints a readable table or, with ``--json``,
JSON. Bad input ends with a one-line ``avubench: error: …`` and exit code 2.

One module per command (or group): each registers its subparser (``add_parser(sub)``) and runs
it (``run(args) -> int``, the exit code), and may name its count options (``COUNTS``, checked
against :data:`avubench.bench.limits.LIMITS` before any work), a ``check(parser, args)`` of what
argparse cannot check, and ``COMPUTES = False`` when it computes nothing (no thread pools to pin).
The parser is built from the modules alone, which import nothing heavy: ``--version``, ``--help``
and ``bench show`` load no study, no renderer and no fitter; a command imports its study when it
runs.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from avubench import __version__
from avubench.bench.cli import (
    bench_show,
    budget,
    campaign,
    centroid,
    centroid_eval,
    compare,
    dataset,
    demo,
    field_map,
    fit_table,
    history,
    lens,
    method_error,
    predict,
    render,
    replay,
    score,
    selfcal,
    solve,
)
from avubench.bench.cli.common import (
    Parser,
    add_overwrite,
    check_least,
    check_limits,
    check_out,
    is_user_error,
)

__all__ = ["COMMANDS", "main"]

#: The commands, in the order ``avubench --help`` lists them.
COMMANDS: tuple[ModuleType, ...] = (
    bench_show, predict, solve, centroid, dataset, campaign, replay, history, budget, compare,
    fit_table, selfcal, centroid_eval, score, method_error, render, lens, field_map, demo,
)  # fmt: skip
_BY_NAME = {c.NAME: c for c in COMMANDS}


def _parser() -> argparse.ArgumentParser:
    ap = Parser(
        prog="avubench",
        description="Optical test-bench simulator for the autocollimation calibration of a ПО АВУ on a ТГС.",
    )
    ap.add_argument("--version", action="version", version=f"avubench {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
        p = sub.choices[command.NAME]
        if "--out" in p._option_string_actions and "--overwrite" not in p._option_string_actions:
            add_overwrite(p)  # every folder a command writes holds one kind of result
    return ap


def _parse(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> argparse.Namespace:
    """The arguments, with the checks argparse cannot make (one line and exit 2 otherwise)."""
    args = parser.parse_args(argv)
    command = _BY_NAME[args.command]
    check_limits(parser, args, getattr(command, "COUNTS", {}))
    if getattr(args, "seed", None) is not None and args.seed < 0:
        parser.error(f"--seed must be 0 or more; got {args.seed}")
    if hasattr(args, "worker_timeout"):  # the commands whose work runs as tasks (bench/studies/cluster.py)
        wt, mw = args.worker_timeout, args.max_workers
        if (wt is not None and not (math.isfinite(wt) and wt > 0)) or (mw is not None and mw < 1):
            parser.error(f"--worker-timeout must be above 0 and --max-workers at least 1; got {wt}, {mw}")
        from avubench.bench.studies.cluster import use_limits

        use_limits(wt, mw)
    mem = getattr(args, "max_memory", None)
    if mem is not None and not (math.isfinite(mem) and mem > 0):
        parser.error(f"--max-memory must be a positive number of GiB; got {mem}")
    if hasattr(command, "check"):
        command.check(parser, args)
    return args


def _one_line_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: Any = None,
) -> None:
    """A library's warning (numpy's RuntimeWarnings, …) as one line on standard error."""
    from avubench.bench.output.text import printable

    text = " ".join(str(message).split()) or category.__name__
    print(f"avubench: warning: {printable(text)} ({category.__name__})", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code: 0 done, 1 a measurement failed (no spot), a replay failed
    its acceptance or a history shows drift, 2 bad input, 130 interrupted."""
    parser = _parser()
    try:  # argparse exits on bad arguments, --help and --version: its code is returned
        args = _parse(parser, argv)
    except SystemExit as e:
        return e.code if isinstance(e.code, int) else 2
    command = _BY_NAME[args.command]
    if getattr(command, "COMPUTES", True):
        from avubench.bench.threads import pin_threads

        pin_threads()  # one BLAS/OpenMP thread: the fits are small, the cores are busy elsewhere
    try:
        check_least(args, getattr(command, "COUNTS", {}))
        if getattr(args, "out", None) is not None:
            kind = command.out_kind(args) if hasattr(command, "out_kind") else args.command
            check_out(args.out, kind, args.overwrite)  # said before any work
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning
            return int(command.run(args) or 0)
    except KeyboardInterrupt:
        print("avubench: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (| head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as e:
        if not is_user_error(e) or os.environ.get("AVUBENCH_DEBUG"):
            raise
        print(f"avubench: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
