"""Tests of neuroevo.backends.dask_cluster on LocalClusters started in the test process.

The evaluations are real (``neuroevo.sim.evaluate`` through the backends' default
evaluator) and tiny: 8 individuals, 1 episode of 0.5 s of the hold task.
Every cluster is closed by its fixture, and the teardown checks that its
worker processes are gone.  The evaluator wrappers below run on the workers,
which import them from this module by reference.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time

import distributed  # a hard dependency (dask[distributed]): missing, the test must fail, not skip
import numpy as np
import pytest

from neuroevo.backends import EvalSpec, LocalBackend, built_objects, default_evaluator, make_backend  # noqa: E402
from neuroevo.backends.dask_cluster import DaskBackend  # noqa: E402
from neuroevo.errors import UserError  # noqa: E402
from test_backends import standin_evaluator, standin_spec  # noqa: E402

#: Folder (set by the cluster fixture, inherited by the worker processes) where
#: ``killing_evaluator`` leaves one marker per generation it has killed a worker in.
KILL_DIR_ENV = "NEUROEVO_TEST_KILL_DIR"

SPEC = EvalSpec(encoding="direct", encoding_params={},
                task={"name": "hold", "episodes": 1, "duration_s": 0.5, "settle_s": 0.1,
                      "theta0_jitter_deg": 20.0},
                plant={}, seed=5)


def killing_evaluator(spec, genes, generation, index_offset, threads):
    """The default evaluator, except that the first batch (> 1 individual) of each
    generation kills its own worker process before finishing (a worker lost
    mid-generation); the marker file records the killed pid."""
    folder = os.environ.get(KILL_DIR_ENV)
    if folder and genes.shape[0] > 1:
        try:
            fd = os.open(os.path.join(folder, f"kill-g{generation}"), os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            pass
        else:
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            os._exit(1)
    return default_evaluator(spec, genes, generation, index_offset, threads)


def slow_evaluator(spec, genes, generation, index_offset, threads):
    """The default evaluator after 0.3 s of sleep (so a batch can be killed while it runs)."""
    time.sleep(0.3)
    return default_evaluator(spec, genes, generation, index_offset, threads)


def _genes(n_pop: int, seed: int) -> np.ndarray:
    encoding, _, _ = built_objects(SPEC)
    return encoding.random_genomes(np.random.default_rng(seed), n_pop)


def _local(genes: np.ndarray, generation: int):
    return LocalBackend(SPEC, threads=1).evaluate(genes, generation)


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
def cluster2(tmp_path_factory):
    """A LocalCluster of 2 single-threaded worker processes, shared by this module."""
    old = os.environ.get(KILL_DIR_ENV)
    os.environ[KILL_DIR_ENV] = str(tmp_path_factory.mktemp("kills"))
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=logging.ERROR)
    client = distributed.Client(cluster, set_as_default=False)
    pids = list(_worker_pids(client).values())
    client.close()
    try:
        yield cluster
    finally:
        cluster.close()
        if old is None:
            os.environ.pop(KILL_DIR_ENV, None)
        else:
            os.environ[KILL_DIR_ENV] = old
        assert _wait_dead(pids), "worker processes left running"


def test_dask_equals_local_any_batch_split(cluster2, assert_same_metrics):
    g = _genes(8, seed=0)
    local = _local(g, 3)
    assert not local.diverged.all()
    for bs in (None, 1, 3, 8):
        with DaskBackend(SPEC, scheduler=cluster2.scheduler_address, batch_size=bs,
                         batches_per_worker=2) as be:
            if bs is None:
                assert be.batches(8) == [(0, 2), (2, 4), (4, 6), (6, 8)]  # 2 per worker
            got = be.evaluate(g, 3)
            assert type(got) is type(local)
            assert_same_metrics(got, local)
    # a second generation on a warm backend, and batches of unequal size
    with DaskBackend(SPEC, scheduler=cluster2.scheduler_address, batch_size=5) as be:
        assert_same_metrics(be.evaluate(g, 4), _local(g, 4))


def test_dask_owned_cluster_one_worker_and_close(assert_same_metrics):
    g = _genes(5, seed=1)
    local = _local(g, 0)
    be = make_backend({"name": "dask", "workers": 1, "threads_per_worker": 1, "batch_size": None}, SPEC)
    try:
        assert isinstance(be, DaskBackend) and len(be.worker_addresses()) == 1
        pids = list(_worker_pids(be.client).values())
        assert_same_metrics(be.evaluate(g, 0), local)
    finally:
        be.close()
    be.close()  # idempotent
    assert _wait_dead(pids)
    with pytest.raises(RuntimeError):
        be.evaluate(g, 0)


def test_worker_lost_mid_generation_same_result(cluster2, assert_same_metrics):
    """The first real batch kills its own worker process (os._exit) while the others run."""
    g = _genes(8, seed=2)
    marker = os.path.join(os.environ[KILL_DIR_ENV], "kill-g2")
    with DaskBackend(SPEC, scheduler=cluster2.scheduler_address, batch_size=2,
                     evaluator=killing_evaluator) as be:
        before = _worker_pids(be.client)
        got = be.evaluate(g, 2)
        assert os.path.exists(marker), "no worker was killed: the test tested nothing"
        with open(marker) as fh:
            assert int(fh.read()) in before.values()
        be.client.wait_for_workers(2, timeout=30)  # the nanny restarts it
    assert_same_metrics(got, _local(g, 2))


def test_worker_sigkilled_from_outside_mid_generation(cluster2, assert_same_metrics):
    """SIGKILL one worker process while it runs a batch (0.3 s each); same generation."""
    g = _genes(8, seed=3)
    ref = _local(g, 1)
    with DaskBackend(SPEC, scheduler=cluster2.scheduler_address, batch_size=1,
                     evaluator=slow_evaluator) as be:
        be.warm(g, 1)
        pids = _worker_pids(be.client)
        victim = sorted(pids)[0]
        done = {}

        def run():
            done["m"] = be.evaluate(g, 1)

        t = threading.Thread(target=run)
        t.start()
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not be.client.processing(workers=[victim]).get(victim):
            time.sleep(0.02)
        assert be.client.processing(workers=[victim]).get(victim), "victim never got a batch"
        time.sleep(0.1)
        os.kill(pids[victim], signal.SIGKILL)
        t.join(timeout=120)
        assert not t.is_alive()
        assert_same_metrics(done["m"], ref)
        be.client.wait_for_workers(2, timeout=30)
        assert set(_worker_pids(be.client).values()) != set(pids.values())


def test_unreachable_scheduler_is_a_user_error():
    with pytest.raises(UserError) as ei:
        DaskBackend(SPEC, scheduler="tcp://127.0.0.1:9", connect_timeout=1.0)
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
    spec = EvalSpec(encoding="no-such-encoding", task={"name": "hold"}, seed=0)
    with pytest.raises(UserError, match="no-such-encoding"):
        DaskBackend(spec, workers=1)


TINY_RUN = """\
name: tiny
seed: 5
population: 6
generations: {gens}
encoding: {{name: direct, params: {{n_cmd: 2, n_inter: 2}}}}
task: {{name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}}
algorithm: {{name: ga, elitism: 1}}
checkpoint: {{interval: 1, keep: 3}}
"""


def test_run_and_resume_on_dask_equal_local_run(cluster2, tmp_path):
    """3 generations locally == 2 generations on dask + resume to 3 on dask."""
    from neuroevo.runs import checkpoint as ck
    from neuroevo.config import parse_experiment
    from neuroevo.runs.run import inspect_run, resume_run, start_run

    local_dir, dask_dir = tmp_path / "local", tmp_path / "dask"
    start_run(parse_experiment(TINY_RUN.format(gens=3), "tiny.yaml"), local_dir, progress=False)
    dask_yaml = TINY_RUN.format(gens=2) + f"backend: {{name: dask, scheduler: '{cluster2.scheduler_address}'}}\n"
    start_run(parse_experiment(dask_yaml, "tiny-dask.yaml"), dask_dir, progress=False)
    assert inspect_run(dask_dir)["generation"] == 1
    resume_run(dask_dir, generations=3, progress=False)
    a, b = inspect_run(local_dir), inspect_run(dask_dir)
    for key in ("generation", "best_fitness", "best_genome_sha256", "evaluations"):
        assert a[key] == b[key], key
    assert a["generation"] == 2
    assert ck.load_latest(local_dir)[0]["state"]["logbook"] == ck.load_latest(dask_dir)[0]["state"]["logbook"]


def test_cli_unreachable_scheduler_exit_2(tmp_path):
    import subprocess
    import sys

    exp = tmp_path / "t.yaml"
    exp.write_text(TINY_RUN.format(gens=1))
    p = subprocess.run([sys.executable, "-c", "import sys; from neuroevo.cli import main; sys.exit(main())",
                        "run", str(exp), "--out", str(tmp_path / "run"), "--no-progress",
                        "--backend", "dask", "--scheduler", "tcp://127.0.0.1:9"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "tcp://127.0.0.1:9" in lines[0] and "Traceback" not in p.stderr


def test_worker_with_other_code_is_refused(cluster2, monkeypatch):
    """Pretend the client's sources differ from the workers': the warm-up refuses them."""
    import neuroevo.backends.dask_cluster as db

    monkeypatch.setattr(db, "_code_version", lambda: "0" * 64)
    with DaskBackend(SPEC, scheduler=cluster2.scheduler_address) as be:
        with pytest.raises(UserError, match="other neuroevo sources") as ei:
            be.evaluate(_genes(2, seed=0), 0)
    assert "\n" not in str(ei.value)


def test_bad_population_is_one_user_error(cluster2):
    g = _genes(4, seed=0)
    g[2, 5] = np.nan
    with DaskBackend(SPEC, scheduler=cluster2.scheduler_address) as be:
        with pytest.raises(UserError, match=r"rows \[2\]"):
            be.evaluate(g, 0)
        with pytest.raises(UserError, match="expected"):
            be.evaluate(g[:, :10], 0)


def test_scheduler_without_workers_is_a_user_error():
    cluster = distributed.LocalCluster(n_workers=0, processes=True, dashboard_address=":0",
                                       silence_logs=logging.ERROR)
    try:
        with DaskBackend(SPEC, scheduler=cluster.scheduler_address, worker_timeout=1.0) as be:
            with pytest.raises(UserError, match="no Dask worker joined") as ei:
                be.evaluate(_genes(2, seed=0), 0)
        assert cluster.scheduler_address in str(ei.value)
    finally:
        cluster.close()
