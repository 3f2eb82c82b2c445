"""A one-line description of the machine, printed beside every timing and figure."""

from __future__ import annotations

import os
import platform
from pathlib import Path

__all__ = ["machine_description"]


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_description() -> str:
    """E.g. ``Linux x86_64, 2 cores (Intel(R) Xeon(R) Processor), Python 3.11.7``."""
    return (
        f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores ({_cpu_model()}), "
        f"Python {platform.python_version()}"
    )
