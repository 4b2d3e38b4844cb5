"""A Dask worker lost while the backend's LocalCluster starts (issue 13 item 9): the start is
retried once; a second failure is one line (exit status 2 on the command line)."""
from __future__ import annotations

import os
import signal
import threading
import time

import distributed  # a hard dependency (dask[distributed]): missing, the test must fail, not skip
import numpy as np
import pytest

from neuroevo.errors import UserError  # noqa: E402
from neuroevo.backends.dask_cluster import DaskBackend  # noqa: E402
from test_backends import standin_evaluator, standin_spec  # noqa: E402

NANNY_FAILED = "Nanny failed to start."


class _FlakyCluster:
    """``distributed.LocalCluster`` whose first ``fails`` constructions raise as a
    LocalCluster does when a worker process dies during start-up."""

    def __init__(self, fails: int):
        self.fails, self.calls = fails, 0
        self.real = distributed.LocalCluster

    def __call__(self, *a, **k):
        self.calls += 1
        if self.calls <= self.fails:
            try:
                raise OSError("worker process exited with status -9")
            except OSError as cause:
                raise RuntimeError(NANNY_FAILED) from cause
        return self.real(*a, **k)


def test_one_lost_start_is_retried(monkeypatch, assert_same_metrics):
    flaky = _FlakyCluster(fails=1)
    monkeypatch.setattr(distributed, "LocalCluster", flaky)
    spec = standin_spec()
    genes = np.random.default_rng(0).uniform(-1.0, 1.0, (5, 6))
    with DaskBackend(spec, workers=1, evaluator=standin_evaluator) as be:
        assert flaky.calls == 2 and len(be.worker_addresses()) == 1
        got = be.evaluate(genes, 3)
    assert_same_metrics(got, standin_evaluator(spec, genes, 3, 0, 1))


def test_two_lost_starts_are_one_line(monkeypatch):
    flaky = _FlakyCluster(fails=2)
    monkeypatch.setattr(distributed, "LocalCluster", flaky)
    with pytest.raises(UserError) as ei:
        DaskBackend(standin_spec(), workers=2, evaluator=standin_evaluator)
    msg = str(ei.value)
    assert flaky.calls == 2
    assert "\n" not in msg and "cannot start a Dask LocalCluster of 2 workers" in msg
    assert NANNY_FAILED in msg and "tried 2 times" in msg and "exited with status -9" in msg


def test_cli_two_lost_starts_exit_2(monkeypatch, tmp_path, capsys):
    from neuroevo.cli import main
    monkeypatch.setattr(distributed, "LocalCluster", _FlakyCluster(fails=2))
    exp = tmp_path / "t.yaml"
    exp.write_text("name: t\npopulation: 4\ngenerations: 1\n"
                   "encoding: {name: direct, params: {n_cmd: 2, n_inter: 2}}\n"
                   "task: {name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}\n")
    code = main(["run", str(exp), "--out", str(tmp_path / "r"), "--backend", "dask",
                 "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "cannot start a Dask LocalCluster" in err[0]
    assert "Traceback" not in "".join(err)


def _spawned_children(parent: int) -> list[int]:
    """Children of ``parent`` started by multiprocessing's spawn (Dask worker processes)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{d}/cmdline", "rb") as fh:
                cmd = fh.read()
        except (OSError, ValueError, IndexError):
            continue
        if ppid == parent and b"spawn_main" in cmd:
            out.append(int(d))
    return out


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc to find the worker processes")
def test_a_worker_killed_during_start_up(assert_same_metrics):
    """The real thing: SIGKILL the first worker process the LocalCluster spawns, while it
    starts.  The backend comes up anyway (retried, or the nanny restarted it) and
    evaluates; it never raises a traceback of its own."""
    stop, killed = threading.Event(), []

    def killer():
        deadline = time.monotonic() + 60
        while not stop.is_set() and time.monotonic() < deadline:
            kids = _spawned_children(os.getpid())
            if kids:
                os.kill(kids[0], signal.SIGKILL)
                killed.append(kids[0])
                return
            time.sleep(0.002)

    t = threading.Thread(target=killer, daemon=True)
    t.start()
    spec = standin_spec()
    genes = np.random.default_rng(1).uniform(-1.0, 1.0, (4, 6))
    try:
        with DaskBackend(spec, workers=1, evaluator=standin_evaluator) as be:
            got = be.evaluate(genes, 0)
    finally:
        stop.set()
        t.join(5)
    assert killed, "no worker process was seen starting: the test tested nothing"
    assert_same_metrics(got, standin_evaluator(spec, genes, 0, 0, 1))
