"""What the commands share: the bench arguments, ``--json``, ``--method``, the task options, the
count checks, the one-line errors and JSON printing.

Light on purpose: the CLI builds its whole parser from here and the command modules before it
knows the command, so this module imports only the standard library and the name tables
(:mod:`avubench.bench.limits`, :mod:`avubench.pipeline.method_names`); everything else is imported
by the command that runs.
"""

from __future__ import annotations

import argparse
import re
import sys
from typing import Any, NoReturn

from avubench.bench.limits import LIMITS, CountError, check_count
from avubench.pipeline.method_names import EXEC_TIMEOUT_S, METHOD_NAMES

__all__ = [
    "METHOD_HELP",
    "PLUGIN_FORMS",
    "Parser",
    "add_bench_args",
    "add_exec_timeout",
    "add_json",
    "add_max_memory",
    "add_method",
    "add_overwrite",
    "add_set",
    "add_tasks_where",
    "check_least",
    "check_limits",
    "check_out",
    "dump",
    "is_user_error",
    "load",
    "print_or_dump",
    "print_tables",
]

#: The forms of a centroid method besides the built-in names (bench/studies/methods.py).
PLUGIN_FORMS = (
    "MODULE:FUNCTION (a Python plug-in), exec:COMMAND (an outside program), or a name registered"
    " under avubench.centroiders"
)
#: How a centroid method is named on the command line.
METHOD_HELP = f"{', '.join(METHOD_NAMES)} (default mle), {PLUGIN_FORMS}"

#: A command's count options: the option's ``dest`` → (its name in :data:`LIMITS`, its least value,
#: or ``None`` where the command checks the least itself).
Counts = dict[str, tuple[str, int | None]]


#: What argparse takes for a negative number rather than an option: any float Python reads
#: (``-1e9``, ``-.5``, ``-inf``; argparse's own pattern knows ``-1`` and ``-1.5`` alone).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """argparse, with its errors as the CLI's other errors: one line ``avubench: error: …``, exit 2;
    an argument that reads as a negative float is a value (:data:`NEGATIVE_NUMBER`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        """Print ``message`` as one line and exit with 2 (argparse adds a usage block)."""
        self.exit(2, f"avubench: error: {message} (see {self.prog} --help)\n")


def add_set(p: argparse.ArgumentParser, help: str) -> None:
    """``--set SECTION.KEY=VALUE`` (repeatable): a bench key overridden."""
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE", help=help
    )


def add_correct_return_shift(p: argparse.ArgumentParser) -> None:
    """``--correct-return-shift``: the same as ``--set pipeline.correct_return_shift=true``."""
    p.add_argument(
        "--correct-return-shift",
        dest="overrides",
        action="append_const",
        const="pipeline.correct_return_shift=true",
        help="take the return shift the known geometry predicts (vignetting) off the centroid before "
        "solving (= --set pipeline.correct_return_shift=true)",
    )


def add_json(p: argparse.ArgumentParser, what: str = "a table") -> None:
    """``--json``: print JSON instead of ``what``."""
    p.add_argument("--json", action="store_true", help=f"print JSON instead of {what}")


def add_bench_args(p: argparse.ArgumentParser, with_json: bool = True) -> None:
    """``[BENCH] [--set SECTION.KEY=VALUE]… [--json]``: the bench file, its overrides, JSON output."""
    p.add_argument(
        "bench",
        nargs="?",
        default=None,
        metavar="BENCH",
        help="bench TOML file (default: the shipped bench)",
    )
    add_set(p, "override a bench key (repeatable), e.g. --set camera.focal_length_mm=60")
    if with_json:
        add_json(p)


def add_method(p: argparse.ArgumentParser, what: str = "") -> None:
    """``--method METHOD`` (default ``mle``) of the commands that centroid a frame."""
    p.add_argument("--method", default="mle", metavar="METHOD", help=f"centroid method{what}; {METHOD_HELP}")
    add_exec_timeout(p)


def add_exec_timeout(p: argparse.ArgumentParser) -> None:
    """``--exec-timeout S``: how long an ``exec:`` method's program may take on one frame."""
    p.add_argument(
        "--exec-timeout",
        type=float,
        default=EXEC_TIMEOUT_S,
        metavar="S",
        help=f"how long an exec: method's program may take on one frame, s (default {EXEC_TIMEOUT_S:g})",
    )


def add_max_memory(p: argparse.ArgumentParser) -> None:
    """``--max-memory GIB`` of the commands that render: their frames' peak is estimated first."""
    p.add_argument(
        "--max-memory",
        type=float,
        default=None,
        metavar="GIB",
        help="refuse a job whose frames are estimated to need more, GiB (default half the machine's memory)",
    )


def max_memory_bytes(args: argparse.Namespace) -> int | None:
    """``--max-memory`` in bytes (``None``: the default share of the machine's)."""
    gib = getattr(args, "max_memory", None)
    return None if gib is None else int(gib * 2**30)


def check_render_memory(args: argparse.Namespace, bench: Any) -> None:
    """Refuse, before any work, a rendering command whose frames would not fit in ``--max-memory``."""
    from avubench.bench.studies.cluster import check_workers
    from avubench.bench.studies.render_job import check_render_memory as check

    if getattr(args, "workers", None) is not None and not getattr(args, "scheduler", None):
        check_workers(args.workers)  # a count past its limit is said before the memory it would take
    from avubench.scenes.memory import MemoryLimitError

    workers = getattr(args, "workers", None) or 1
    try:
        check(bench, full=getattr(args, "full", False), workers=workers, max_memory=max_memory_bytes(args))
    except MemoryLimitError as e:  # the layer's words, in this command's options
        changes = ["a smaller camera (--set camera.width_px=… --set camera.height_px=…)"]
        if hasattr(args, "spp"):
            changes.append("fewer samples (--spp N)")
        if workers > 1:
            changes.append("fewer --workers")
        remedy = "use " + ", ".join(changes) + ", or raise --max-memory GIB"
        e.args = (e.said("--max-memory", remedy),)
        raise


def add_tasks_where(
    p: argparse.ArgumentParser, default: int = 1, help: str = "local worker processes (default 1: this one)"
) -> None:
    """``--workers K | --scheduler ADDRESS`` of the studies whose frames, launches or runs are tasks."""
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=default, help=help)
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing dask.distributed scheduler")
    p.add_argument("--worker-timeout", type=float, default=None, metavar="S",
                   help="seconds to wait for a scheduler's first worker (default 60)")  # fmt: skip
    p.add_argument("--max-workers", type=int, default=None, metavar="N",
                   help="allow more than 4 local workers per core")  # fmt: skip


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def check_limits(parser: argparse.ArgumentParser, args: argparse.Namespace, counts: Counts) -> None:
    """Each count option at most its :data:`LIMITS` value, or ``parser.error`` (one line, exit 2)."""
    for dest, (name, _) in counts.items():
        value, top = getattr(args, dest, None), LIMITS.get(name)
        if value is not None and top is not None and value > top:
            parser.error(f"{_flag(dest)} {value} is more than the {top:,} that avubench {args.command} takes")


def check_least(args: argparse.Namespace, counts: Counts) -> None:
    """Each count option at least its least value (:func:`avubench.bench.limits.check_count`);
    ``ValueError`` naming the option otherwise (``--workers must be at least 1; got 0``)."""
    for dest, (name, lo) in counts.items():
        value = getattr(args, dest, None)
        if value is None or lo is None:
            continue
        try:
            check_count(name, value, lo)
        except CountError as e:
            if e.top is not None:  # pragma: no cover - check_limits refused it while parsing
                raise
            raise ValueError(f"{_flag(dest)} must be at least {lo}; got {value}") from None


def load(args: argparse.Namespace) -> Any:
    """The bench of ``args``: BENCH (or the shipped one) with the ``--set`` overrides."""
    from avubench.bench.config import load_bench

    return load_bench(args.bench, args.overrides)


def dump(obj: Any) -> None:
    """Print ``obj`` as strict JSON (NaN as null), the form every ``--json`` prints."""
    from avubench.bench.output.files import json_text

    print(json_text(obj))


def print_tables(result: Any) -> None:
    """Print every table of ``result`` (its ``tables()``), one after another."""
    from avubench.bench.output.tables import print_table

    for table in result.tables():
        print_table(table)


def print_or_dump(result: Any, as_json: bool) -> None:
    """``result``'s JSON (``--json``) or its tables."""
    if as_json:
        dump(result.to_json())
    else:
        print_tables(result)


def add_overwrite(p: argparse.ArgumentParser) -> None:
    """``--overwrite``: replace an output folder that holds another kind of result."""
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="--out holds another kind of result (or files avubench did not write): replace it",
    )


def check_out(out: str, kind: str | None = None, overwrite: bool = False) -> None:
    """``OutputError`` where the folder ``out`` could not be made or written, or holds another
    kind of result than ``kind`` and ``overwrite`` is not asked for
    (:mod:`avubench.bench.output.folders`). Nothing is made: the result's ``save`` makes it once
    the work is done, so a folder that cannot be written is said before any work."""
    import os
    from pathlib import Path

    from avubench.bench.output.files import OutputError, ensure_dir

    if not str(out).strip():
        ensure_dir(out)  # its one-line message for an empty name
    p = q = Path(out)
    while not q.exists() and q != q.parent:
        q = q.parent
    if q.exists() and (not q.is_dir() or not os.access(q, os.W_OK | os.X_OK)):
        what = "is not a folder" if not q.is_dir() else "is not writable"
        raise OutputError(f"cannot create output folder '{p}': '{q}' {what}")
    if kind is not None:
        from avubench.bench.output.folders import check_folder

        check_folder(out, kind, overwrite, replace=kind != "dataset")  # a dataset is built in place


#: The errors a user's input causes (besides ``ValueError``), by the module that defines each: a
#: module not loaded cannot have raised its error, so none is imported to be checked.
USER_ERRORS = (
    ("avubench.bench.config", "BenchError"),
    ("avubench.bench.output.files", "OutputError"),
    ("avubench.bench.studies.dataset_folder", "DatasetError"),
    ("avubench.bench.studies.cluster", "ClusterError"),
)


def is_user_error(e: BaseException) -> bool:
    """Whether ``e`` is bad input (a bench value, a file, a folder, a scheduler): one line and exit 2."""
    if isinstance(e, ValueError):
        return True
    for module, name in USER_ERRORS:
        m = sys.modules.get(module)
        if m is not None and isinstance(e, getattr(m, name)):
            return True
    return False
