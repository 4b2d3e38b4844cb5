"""Tests of neuroevo.dask_backend on LocalClusters started in the test process.

Every cluster is closed by its fixture, and the teardown checks that its
worker processes are gone.  Populations are tiny; the evaluator is
``test_backends.standin_evaluator`` (noise keyed by global index).
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from neuroevo.backends import LocalBackend, make_backend  # noqa: E402
from neuroevo.dask_backend import DaskBackend  # noqa: E402
from neuroevo.errors import UserError  # noqa: E402
from test_backends import (  # noqa: E402
    assert_metrics_equal,
    random_genes,
    standin_evaluator,
    standin_spec,
)


def _wait_dead(pids, timeout=20.0):
    """True once none of ``pids`` is alive (zombies of the test process count as dead)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        alive = []
        for p in pids:
            try:
                os.waitpid(p, os.WNOHANG)
            except ChildProcessError:
                pass
            try:
                os.kill(p, 0)
                with open(f"/proc/{p}/stat") as fh:
                    if fh.read().split(")")[-1].split()[0] != "Z":
                        alive.append(p)
            except (ProcessLookupError, FileNotFoundError):
                pass
        if not alive:
            return True
        time.sleep(0.2)
    return False


def _worker_pids(client) -> dict[str, int]:
    return client.run(os.getpid)


@pytest.fixture(scope="module")
def cluster2():
    """A LocalCluster of 2 single-threaded worker processes, shared by this module."""
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=logging.ERROR)
    client = distributed.Client(cluster, set_as_default=False)
    pids = list(_worker_pids(client).values())
    client.close()
    try:
        yield cluster
    finally:
        cluster.close()
        assert _wait_dead(pids), "worker processes left running"


def test_dask_equals_local_any_batch_split(cluster2):
    spec = standin_spec(episodes=2)
    g = random_genes(8)
    local = LocalBackend(spec, threads=1, evaluator=standin_evaluator).evaluate(g, 3)
    for bs in (None, 1, 3, 8):
        with DaskBackend(spec, scheduler=cluster2.scheduler_address, batch_size=bs,
                         evaluator=standin_evaluator) as be:
            if bs is None:
                assert be.batches(8) == [(0, 2), (2, 4), (4, 6), (6, 8)]  # 2 per worker
            got = be.evaluate(g, 3)
            assert type(got) is type(local)
            assert_metrics_equal(got, local)
            # a second generation on the same (warm) backend
            assert_metrics_equal(be.evaluate(g, 4), LocalBackend(spec, evaluator=standin_evaluator).evaluate(g, 4))


def test_dask_owned_cluster_one_worker_and_close():
    spec = standin_spec()
    g = random_genes(5)
    local = LocalBackend(spec, evaluator=standin_evaluator).evaluate(g, 0)
    be = make_backend({"name": "dask", "workers": 1, "threads_per_worker": 1, "batch_size": None},
                      spec, evaluator=standin_evaluator)
    try:
        assert isinstance(be, DaskBackend) and len(be.worker_addresses()) == 1
        pids = list(_worker_pids(be.client).values())
        assert_metrics_equal(be.evaluate(g, 0), local)
    finally:
        be.close()
    be.close()  # idempotent
    assert _wait_dead(pids)
    with pytest.raises(RuntimeError):
        be.evaluate(g, 0)


def test_worker_lost_mid_generation_same_result(cluster2, tmp_path):
    """The first real batch kills its own worker process (os._exit) while the others run."""
    marker = tmp_path / "killed"
    spec = standin_spec(episodes=2, kill_marker=str(marker))
    g = random_genes(8, seed=1)
    with DaskBackend(spec, scheduler=cluster2.scheduler_address, batch_size=2,
                     evaluator=standin_evaluator) as be:
        before = _worker_pids(be.client)
        got = be.evaluate(g, 2)
        assert marker.exists(), "no worker was killed: the test tested nothing"
        killed_pid = int(marker.read_text())
        assert killed_pid in before.values()
        be.client.wait_for_workers(2, timeout=30)  # the nanny restarts it
    # the reference: the same population locally (marker exists now, so no kill)
    ref = LocalBackend(spec, evaluator=standin_evaluator).evaluate(g, 2)
    assert_metrics_equal(got, ref)


def test_worker_sigkilled_from_outside_mid_generation(cluster2):
    """SIGKILL one worker process while its batches are running (0.3 s each)."""
    spec = standin_spec(episodes=2, sleep_s=0.3)
    g = random_genes(8, seed=2)
    ref = LocalBackend(spec, evaluator=standin_evaluator).evaluate(g, 1)
    with DaskBackend(spec, scheduler=cluster2.scheduler_address, batch_size=1,
                     evaluator=standin_evaluator) as be:
        be.warm(g, 1)
        pids = _worker_pids(be.client)
        victim = sorted(pids)[0]
        done = {}

        def run():
            done["m"] = be.evaluate(g, 1)

        t = threading.Thread(target=run)
        t.start()
        # wait until the victim is busy with a batch, then kill it
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not be.client.processing(workers=[victim]).get(victim):
            time.sleep(0.02)
        assert be.client.processing(workers=[victim]).get(victim), "victim never got a batch"
        time.sleep(0.1)
        os.kill(pids[victim], signal.SIGKILL)
        t.join(timeout=60)
        assert not t.is_alive()
        assert_metrics_equal(done["m"], ref)
        be.client.wait_for_workers(2, timeout=30)
        assert set(_worker_pids(be.client).values()) != set(pids.values())


def test_unreachable_scheduler_is_a_user_error():
    with pytest.raises(UserError) as ei:
        DaskBackend(standin_spec(), scheduler="tcp://127.0.0.1:9", connect_timeout=1.0,
                    evaluator=standin_evaluator)
    msg = str(ei.value)
    assert "tcp://127.0.0.1:9" in msg and "\n" not in msg and "backend.scheduler" in msg


@pytest.mark.parametrize("kw, key", [
    ({"workers": 0}, "backend.workers"),
    ({"workers": 1, "batch_size": 0}, "backend.batch_size"),
    ({"workers": 1, "threads_per_worker": 0}, "backend.threads_per_worker"),
    ({"workers": 1, "scheduler": "tcp://127.0.0.1:9"}, "either scheduler"),
    ({"scheduler": ""}, "backend.scheduler"),
])
def test_bad_backend_arguments(kw, key):
    with pytest.raises(UserError, match=key):
        DaskBackend(standin_spec(), evaluator=standin_evaluator, **kw)


def test_bad_spec_refused_before_any_worker_starts():
    from neuroevo.backends import EvalSpec

    spec = EvalSpec(encoding="no-such-encoding", task={"name": "hold"}, seed=0)
    with pytest.raises(UserError, match="no-such-encoding"):
        DaskBackend(spec, workers=1)
