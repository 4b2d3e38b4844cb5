"""SIGKILL a `neuroevo run` at chosen and random moments, resume, compare bit for bit (issue 13).

The moments: inside a checkpoint's atomic write (temp file written, not renamed), between
a checkpoint's npz and its JSON, inside pruning (an old JSON removed, its npz not yet),
inside a run-log write (record written, not fsynced), and at random times from outside.
The killed process kills itself (SIGKILL, no cleanup of any kind) at the chosen call of
the write layer, or this test kills it after a random delay.  After each kill the run is
resumed and must equal a straight run: checkpoints, logbook, run log, best genome; and
no temp or orphan file may remain.
"""
from __future__ import annotations

import os
import pathlib
import random
import signal
import subprocess
import sys
import time

import pytest

from neuroevo.runs import checkpoint as ck
from neuroevo.runs import runlog
from neuroevo.runs.run import resume_run, start_run
from test_resume import ALGS, TINY, _same, tiny

N_GEN, INTERVAL, KEEP = 24, 2, 2

#: Runs in the killed process: arms one self-SIGKILL at call number N of a write layer.
DRIVER = r"""
import os, pathlib, signal, sys
from neuroevo.runs import checkpoint as ck
from neuroevo.runs import mcap_json
mode, n = sys.argv[1], int(sys.argv[2])
calls = [0]
def hit():
    calls[0] += 1
    if calls[0] == n:
        os.kill(os.getpid(), signal.SIGKILL)
if mode == "in_write":            # temp file written and fsynced, not yet renamed
    real_write = ck._write_all
    def _write_all(fd, data):
        real_write(fd, data)
        hit()
    ck._write_all = _write_all
elif mode == "npz_then_json":     # a checkpoint's npz in place, its JSON not yet written
    real_atomic = ck.atomic_write_bytes
    def atomic(path, data):
        real_atomic(path, data)
        if pathlib.Path(path).suffix == ".npz":
            hit()
    ck.atomic_write_bytes = atomic
elif mode == "in_prune":          # an old checkpoint's JSON removed, its npz still there
    real_unlink = pathlib.Path.unlink
    def unlink(self, missing_ok=False):
        real_unlink(self, missing_ok=missing_ok)
        if self.parent.name == "checkpoints" and self.suffix == ".json":
            hit()
    pathlib.Path.unlink = unlink
elif mode == "in_log":            # a generation's record handed to the OS, not yet fsynced
    real_flush = mcap_json.JsonMcapWriter.flush
    def flush(self, fsync=True):
        self._writer.flush()
        hit()
        real_flush(self, fsync)
    mcap_json.JsonMcapWriter.flush = flush
from neuroevo.cli import main
sys.exit(main(sys.argv[3:]))
"""


def _leftovers(run_dir: pathlib.Path) -> list[str]:
    bad = [p for p in run_dir.rglob("*") if ".tmp" in p.name]
    cks = run_dir / "checkpoints"
    bad += [p for p in cks.glob("gen_*.npz") if not p.with_suffix(".json").exists()]
    return sorted(str(p.relative_to(run_dir)) for p in bad)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    d = tmp_path_factory.mktemp("straight") / "a"
    start_run(tiny(N_GEN, interval=INTERVAL, extra=""), d, progress=False)
    return d


def _experiment(tmp_path):
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY.format(gens=N_GEN, alg=ALGS["ga"], interval=INTERVAL, dur=0.5, pop=6)
                   .replace("keep: 3", f"keep: {KEEP}"))
    return exp


def _kill_and_resume(tmp_path, straight, mode, n, delay=None):
    exp = _experiment(tmp_path)
    run_dir = tmp_path / f"{mode}-{n}"
    argv = ["run", str(exp), "--out", str(run_dir), "--no-progress"]
    if mode == "timer":
        p = subprocess.Popen([sys.executable, "-m", "neuroevo.cli"] + argv,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        first = run_dir / "checkpoints" / "gen_000001.json"
        deadline = time.time() + 300
        while not first.exists() and p.poll() is None and time.time() < deadline:
            time.sleep(0.002)
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.wait()
    else:
        p = subprocess.run([sys.executable, "-c", DRIVER, mode, str(n)] + argv,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, timeout=300)
    assert p.returncode == -signal.SIGKILL, f"{mode} {n}: not killed (exit {p.returncode})"
    done = ck.list_checkpoints(run_dir)
    assert not done or done[-1][0] < N_GEN - 1, "killed after the end: the test tested nothing"
    # force: the killed process imported the sources earlier than this one, and other
    # sessions edit this tree while the tests run; the code-version check has its own tests
    resume_run(run_dir, generations=N_GEN, progress=False, warn=lambda m: None, force=True)
    _same(straight, run_dir)
    assert _leftovers(run_dir) == []
    assert [g["generation"] for g in runlog.read_generations(run_dir)] == list(range(N_GEN))
    assert (run_dir / "best_genome.json").read_bytes() == (straight / "best_genome.json").read_bytes()


def _moments(k: int, seed: int) -> list[tuple]:
    """``k`` kill moments: every injected kind at least once, the rest at random."""
    rng = random.Random(seed)
    fixed = [("in_write", rng.randint(3, 20)), ("npz_then_json", rng.randint(2, 8)),
             ("in_prune", rng.randint(1, 6)), ("in_log", rng.randint(3, 20))]
    out = fixed[:k]
    while len(out) < k:
        kind = rng.choice(["timer", "timer", "in_write", "npz_then_json", "in_prune", "in_log"])
        if kind == "timer":
            out.append(("timer", len(out), rng.uniform(0.0, 0.15)))
        else:
            hi = {"in_write": 20, "npz_then_json": 8, "in_prune": 6, "in_log": 20}[kind]
            out.append((kind, rng.randint(1, hi)))
    return out


@pytest.mark.parametrize("moment", _moments(2, seed=1), ids=lambda m: f"{m[0]}-{m[1]}")
def test_sigkill_then_resume_fast(tmp_path, straight, moment):
    _kill_and_resume(tmp_path, straight, *moment)


@pytest.mark.slow
@pytest.mark.parametrize("moment", _moments(10, seed=2026), ids=lambda m: f"{m[0]}-{m[1]}")
def test_sigkill_then_resume_ten_moments(tmp_path, straight, moment):
    _kill_and_resume(tmp_path, straight, *moment)
