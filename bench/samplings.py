"""The dataset's spot samplings by name, apart from the dataset's code (numpy, Dask, the renderer).

:func:`avubench.bench.studies.dataset.plan_frames` implements each; the command line takes its
``--sampling`` choices from here without loading the study.
"""

from __future__ import annotations

__all__ = ["SAMPLINGS"]

#: grid, random and Latin-hypercube spots over the lit field, its rim (edge), or the frames of
#: the paper's launch protocol (campaign).
SAMPLINGS: tuple[str, ...] = ("grid", "random", "lhs", "edge", "campaign")
