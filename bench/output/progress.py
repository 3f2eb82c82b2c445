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
from collections.abc import Callable, Iterator

__all__ = ["Progress", "counter", "progress_bar", "report"]

#: ``progress(stage, done, total)``: ``done`` of ``total`` units of ``stage`` are finished.
Progress = Callable[[str, int, int], None]


def report(progress: Progress | None, stage: str, done: int, total: int) -> None:
    """Call ``progress`` if there is one."""
    if progress is not None:
        progress(stage, done, total)


@contextlib.contextmanager
def progress_bar(enabled: bool = True, transient: bool = False) -> Iterator[Progress]:
    """A :data:`Progress` that draws one rich bar per stage (nothing when ``enabled`` is false)."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
    from rich.progress import Progress as RichProgress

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
