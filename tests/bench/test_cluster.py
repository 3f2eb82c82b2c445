"""Tasks in this process or on Dask: the same results in order, one BLAS thread per worker."""

from __future__ import annotations

import json
import os

import pytest

from avubench.bench.config import load_bench
from avubench.bench.studies.budget import error_budget
from avubench.bench.studies.cluster import ClusterError, Tasks
from tests.bench.dataset_tasks import drjit_threads, worker_state


def test_tasks_map_in_order_here_and_on_two_workers():
    items = [(k,) for k in range(7)]
    seen: list[int] = []
    with Tasks(1) as here:
        local = here.map(worker_state, items, lambda r: seen.append(r[0]))
    assert seen == list(range(7)) and {r[3] for r in local} == {str(os.getpid())}
    finished: list[int] = []
    with Tasks(2) as two:
        remote = two.map(worker_state, items, lambda r: finished.append(r[0]))
    assert [r[:2] for r in remote] == [r[:2] for r in local] == [(k, k * k) for k in range(7)]
    assert sorted(finished) == list(range(7))
    assert str(os.getpid()) not in {r[3] for r in remote}
    assert {r[2] for r in remote} == {1}  # BLAS pinned to one thread in every worker


def test_tasks_refuse_no_workers_and_an_unreachable_scheduler():
    with pytest.raises(ValueError, match="workers = 0 must be at least 1"):
        Tasks(0)
    unreachable = pytest.raises(
        ClusterError, match=r"cannot start on the Dask scheduler at tcp://127\.0\.0\.1:1"
    )
    with unreachable, Tasks(scheduler="tcp://127.0.0.1:1", timeout_s=1.0):
        pass


def test_a_schedulers_workers_share_their_machines_cores():
    # Workers started apart from the run (here a local cluster reached by its address): each
    # task's drjit pool is the machine's cores over the Dask threads on it (two here), not
    # drjit's default of every core a worker.
    import logging

    from dask.distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
        scheduler_kwargs={"dashboard_address": ":0"}, silence_logs=logging.CRITICAL,
    ) as cluster, Tasks(scheduler=cluster.scheduler_address) as tasks:  # fmt: skip
        seen = tasks.map(drjit_threads, [(k,) for k in range(4)])
    assert [k for k, _ in seen] == list(range(4))
    assert {n for _, n in seen} == {max(1, (os.cpu_count() or 1) // 2)}


@pytest.mark.slow
def test_a_budget_on_two_workers_is_the_serial_budget():
    # Each run (the floor, each source, all) is one task; a frame depends only on its plan, so
    # the whole result — every frame's row, the summaries, the sensitivities — is the same JSON.
    sets = ["budget.launches=2", "budget.frames_per_segment=2", "campaign.segments=1"]
    bench = load_bench(overrides=["camera.width_px=128", "camera.height_px=128", "render.spp=1369", *sets])
    serial = error_budget(bench)
    with Tasks(2) as tasks:
        distributed = error_budget(bench, tasks=tasks)
    assert json.dumps(distributed.to_json(), sort_keys=True) == json.dumps(serial.to_json(), sort_keys=True)
    assert json.dumps(distributed.frames, sort_keys=True) == json.dumps(serial.frames, sort_keys=True)
    assert len(serial.frames) == serial.protocol.runs * 4


@pytest.mark.parametrize("command", [["budget"], ["campaign", "--launches", "2"]])
def test_campaign_and_budget_refuse_no_workers_in_one_line(command, tmp_path, capsys):
    from avubench.bench.cli import main

    out = tmp_path / "out"
    assert main([*command, "--out", str(out), "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert err == "avubench: error: --workers must be at least 1; got 0\n" and not out.exists()
