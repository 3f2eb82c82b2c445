"""BLAS and OpenMP threads are pinned once per process, the pools loaded later included."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

from avubench.bench.threads import THREAD_VARIABLES


def _pools(code: str, **env: str) -> list[dict]:
    base = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env={**base, **env}
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


PROGRAM = """
    import json
    import numpy  # loaded before: limited by threadpoolctl
    from avubench.bench.threads import pin_threads
    pin_threads()
    import scipy.optimize  # scipy's own OpenBLAS, loaded after: limited by the environment
    from threadpoolctl import threadpool_info
    print(json.dumps([{"api": i["internal_api"], "threads": i["num_threads"]} for i in threadpool_info()]))
"""


def test_every_pool_has_one_thread_after_pinning():
    pools = _pools(PROGRAM)
    assert pools and all(p["threads"] == 1 for p in pools), pools


def test_a_users_own_setting_is_kept():
    pools = _pools(PROGRAM, OPENBLAS_NUM_THREADS="2")
    assert pools and all(p["threads"] == 2 for p in pools if p["api"] == "openblas"), pools
