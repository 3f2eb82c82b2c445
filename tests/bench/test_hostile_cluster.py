"""No hang, no runaway (issue 23, group 7): a scheduler address that is not Dask, a scheduler with
no workers, and --workers beyond the machine are each one line, within the timeouts given."""

from __future__ import annotations

import contextlib
import http.server
import logging
import os
import socket
import threading
import time

import pytest

from avubench.bench.cli import main
from avubench.bench.studies.cluster import ClusterError, Tasks, check_workers, cluster_limits, dask_cluster


@pytest.fixture
def silent_server():
    """A local socket that accepts connections and never says a word."""
    srv = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept():
        srv.settimeout(0.1)
        while not stop.is_set():
            with contextlib.suppress(TimeoutError):
                held.append(srv.accept()[0])

    t = threading.Thread(target=accept, daemon=True)
    t.start()
    yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    stop.set()
    t.join()
    for c in held:
        c.close()
    srv.close()


@pytest.fixture
def http_server():
    """An HTTP server (as a dashboard's port is)."""
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    t = threading.Thread(target=srv.serve_forever, daemon=True)
    t.start()
    yield f"tcp://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


@pytest.mark.parametrize("server", ["silent_server", "http_server"])
def test_an_address_that_is_not_dask_is_one_line_within_the_timeout(server, request):
    address = request.getfixturevalue(server)
    t0 = time.monotonic()
    refused = pytest.raises(ClusterError, match="did not answer as a Dask scheduler within 1 s")
    with refused, dask_cluster(1, address, timeout_s=1.0):
        pass
    assert time.monotonic() - t0 < 5.0


def test_a_scheduler_with_no_workers_says_so_and_waits_at_most_the_worker_timeout(capsys):
    from dask.distributed import LocalCluster

    quiet = {"dashboard_address": None, "scheduler_kwargs": {"dashboard_address": ":0"}}
    with LocalCluster(n_workers=0, processes=True, silence_logs=logging.CRITICAL, **quiet) as c:
        t0 = time.monotonic()
        refused = pytest.raises(ClusterError, match=r"no worker joined .* within 1\.5 s \(--worker-timeout\)")
        with cluster_limits(worker_timeout_s=1.5), refused, Tasks(scheduler=c.scheduler_address):
            pass
        assert time.monotonic() - t0 < 10.0
    err = capsys.readouterr().err
    assert "has no workers; waiting up to 1.5 s" in err and len(err.strip().splitlines()) == 1


def test_workers_beyond_four_per_core_are_refused_unless_allowed(capsys, tmp_path):
    cores = os.cpu_count() or 1
    with pytest.raises(ValueError, match=f"--workers 1000 is more than {4 * cores}"):
        check_workers(1000)
    check_workers(1000, max_workers=1000)
    with pytest.raises(ValueError, match="--workers 1000"):
        Tasks(1000)
    capsys.readouterr()
    assert main(["campaign", "--launches", "1", "--out", str(tmp_path / "o"), "--workers", "1000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--max-workers" in err[0]
    assert main(["campaign", "--launches", "1", "--out", str(tmp_path / "o"), "--worker-timeout", "-1"]) == 2
    assert not (tmp_path / "o").exists()
