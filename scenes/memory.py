"""How much memory a job may take: the limit, and the one-line refusal of a job estimated beyond it.

A job that allocates per pixel (rendering a frame, its detector models, its files) estimates its
peak first (:func:`avubench.scenes.render.render_memory_bytes`) and is refused beyond the limit
with the estimate named, before anything is allocated: ``--set camera.width_px=65536 --set
camera.height_px=65536`` would ask for hundreds of GiB. The limit is ``max_memory`` bytes where
given (the CLI's ``--max-memory``), else :data:`MEMORY_SHARE` of this machine's memory (its
physical memory, or its cgroup's limit where that is lower).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["MEMORY_SHARE", "MemoryLimitError", "check_memory", "default_max_memory", "machine_memory_bytes"]

#: The share of the machine's memory one job may take by default.
MEMORY_SHARE = 0.5


class MemoryLimitError(ValueError):
    """A job estimated to need more memory than it may take; its message is one line.

    ``what`` names the job, ``need_bytes`` its estimate, ``limit_bytes`` the limit, ``given`` whether
    the caller set it (``max_memory``). The message names what to change in this layer's terms
    (a smaller camera or ROI, a larger ``max_memory``); a front end words it in its own with
    :meth:`said` (the CLI: ``--max-memory``, ``--spp``)."""

    def __init__(self, what: str, need_bytes: float, limit_bytes: int, given: bool) -> None:
        self.what, self.need_bytes, self.limit_bytes, self.given = what, need_bytes, limit_bytes, given
        super().__init__(self.said("max_memory", "use a smaller camera or ROI, or a larger max_memory"))

    def __reduce__(self) -> tuple[type, tuple[str, float, int, bool]]:  # raised in a worker, read here
        return type(self), (self.what, self.need_bytes, self.limit_bytes, self.given)

    def said(self, limit_name: str, remedy: str) -> str:
        """The message with the limit called ``limit_name`` (where the caller set it) and ``remedy``."""
        whose = (
            limit_name
            if self.given
            else f"{MEMORY_SHARE:.0%} of this machine's {_gib(machine_memory_bytes())}"
        )
        need, limit = _gib(self.need_bytes), _gib(self.limit_bytes)
        return f"{self.what} needs about {need}, more than the {limit} allowed ({whose}); {remedy}"


def machine_memory_bytes() -> int:
    """This machine's memory, bytes: physical memory, or the cgroup's limit where it is lower."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    for limit in (Path("/sys/fs/cgroup/memory.max"), Path("/sys/fs/cgroup/memory/memory.limit_in_bytes")):
        try:
            text = limit.read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            total = min(total, int(text))
    return total


def default_max_memory() -> int:
    """The default limit: :data:`MEMORY_SHARE` of :func:`machine_memory_bytes`."""
    return int(MEMORY_SHARE * machine_memory_bytes())


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def check_memory(need_bytes: float, what: str, max_memory: int | None = None) -> None:
    """:class:`MemoryLimitError` if ``need_bytes`` exceeds ``max_memory`` (default
    :func:`default_max_memory`); ``what`` names the job in the message."""
    limit = default_max_memory() if max_memory is None else max_memory
    if need_bytes > limit:
        raise MemoryLimitError(what, need_bytes, limit, max_memory is not None)
