"""One progress protocol for every study: ``progress(stage, done, total)``.

A study (campaign, budget, compare, dataset, centroid evaluation) takes ``progress:
Progress | None`` and calls it after each unit of work with the name of its stage (``"campaign"``,
``"budget"``, ``"autocollimation"``, ``"legacy stand"``, …), the units done and the units in
that stage. It never imports rich: :func:`progress_bar` turns the protocol into rich bars for
the CLI, one bar per stage, and anything else (a test, a notebook, a log) can pass its own
callable.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator
from typing import TextIO

__all__ = ["Progress", "counter", "plain_lines", "progress_bar", "report"]

#: ``progress(stage, done, total)``: ``done`` of ``total`` units of ``stage`` are finished.
Progress = Callable[[str, int, int], None]


def report(progress: Progress | None, stage: str, done: int, total: int) -> None:
    """Call ``progress`` if there is one."""
    if progress is not None:
        progress(stage, done, total)


#: Seconds between two plain progress lines of one stage.
PLAIN_EVERY_S = 10.0


def plain_lines(stream: TextIO, every_s: float = PLAIN_EVERY_S) -> Progress:
    """A :data:`Progress` that writes plain lines ``stage: done/total (p %), about T s left`` to
    ``stream``: the first and last of each stage, and one at most every ``every_s`` seconds between
    them (logs, CI)."""
    last: dict[str, float] = {}
    began: dict[str, float] = {}

    def update(stage: str, done: int, total: int) -> None:
        now = time.monotonic()
        first, final = stage not in last, done >= total
        began.setdefault(stage, now)
        if first or final or now - last[stage] >= every_s:
            last[stage] = now
            pct = f" ({100.0 * done / total:.0f} %)" if total else ""
            spent = now - began[stage]
            left = (
                f", about {spent * (total - done) / done:.0f} s left"
                if 0 < done < total and spent > 0
                else ""
            )
            stream.write(f"{stage}: {done}/{total}{pct}{left}\n")
            stream.flush()

    return update


@contextlib.contextmanager
def progress_bar(enabled: bool = True, transient: bool = False) -> Iterator[Progress]:
    """A :data:`Progress` that draws one rich bar per stage on a terminal, plain throttled lines on
    standard error otherwise (:func:`plain_lines`), and nothing when ``enabled`` is false."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
    from rich.progress import Progress as RichProgress

    if enabled and not sys.stderr.isatty():
        yield plain_lines(sys.stderr)
        return

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with RichProgress(*columns, transient=transient, disable=not enabled) as bar:
        tasks: dict[str, object] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(stage, total=total)
            bar.update(tasks[stage], completed=done, total=total)  # type: ignore[arg-type]

        yield update


def counter(progress: Progress | None, stage: str, total: int) -> Callable[[], None]:
    """A callable that reports one more unit of ``stage`` done each time it is called."""
    done = 0

    def step() -> None:
        nonlocal done
        done += 1
        report(progress, stage, done, total)

    return step
