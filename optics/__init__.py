"""Frames, the paper's C-matrix chain, the analytic autocollimation model and camera geometry.

Every convention here is fixed by ``docs/CONVENTIONS.md``, which points to
``METHOD.md`` (the project's restatement of the paper). Internally: radians,
metres, passive direction-cosine matrices named ``C_<to>_<from>`` or by the paper's names.
"""
