"""Reliability of run folders (issue 13): one writer per folder, truncated and corrupt logs,
full disks and read-only folders, leftovers, SIGINT/SIGTERM, small CLI defects.

Tiny real runs (population 6, one 0.5 s episode, ~10 ms a generation on a warm cache).
"""
from __future__ import annotations

import errno
import json
import multiprocessing as mp
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from neuroevo.errors import UserError
from neuroevo.cli import main
from neuroevo.runs import checkpoint as ck
from neuroevo.runs import runlog
from neuroevo.runs.lock import LOCK_NAME, RunLocked, run_lock
from neuroevo.runs.run import RunInterrupted, resume_run, start_run
from neuroevo.runs.signals import _Signals
from test_resume import ALGS, TINY, _log_stats, _same, tiny

CLI = [sys.executable, "-m", "neuroevo.cli"]


def _no_temp_files(run_dir: pathlib.Path) -> list[str]:
    """Temp files anywhere in the folder (every writer's temp names end in .tmp or .tmpPID)."""
    return sorted(str(p.relative_to(run_dir)) for p in run_dir.rglob("*")
                  if ".tmp" in p.name)


def _tiny_file(tmp_path, gens, interval=1, dur=0.5, name="tiny.yaml"):
    exp = tmp_path / name
    exp.write_text(TINY.format(gens=gens, alg=ALGS["ga"], interval=interval, dur=dur, pop=6))
    return exp


# ---------------------------------------------------------------------------------------
# 1. one writer per run folder
# ---------------------------------------------------------------------------------------
def test_second_writer_is_refused_with_the_holders_pid(tmp_path):
    """The CLI, while this process holds the lock: exit 2, one line, `DIR is in use by pid N`."""
    exp = _tiny_file(tmp_path, 2)
    run_dir, done = tmp_path / "r", tmp_path / "done"
    start_run(tiny(1), done, progress=False)
    with run_lock(run_dir), run_lock(done):
        for cmd in (["run", str(exp), "--out", str(run_dir)],
                    ["resume", str(done), "--generations", "2"]):
            r = subprocess.run(CLI + cmd, capture_output=True, text=True)
            assert r.returncode == 2, r.stderr
            lines = r.stderr.strip().splitlines()
            where = run_dir if cmd[0] == "run" else done
            assert lines == [lines[0]] and f"{where} is in use by pid {os.getpid()}" in lines[0]
        # in-process too (a study would call start_run in a loop)
        with pytest.raises(RunLocked, match=f"in use by pid {os.getpid()}"):
            start_run(tiny(1), run_dir, progress=False)
    # released: the folder is free again, and readers never needed the lock
    start_run(tiny(1), run_dir, progress=False)
    with run_lock(run_dir):
        assert main(["inspect", str(run_dir), "--json"]) == 0


def test_lock_is_released_when_the_holder_is_killed(tmp_path):
    """SIGKILL leaves no stale lock: the kernel drops a flock with its process."""
    run_dir = tmp_path / "r"
    code = ("import sys, time; from neuroevo.runs.lock import run_lock\n"
            "with run_lock(sys.argv[1]):\n    print('locked', flush=True); time.sleep(60)\n")
    p = subprocess.Popen([sys.executable, "-c", code, str(run_dir)], stdout=subprocess.PIPE,
                         text=True)
    try:
        assert p.stdout.readline().strip() == "locked"
        with pytest.raises(RunLocked, match=f"pid {p.pid}"):
            with run_lock(run_dir):
                pass
    finally:
        p.kill()
        p.wait()
    with run_lock(run_dir):
        assert (run_dir / LOCK_NAME).read_text().strip() == str(os.getpid())


def _contender(barrier, root: str, trials: int, queue) -> None:
    """One of two processes: in each trial, wait at the barrier, then start the same run."""
    from neuroevo.runs.run import start_run as _start
    cfg = tiny(2)
    for t in range(trials):
        barrier.wait()
        try:
            _start(cfg, pathlib.Path(root) / f"t{t}", progress=False)
            queue.put((t, os.getpid(), "ran"))
        except UserError as exc:
            queue.put((t, os.getpid(), str(exc)))
        except BaseException as exc:  # noqa: BLE001 - reported, the test fails on it
            queue.put((t, os.getpid(), f"CRASH {type(exc).__name__}: {exc}"))


def _folder_digest(run_dir: pathlib.Path) -> dict:
    """What must equal between two runs of one config: file names, configs, npz bytes,
    checkpoint JSON but wall-clock timings, run-log statistics but eval time, best genome."""
    out = {"files": sorted(str(p.relative_to(run_dir)) for p in run_dir.rglob("*"))}
    for name in ("config.resolved.yaml", "config.resolved.json", "best_genome.json"):
        out[name] = (run_dir / name).read_bytes()
    for p in sorted((run_dir / "checkpoints").iterdir()):
        if p.suffix == ".npz":
            out[p.name] = p.read_bytes()
        else:
            d = json.loads(p.read_text())
            d["state"].pop("timings")
            # the sources' hashes: other sessions edit this tree while the tests run
            d.pop("code_version")
            out[p.name] = d
    out["log"] = _log_stats(run_dir)
    return out


def test_two_writers_released_together_exactly_one_runs(tmp_path, trials=20):
    """Two processes released from a barrier into the same --out, 20 times: exactly one
    runs each time, the other is refused (in use, or already a run), and the folder
    equals a clean run of the config.  (~13 s, most of it starting the two processes.)"""
    clean = tmp_path / "clean"
    start_run(tiny(2), clean, progress=False)
    want = _folder_digest(clean)
    ctx = mp.get_context("spawn")
    barrier = ctx.Barrier(2)
    queue = ctx.Queue()
    procs = [ctx.Process(target=_contender, args=(barrier, str(tmp_path), trials, queue))
             for _ in range(2)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=300) for _ in range(2 * trials)]
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    for t in range(trials):
        got = [r for r in results if r[0] == t]
        ran = [r for r in got if r[2] == "ran"]
        refused = [r for r in got if r[2] != "ran"]
        assert len(ran) == 1 and len(refused) == 1, got
        msg = refused[0][2]
        assert (f"is in use by pid {ran[0][1]}" in msg or "already holds a run" in msg), msg
        assert _folder_digest(tmp_path / f"t{t}") == want, t


# ---------------------------------------------------------------------------------------
# 2. replay replays the checkpoint's best, never silently another genome
# ---------------------------------------------------------------------------------------
def _truncate_log_to(run_dir: pathlib.Path, last_gen: int) -> None:
    """Cut runlog.mcap (as a crash would) so that it holds generations 0..last_gen."""
    from neuroevo.runs.mcap_json import read_json_mcap
    p = runlog.runlog_path(run_dir)
    data = p.read_bytes()

    def last(n):
        gens = runlog._generations_from(read_json_mcap(data[:n]))
        return gens[-1]["generation"] if gens else -1

    lo, hi = 8, len(data)            # largest cut whose last generation is <= last_gen
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if last(mid) <= last_gen:
            lo = mid
        else:
            hi = mid - 1
    assert last(lo) == last_gen
    p.write_bytes(data[:lo])


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    """A tiny real run whose best genome was found after generation 0."""
    from neuroevo.config import validate_dict
    run_dir = tmp_path_factory.mktemp("rp") / "run"
    cfg = validate_dict({"name": "tiny", "seed": 3, "population": 6, "generations": 6,
                         "encoding": {"name": "direct", "params": {"n_inter": 4}},
                         "task": {"name": "hold", "episodes": 1, "duration_s": 0.3,
                                  "settle_s": 0.1, "resample_each_generation": True}})
    start_run(cfg, run_dir, progress=False)
    meta, _a, _p = ck.load_latest(run_dir)
    recs = runlog.read_generations(run_dir)
    assert recs[0]["best"]["genes_sha256"] != meta["best_sha256"], "pick another seed"
    return run_dir


def test_replay_default_is_the_checkpoints_best(real_run, tmp_path):
    from neuroevo.runs.replay import replay_run
    meta, _a, _p = ck.load_latest(real_run)
    res = replay_run(real_run, out=tmp_path / "r.mcap")
    assert res.genes_sha256 == meta["best_sha256"] and res.matches is True and res.note is None
    assert res.fitness == meta["best_fitness"]


def test_replay_after_truncated_log_says_it_cannot_check(real_run, tmp_path, capsys):
    """The log cut to generation 0: replay takes the checkpoint's best anyway (not generation
    0's), says in one line that it cannot check it against the log, never `equal`."""
    from neuroevo.runs.replay import replay_run
    run_dir = tmp_path / "cut"
    shutil.copytree(real_run, run_dir)
    _truncate_log_to(run_dir, 0)
    meta, _a, _p = ck.load_latest(run_dir)
    res = replay_run(run_dir, out=tmp_path / "r.mcap")
    assert res.genes_sha256 == meta["best_sha256"]          # not generation 0's best
    assert res.note and "\n" not in res.note and "no record of the run's best" in res.note
    if res.matches is None:                                 # could not be checked at all
        assert "cannot check" in res.note and "equal bit for bit" not in res.summary()
    else:                                                   # equal to the checkpoint, not the log
        assert res.matches is True and res.fitness == meta["best_fitness"]
        assert "equal bit for bit to the checkpoint's score" in res.summary()
    # the command line: exit 0, one warning line, no claim of equality with the log
    code = main(["replay", str(run_dir), "--out", str(tmp_path / "r2.mcap")])
    o = capsys.readouterr()
    warnings = [ln for ln in o.err.splitlines() if ln.startswith("warning:")]
    assert code == 0 and len(warnings) == 1 and meta["best_sha256"][:16] in o.out
    assert "(logged" not in o.out


def test_replay_of_a_rebuilt_generation_is_refused(real_run, tmp_path, capsys):
    run_dir = tmp_path / "cut"
    shutil.copytree(real_run, run_dir)
    _truncate_log_to(run_dir, 1)
    resume_run(run_dir, progress=False)          # rebuilds 2..5 from the checkpoint
    capsys.readouterr()
    assert main(["replay", str(run_dir), "--generation", "3", "--out",
                 str(tmp_path / "x.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rebuilt from a checkpoint" in err[0]
    assert main(["replay", str(run_dir), "--generation", "1", "--out",
                 str(tmp_path / "y.mcap")]) == 0


# ---------------------------------------------------------------------------------------
# 3. resume after a truncated, 0-byte or corrupt run log
# ---------------------------------------------------------------------------------------
def _stats_by_gen(run_dir, drop_time=False):
    out = {}
    for g in runlog.read_generations(run_dir):
        s = dict(g["stats"])
        if drop_time:
            s.pop("eval_time_s")
        out[g["generation"]] = s
    return out


def test_resume_after_truncated_log_rewrites_the_missing_generations(tmp_path, capsys):
    start_run(tiny(10), tmp_path / "a", progress=False)
    run_dir = tmp_path / "b"
    start_run(tiny(8), run_dir, progress=False)
    before = _stats_by_gen(run_dir)                      # 0..7 with their eval times
    _truncate_log_to(run_dir, 3)
    capsys.readouterr()
    resume_run(run_dir, generations=10, progress=False)
    err = capsys.readouterr().err
    assert "generations 4-7 missing from the run log" in err and "written again" in err
    log = runlog.read_runlog(run_dir)
    assert [g["generation"] for g in log.generations] == list(range(10)) and log.finished
    after = _stats_by_gen(run_dir)
    for g in range(8):
        assert after[g] == before[g], g                   # exact, eval time included
    assert _stats_by_gen(run_dir, True) == _stats_by_gen(tmp_path / "a", True)
    for g in range(4, 8):
        assert log.generations[g]["best"]["rebuilt"] is True
    inspect_a, inspect_b = (main(["inspect", str(d), "--json"]) for d in (tmp_path / "a", run_dir))
    assert inspect_a == inspect_b == 0


@pytest.mark.parametrize("damage", ["empty", "garbage", "bad_chunk"])
def test_resume_rebuilds_an_unreadable_log(tmp_path, capsys, damage):
    start_run(tiny(6), tmp_path / "a", progress=False)
    run_dir = tmp_path / "b"
    start_run(tiny(4), run_dir, progress=False)
    p = runlog.runlog_path(run_dir)
    if damage == "empty":
        p.write_bytes(b"")
    elif damage == "garbage":
        p.write_bytes(b"not an mcap file at all\n" * 10)
    else:   # flip bytes in the middle: a chunk fails its CRC, the rest is unreadable
        data = bytearray(p.read_bytes())
        mid = len(data) // 3
        data[mid:mid + 16] = bytes(16)
        p.write_bytes(bytes(data))
    capsys.readouterr()
    resume_run(run_dir, generations=6, progress=False)
    err = capsys.readouterr().err
    assert "runlog.mcap" in err and ("rebuilding it" in err or "written again" in err)
    assert [g["generation"] for g in runlog.read_generations(run_dir)] == list(range(6))
    assert _stats_by_gen(run_dir, True) == _stats_by_gen(tmp_path / "a", True)
    _same_checkpoints(tmp_path / "a", run_dir)


def _same_checkpoints(a, b):
    ma, _, _ = ck.load_latest(a)
    mb, _, _ = ck.load_latest(b)
    assert ma["state"]["logbook"] == mb["state"]["logbook"]
    assert ma["best_sha256"] == mb["best_sha256"]


def test_resume_without_checkpoint_and_with_a_corrupt_log(tmp_path, capsys):
    start_run(tiny(3), tmp_path / "a", progress=False)
    start_run(tiny(3), tmp_path / "b", progress=False)
    shutil.rmtree(tmp_path / "b" / "checkpoints")
    runlog.runlog_path(tmp_path / "b").write_bytes(b"")
    resume_run(tmp_path / "b", progress=False)
    _same(tmp_path / "a", tmp_path / "b")


# ---------------------------------------------------------------------------------------
# 4. disk full, read-only folder
# ---------------------------------------------------------------------------------------
class _FailAfter:
    """Stand-in for a write layer: the call number ``n`` (counting from 1) raises ``err``."""

    def __init__(self, real, n, err=errno.ENOSPC):
        self.real, self.n, self.err, self.calls = real, n, err, 0

    def __get__(self, obj, objtype=None):           # also stands in for a method
        return self if obj is None else (lambda *a, **k: self(obj, *a, **k))

    def __call__(self, *a, **k):
        self.calls += 1
        if self.calls >= self.n:
            raise OSError(self.err, os.strerror(self.err))
        return self.real(*a, **k)


def _one_error_line(capsys) -> str:
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln]
    assert len(err) == 1, err
    return err[0]


def test_enospc_in_a_checkpoint_write(tmp_path, capsys, monkeypatch):
    exp = _tiny_file(tmp_path, 8)
    run_dir = tmp_path / "r"
    # calls 1-2: the configs; then npz + json per generation: call 9 is generation 3's npz
    monkeypatch.setattr(ck, "_write_all", _FailAfter(ck._write_all, 9))
    assert main(["run", str(exp), "--out", str(run_dir), "--no-progress"]) == 2
    line = _one_error_line(capsys)
    assert "gen_000003.npz" in line and "No space left on device" in line
    monkeypatch.undo()
    assert _no_temp_files(run_dir) == []
    assert [g for g, _ in ck.list_checkpoints(run_dir)] == [0, 1, 2]
    assert ck.load_latest(run_dir)[0]["generation"] == 2          # intact
    assert runlog.read_runlog(run_dir).finished
    assert main(["resume", str(run_dir), "--no-progress"]) == 0
    start_run(tiny(8), tmp_path / "straight", progress=False)
    _same(tmp_path / "straight", run_dir)


def test_enospc_in_the_run_log(tmp_path, capsys, monkeypatch):
    from neuroevo.runs import mcap_json
    exp = _tiny_file(tmp_path, 8)
    run_dir = tmp_path / "r"
    # flush 1: the log's header; flush k + 2: generation k's record
    monkeypatch.setattr(mcap_json.JsonMcapWriter, "flush",
                        _FailAfter(mcap_json.JsonMcapWriter.flush, 5))
    assert main(["run", str(exp), "--out", str(run_dir), "--no-progress"]) == 2
    line = _one_error_line(capsys)
    assert f"{run_dir / 'runlog.mcap'}: cannot write (No space left on device)" in line
    monkeypatch.undo()
    assert _no_temp_files(run_dir) == []
    assert ck.load_latest(run_dir)[0]["generation"] == 2
    assert main(["resume", str(run_dir), "--no-progress"]) == 0
    start_run(tiny(8), tmp_path / "straight", progress=False)
    _same(tmp_path / "straight", run_dir)


def test_enospc_when_the_log_is_created_leaves_no_temp(tmp_path, capsys, monkeypatch):
    from neuroevo.runs import mcap_json
    exp = _tiny_file(tmp_path, 3)
    run_dir = tmp_path / "r"
    monkeypatch.setattr(mcap_json.JsonMcapWriter, "flush",
                        _FailAfter(mcap_json.JsonMcapWriter.flush, 1))
    assert main(["run", str(exp), "--out", str(run_dir), "--no-progress"]) == 2
    assert "runlog.mcap: cannot write (No space left on device)" in _one_error_line(capsys)
    assert _no_temp_files(run_dir) == []


def _can_mount_tmpfs() -> str | None:
    if os.geteuid() != 0:
        return "mounting a tmpfs needs root"
    if not shutil.which("mount"):
        return "no mount command"
    return None


@pytest.fixture
def small_tmpfs(tmp_path):
    why = _can_mount_tmpfs()
    if why:
        pytest.skip(why)
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=160k", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_a_real_full_disk(small_tmpfs, tmp_path):
    """A 160 KB tmpfs fills up during the run: one line naming a file in the run folder and
    the cause, exit 2, the newest checkpoint valid, no temp file left."""
    exp = _tiny_file(tmp_path, 200, interval=1)
    run_dir = small_tmpfs / "r"
    r = subprocess.run(CLI + ["run", str(exp), "--out", str(run_dir)], capture_output=True,
                       text=True)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(run_dir) in lines[0] and "No space left on device" in lines[0]
    assert _no_temp_files(run_dir) == []
    meta, _a, _p = ck.load_latest(run_dir, warn=lambda m: pytest.fail(m))
    assert meta["generation"] >= 0


def test_a_read_only_run_folder(tmp_path, capsys):
    """resume into a read-only folder: one line naming the path and the cause, exit 2,
    checkpoints untouched.  Root ignores file modes, so as root the folder is a tmpfs
    remounted read-only; otherwise chmod 0555."""
    start_run(tiny(2), tmp_path / "src", progress=False)
    if os.geteuid() == 0:
        why = _can_mount_tmpfs()
        if why:
            pytest.skip(why)
        mnt = tmp_path / "mnt"
        mnt.mkdir()
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(mnt)]).returncode:
            pytest.skip("cannot mount a tmpfs here")
        run_dir = mnt / "r"
        shutil.copytree(tmp_path / "src", run_dir)
        subprocess.run(["mount", "-o", "remount,ro", str(mnt)], check=True)
        cause = "Read-only file system"
    else:
        run_dir = tmp_path / "src"
        os.chmod(run_dir, 0o555)
        cause = "Permission denied"
    try:
        before = {p.name: p.read_bytes() for p in (run_dir / "checkpoints").iterdir()}
        assert main(["resume", str(run_dir), "--generations", "4", "--no-progress"]) == 2
        line = _one_error_line(capsys)
        assert str(run_dir) in line and cause in line
        assert {p.name: p.read_bytes() for p in (run_dir / "checkpoints").iterdir()} == before
        assert main(["inspect", str(run_dir), "--json"]) == 0      # readers still work
    finally:
        if os.geteuid() == 0:
            subprocess.run(["umount", "-l", str(tmp_path / "mnt")], capture_output=True)
        else:
            os.chmod(run_dir, 0o755)


# ---------------------------------------------------------------------------------------
# 5. leftovers are removed at the next start
# ---------------------------------------------------------------------------------------
def test_leftovers_are_removed_by_resume(tmp_path):
    start_run(tiny(6, interval=1), tmp_path / "a", progress=False)
    run_dir = tmp_path / "b"
    start_run(tiny(4, interval=1), run_dir, progress=False)
    cks = run_dir / "checkpoints"
    junk = [run_dir / ".config.resolved.yaml.tmp4242", run_dir / ".config.resolved.json.tmp4242",
            run_dir / "runlog.mcap.x1y2z3.tmp", run_dir / ".best_genome.json.abcd.tmp",
            cks / ".gen_000004.npz.tmp4242", cks / ".gen_000004.json.tmp4242",
            cks / "gen_000000.npz"]                    # gen 0 was pruned: its JSON is gone
    for p in junk:
        p.write_bytes(b"left behind")
    resume_run(run_dir, generations=6, progress=False)
    assert [p for p in junk if p.exists()] == []
    assert _no_temp_files(run_dir) == []
    _same(tmp_path / "a", run_dir)


def test_prune_removes_an_orphan_npz(tmp_path):
    arrays = {"x": np.arange(3.0)}
    meta = {"state": {}, "config": {}, "config_hash": "h", "code_version": ck.code_version()}
    for g in range(3):
        ck.write_checkpoint(tmp_path, g, meta, arrays, keep=2)
    (tmp_path / "checkpoints" / "gen_000000.npz").write_bytes(b"orphan")   # JSON already pruned
    ck.write_checkpoint(tmp_path, 3, meta, arrays, keep=2)
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == [
        "gen_000002.json", "gen_000002.npz", "gen_000003.json", "gen_000003.npz"]


def test_failed_atomic_write_leaves_no_temp_and_names_the_file(tmp_path, monkeypatch):
    (tmp_path / "f").write_bytes(b"old")
    monkeypatch.setattr(ck, "_write_all", _FailAfter(ck._write_all, 1))
    with pytest.raises(OSError) as ei:
        ck.atomic_write_bytes(tmp_path / "f", b"new")
    assert ei.value.errno == errno.ENOSPC and ei.value.filename == str(tmp_path / "f")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]
    assert (tmp_path / "f").read_bytes() == b"old"


# ---------------------------------------------------------------------------------------
# 6. SIGINT and SIGTERM
# ---------------------------------------------------------------------------------------
def interrupting_evaluator(spec, genes, generation, index_offset, threads):
    """The real evaluator; at generation 5 it sends this process SIGINT mid-evaluation."""
    from neuroevo.backends import default_evaluator
    if generation == 5:
        os.kill(os.getpid(), int(os.environ.get("NEUROEVO_TEST_SIGNAL", signal.SIGINT)))
    return default_evaluator(spec, genes, generation, index_offset, threads)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_mid_generation_checkpoints_the_last_complete_one(tmp_path, monkeypatch, signum):
    """Interval 3: checkpoints at 2, then the signal lands in generation 5's evaluation:
    generation 4 (complete, not yet checkpointed) is checkpointed, the log is closed with
    its footer, and resume gives the straight run's bits."""
    monkeypatch.setenv("NEUROEVO_TEST_SIGNAL", str(int(signum)))
    run_dir = tmp_path / "b"
    # the handlers the process had (a job started in the background by a shell without job
    # control has SIGINT ignored, not Python's default_int_handler): the run must restore them
    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    with pytest.raises(RunInterrupted) as ei:
        start_run(tiny(9, interval=3), run_dir, progress=False, evaluator=interrupting_evaluator)
    exc = ei.value
    assert exc.exit_status == 128 + signum and exc.generation == 4
    assert f"interrupted by {signal.Signals(signum).name}: checkpoint of generation 4" in str(exc)
    assert "\n" not in str(exc)
    assert [g for g, _ in ck.list_checkpoints(run_dir)] == [2, 4]
    log = runlog.read_runlog(run_dir)
    assert log.finished and log.last_generation == 4
    assert _no_temp_files(run_dir) == []
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before  # restored
    resume_run(run_dir, progress=False)
    start_run(tiny(9, interval=3), tmp_path / "a", progress=False)
    _same(tmp_path / "a", run_dir)


@pytest.mark.parametrize("signum,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_cli_signal_exit_status_and_one_line(tmp_path, signum, status):
    exp = _tiny_file(tmp_path, 100000, interval=7)
    run_dir = tmp_path / "r"
    p = subprocess.Popen(CLI + ["run", str(exp), "--out", str(run_dir)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    target = run_dir / "checkpoints" / "gen_000013.json"
    deadline = time.time() + 120
    while not target.exists() and p.poll() is None and time.time() < deadline:
        time.sleep(0.005)
    time.sleep(0.05)
    p.send_signal(signum)
    out, err = p.communicate(timeout=60)
    assert p.returncode == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"interrupted by {signal.Signals(signum).name}" in lines[0], err
    log = runlog.read_runlog(run_dir)
    assert log.finished
    g = ck.list_checkpoints(run_dir)[-1][0]
    assert g == log.last_generation and f"checkpoint of generation {g}" in lines[0]
    assert _no_temp_files(run_dir) == []


def test_second_signal_aborts_at_once():
    """Inside a protected block (a checkpoint write) the first SIGINT waits for the block's
    end; a second one raises KeyboardInterrupt at once, inside the block."""
    from neuroevo.runs.signals import _Stop
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with _Signals() as sig:
            with sig.protect():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.01)
                reached.append("after first")          # not cut by the first signal
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.01)
                reached.append("after second")
    assert reached == ["after first"]
    with pytest.raises(RunInterrupted):                 # a lone first signal, after the block
        with _Signals() as sig:
            with sig.protect():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.01)
            pytest.fail("the pending signal was not raised at the block's end")
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    assert issubclass(_Stop, BaseException)


# ---------------------------------------------------------------------------------------
# 10. small things
# ---------------------------------------------------------------------------------------
def test_help_example_works_on_demo(capsys):
    import re

    from neuroevo.cli import SET_EXAMPLE
    root = pathlib.Path(__file__).resolve().parents[2]
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    helptext = " ".join(capsys.readouterr().out.split())
    assert " ".join(SET_EXAMPLE.split()) in helptext
    sets = re.findall(r"--set (\S+)", SET_EXAMPLE)
    assert len(sets) == 2
    argv = ["validate", str(root / "experiments" / "demo.yaml")]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 0, capsys.readouterr().err


def test_best_genome_mode_is_like_every_other_file(tmp_path):
    old = os.umask(0o022)
    try:
        start_run(tiny(1), tmp_path / "r", progress=False)
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in (tmp_path / "r").iterdir() if p.is_file()}
    assert modes["best_genome.json"] == 0o644
    assert set(modes.values()) == {0o644}, modes


def test_resume_set_is_reported_by_resume(tmp_path, capsys):
    with pytest.raises(SystemExit) as ei:
        main(["resume", str(tmp_path), "--set", "population=4"])
    assert ei.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: neuroevo resume: unrecognized arguments")
