"""Exact resume on the real kernel: straight N generations == k generations + resume to N.

Tiny runs (population 6, one 0.5 s episode, a small network) so each takes
well under a second once numba's cache is warm.
"""
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from neuroevo.runs import checkpoint as ck
from neuroevo.config import parse_experiment
from neuroevo.errors import UserError
from neuroevo.runs.run import inspect_run, resume_run, start_run
from neuroevo.runs import runlog

TINY = """\
name: tiny
seed: 5
population: {pop}
generations: {gens}
encoding: {{name: direct, params: {{n_cmd: 2, n_inter: 2}}}}
task: {{name: hold, episodes: 1, duration_s: {dur}, settle_s: 0.2}}
algorithm: {alg}
checkpoint: {{interval: {interval}, keep: 3}}
"""

ALGS = {"ga": "{name: ga, elitism: 1}", "cmaes": "{name: cmaes, sigma: 0.2}",
        "ga_numpy": "{name: ga, elitism: 1, engine: numpy}",
        "nsga2": "{name: nsga2}\nfitness: {mode: multiobjective, objectives: [error, effort]}"}


def tiny(gens, alg="ga", interval=1, dur=0.5, extra=""):
    pop = 8 if alg == "nsga2" else 6          # NSGA-II wants a multiple of 4
    return parse_experiment(TINY.format(gens=gens, alg=ALGS[alg], interval=interval, dur=dur,
                                        pop=pop) + extra, "tiny.yaml")


def _log_stats(run_dir):
    """Run-log generations without wall-clock fields."""
    out = []
    for g in runlog.read_generations(run_dir):
        s = dict(g["stats"])
        s.pop("eval_time_s", None)
        out.append((g["generation"], s, g["best"]["genes_sha256"], g["best"]["fitness"]))
    return out


def _same(a_dir, b_dir, a_evo=None, b_evo=None):
    ia, ib = inspect_run(a_dir), inspect_run(b_dir)
    for key in ("generation", "best_fitness", "best_genome_sha256", "evaluations"):
        assert ia[key] == ib[key], key
    ma, _, _ = ck.load_latest(a_dir)
    mb, _, _ = ck.load_latest(b_dir)
    assert ma["state"]["logbook"] == mb["state"]["logbook"]
    assert _log_stats(a_dir) == _log_stats(b_dir)


@pytest.mark.parametrize("alg", ["ga", "cmaes", "ga_numpy", "nsga2"])
@pytest.mark.parametrize("interval", [1, 2])
def test_straight_equals_k_plus_resume(tmp_path, alg, interval):
    n = 5
    a = start_run(tiny(n, alg, interval), tmp_path / "a", progress=False)
    start_run(tiny(2, alg, interval), tmp_path / "b", progress=False)
    b = resume_run(tmp_path / "b", generations=n, progress=False)
    assert a.evo.records == b.evo.records
    assert a.evo.best_genes.tobytes() == b.evo.best_genes.tobytes()
    _same(tmp_path / "a", tmp_path / "b")
    assert len(runlog.read_generations(tmp_path / "b")) == n


def test_resume_from_older_checkpoint_drops_later_log(tmp_path):
    """Interval 3: the log of a killed run can run ahead of its checkpoint; resume recomputes."""
    n = 6
    start_run(tiny(n, interval=3), tmp_path / "a", progress=False)
    start_run(tiny(5, interval=3), tmp_path / "b", progress=False)
    # the last checkpoint (gen 4, the final one) is removed: the newest left is gen 2,
    # while the log holds generations 0..4
    last = ck.list_checkpoints(tmp_path / "b")[-1][1]
    last.unlink()
    resume_run(tmp_path / "b", generations=n, progress=False)
    _same(tmp_path / "a", tmp_path / "b")


def test_corrupt_newest_checkpoint_falls_back(tmp_path, capsys):
    n = 5
    start_run(tiny(n), tmp_path / "a", progress=False)
    start_run(tiny(3), tmp_path / "b", progress=False)
    newest = ck.list_checkpoints(tmp_path / "b")[-1][1]
    npz = newest.with_suffix(".npz")
    npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])   # truncated
    resume_run(tmp_path / "b", generations=n, progress=False)
    err = capsys.readouterr().err
    assert "gen_000002.json is corrupt" in err and "sha256" in err
    _same(tmp_path / "a", tmp_path / "b")


def test_copied_run_folder_resumes(tmp_path):
    start_run(tiny(5), tmp_path / "a", progress=False)
    start_run(tiny(2), tmp_path / "b", progress=False)
    shutil.copytree(tmp_path / "b", tmp_path / "elsewhere" / "b2")
    shutil.rmtree(tmp_path / "b")
    resume_run(tmp_path / "elsewhere" / "b2", generations=5, progress=False)
    _same(tmp_path / "a", tmp_path / "elsewhere" / "b2")
    text = "".join(p.read_text(errors="replace") for p in (tmp_path / "elsewhere" / "b2").rglob("*.json"))
    assert str(tmp_path) not in text


def test_changed_config_is_refused_unless_forced(tmp_path):
    start_run(tiny(2), tmp_path / "b", progress=False)
    y = tmp_path / "b" / "config.resolved.yaml"
    y.write_text(y.read_text().replace("error: 1.0", "error: 2.0"))
    with pytest.raises(UserError) as ei:
        resume_run(tmp_path / "b", generations=3, progress=False)
    msg = str(ei.value)
    assert "resume refused" in msg and "fitness.weights.error: 1.0 -> 2.0" in msg
    assert "--force" in msg
    r = resume_run(tmp_path / "b", generations=3, progress=False, force=True)
    assert r.evo.generation == 2


def test_changed_code_version_is_refused(tmp_path, monkeypatch):
    start_run(tiny(2), tmp_path / "b", progress=False)
    real = ck.code_version()
    fake = dict(real, sources=dict(real["sources"], **{"plant/step.py": "0" * 64}),
                sha256="f" * 64)
    monkeypatch.setattr(ck, "code_version", lambda: fake)
    with pytest.raises(UserError, match=r"code version changed.*plant/step\.py"):
        resume_run(tmp_path / "b", generations=3, progress=False)


def test_run_refuses_existing_run(tmp_path):
    start_run(tiny(1), tmp_path / "b", progress=False)
    with pytest.raises(UserError, match="already holds a run"):
        start_run(tiny(1), tmp_path / "b", progress=False)


@pytest.mark.parametrize("delay", [0.0, 0.013, 0.037])
def test_sigkill_mid_run_then_resume(tmp_path, delay):
    """A real SIGKILL of a `neuroevo run` subprocess, then `neuroevo resume`: same result.

    The kill lands ``delay`` s after generation 2's checkpoint appears: inside a
    later generation's evaluation, its log write or its checkpoint write.
    """
    n = 40
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY.format(gens=n, alg=ALGS["ga"], interval=1, dur=1.0, pop=6))
    straight = start_run(parse_experiment(exp.read_text(), str(exp)), tmp_path / "a",
                         progress=False)
    env = dict(os.environ)
    cmd = [sys.executable, "-m", "neuroevo.cli"]
    proc = subprocess.Popen(cmd + ["run", str(exp), "--out", str(tmp_path / "b")],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    target = tmp_path / "b" / "checkpoints" / "gen_000002.json"
    deadline = time.time() + 120
    while not target.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.005)
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    done = ck.list_checkpoints(tmp_path / "b")[-1][0]
    assert done < n - 1
    r = subprocess.run(cmd + ["resume", str(tmp_path / "b")], env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    _same(tmp_path / "a", tmp_path / "b")
    assert straight.evo.generation == n - 1


def test_one_thread_equals_two_threads(tmp_path):
    one = start_run(tiny(3, extra="backend: {name: local, threads: 1}\n"), tmp_path / "t1",
                    progress=False)
    two = start_run(tiny(3, extra="backend: {name: local, threads: 2}\n"), tmp_path / "t2",
                    progress=False)
    assert one.evo.records == two.evo.records
    assert one.evo.best_genes.tobytes() == two.evo.best_genes.tobytes()


def test_resume_before_first_checkpoint_starts_over(tmp_path, capsys):
    """Killed before any checkpoint: resume runs from generation 0, giving the straight result."""
    start_run(tiny(3), tmp_path / "a", progress=False)
    start_run(tiny(3), tmp_path / "b", progress=False)
    shutil.rmtree(tmp_path / "b" / "checkpoints")
    resume_run(tmp_path / "b", progress=False)
    assert "no checkpoint yet" in capsys.readouterr().err
    _same(tmp_path / "a", tmp_path / "b")


def test_checkpoint_interval_may_change_on_resume(tmp_path):
    start_run(tiny(5), tmp_path / "a", progress=False)
    start_run(tiny(2), tmp_path / "b", progress=False)
    y = tmp_path / "b" / "config.resolved.yaml"
    text = y.read_text()
    assert "interval: 1" in text
    y.write_text(text.replace("interval: 1", "interval: 2"))
    resume_run(tmp_path / "b", generations=5, progress=False)
    _same(tmp_path / "a", tmp_path / "b")
    assert [g for g, _ in ck.list_checkpoints(tmp_path / "b")][-2:] == [3, 4]


def test_json_diff_names_every_changed_leaf():
    """The one diff a changed experiment and a changed study are reported with: dotted
    keys in sorted order, absent keys named, top-level keys in ``skip_top`` ignored."""
    from neuroevo.runs.compat import json_diff
    a = {"seed": 1, "task": {"name": "hold", "episodes": 4}, "output": "x", "k": [1, 2]}
    b = {"seed": 2, "task": {"name": "hold", "duration_s": 5.0}, "output": "y", "k": [1, 2]}
    assert json_diff(a, b) == ["output: \"x\" -> \"y\"", "seed: 1 -> 2",
                               "task.duration_s: (absent) -> 5.0", "task.episodes: 4 -> (absent)"]
    assert json_diff(a, b, skip_top=("output", "seed")) == [
        "task.duration_s: (absent) -> 5.0", "task.episodes: 4 -> (absent)"]
    assert json_diff({"o": {"output": 1}}, {"o": {"output": 2}}, skip_top=("output",)) == [
        "o.output: 1 -> 2"]                       # only at the top
    assert json_diff(a, dict(a)) == []
