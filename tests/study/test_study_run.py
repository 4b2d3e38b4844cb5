"""Studies end to end on tiny runs: folders, report contract, SIGKILL + resume, Dask.

Tiny hold runs (population 6, one 0.5 s episode, a small network) measured on their
own task episodes (``probe: null``), so nothing here waits for a long probe.
"""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from scipy import stats as sps

from neuroevo.cli import main
from neuroevo.runs import runlog
from neuroevo.runs.run import inspect_run, resume_run
from neuroevo.study.run import resume_study, run_study

ROOT = pathlib.Path(__file__).resolve().parents[2]

BASE = """\
name: tiny
seed: 5
population: 6
generations: {gens}
encoding: {{name: direct, params: {{n_cmd: 2, n_inter: 2}}}}
task: {{name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}}
algorithm: {{name: ga, elitism: 1}}
checkpoint: {{interval: 1, keep: 2}}
"""

STUDY = """\
name: tiny-study
base: base.yaml
conditions:
  a: {{}}
  nodesens: {{fitness.weights.desens: 0.0}}
  heavy: {{plant.mass_kg: 0.08}}
seeds: {seeds}
reference: a
probe: null
"""


def make(tmp_path, gens=3, seeds="[1, 2, 3]"):
    d = tmp_path / "def"
    d.mkdir(exist_ok=True)
    (d / "base.yaml").write_text(BASE.format(gens=gens))
    (d / "study.yaml").write_text(STUDY.format(seeds=seeds))
    return d / "study.yaml"


def _log(run_dir):
    return [(g["generation"], {k: v for k, v in g["stats"].items() if k != "eval_time_s"},
             g["best"]["genes_sha256"], g["best"]["fitness"])
            for g in runlog.read_generations(run_dir)]


def same_study(a: pathlib.Path, b: pathlib.Path):
    """Every result of two study folders is the same bits (timings and plots aside)."""
    for f in ("study.json", "study.csv", "study.md"):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    fa = sorted(p.relative_to(a) for p in (a / "analysis").rglob("*.json"))
    fb = sorted(p.relative_to(b) for p in (b / "analysis").rglob("*.json"))
    assert fa == fb and fa
    for p in fa:
        assert (a / p).read_bytes() == (b / p).read_bytes(), p
    runs = sorted(p.parent.relative_to(a) for p in (a / "runs").rglob("best_genome.json"))
    assert runs == sorted(p.parent.relative_to(b) for p in (b / "runs").rglob("best_genome.json"))
    for r in runs:
        assert (a / r / "best_genome.json").read_bytes() == (b / r / "best_genome.json").read_bytes()
        assert _log(a / r) == _log(b / r)
        ia, ib = inspect_run(a / r), inspect_run(b / r)
        for k in ("generation", "best_fitness", "best_genome_sha256", "evaluations"):
            assert ia[k] == ib[k], (r, k)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study")
    study = make(tmp)
    out = tmp / "out"
    res = run_study(study, out, progress=False)
    return study, out, res


def test_runs_are_ordinary_run_folders(finished, capsys):
    study, out, res = finished
    for c in ("a", "nodesens", "heavy"):
        for s in (1, 2, 3):
            rd = out / "runs" / c / f"seed_{s}"
            info = inspect_run(rd)
            assert info["generation"] == 2
    # the condition and the seed reached the run's own config
    cfg = json.loads((out / "runs/heavy/seed_2/config.resolved.json").read_text())
    assert cfg["seed"] == 2 and cfg["plant"]["mass_kg"] == 0.08
    assert json.loads((out / "runs/nodesens/seed_1/config.resolved.json").read_text()
                      )["fitness"]["weights"]["desens"] == 0.0
    # `neuroevo resume` continues a study's run folder like any other
    assert main(["resume", str(out / "runs/a/seed_1"), "--generations", "4", "--no-progress"]) == 0
    assert inspect_run(out / "runs/a/seed_1")["generation"] == 3
    capsys.readouterr()


def test_analysis_from_the_task_config_equals_one_read_from_the_folder(finished):
    """A study's task hands its validated config and loaded checkpoint to the analyzer
    (``analyse_job``); the analysis file must hold what ``default_analyzer`` computes
    from the run folder alone (its own config, its newest checkpoint), bit for bit."""
    from neuroevo.study.run import default_analyzer
    _study, out, _res = finished
    for c, s in (("heavy", 3), ("nodesens", 2)):
        got = json.loads((out / "analysis" / c / f"seed_{s}.json").read_text())["analysis"]
        again = default_analyzer(out / "runs" / c / f"seed_{s}", None)
        assert json.dumps(got, sort_keys=True) == json.dumps(again, sort_keys=True), (c, s)


def test_analysis_from_the_records_a_run_kept_equals_one_read_from_its_log(tmp_path,
                                                                          monkeypatch):
    """On a probe, a run made in the study's task hands the analysis the recruitment
    messages it logged (``RunResult.recruitment``) instead of the log being read back:
    generation 0's figures and rho over generations must be the log's, bit for bit."""
    from neuroevo.study import analysis
    from neuroevo.study.run import default_analyzer
    _log_records = analysis._log_records
    reads = []
    monkeypatch.setattr(analysis, "_log_records", lambda rd: reads.append(rd) or _log_records(rd))
    d = tmp_path / "def"
    d.mkdir()
    (d / "base.yaml").write_text(BASE.format(gens=3))
    (d / "study.yaml").write_text(STUDY.replace("probe: null", "probe: ramp").format(seeds="[1, 2]")
                                  .replace("  heavy: {plant.mass_kg: 0.08}\n", ""))
    run_study(d / "study.yaml", tmp_path / "out", progress=False, report=False)
    assert reads == []                          # (the study ran in this process)
    for c, s in (("a", 1), ("nodesens", 2)):
        rd = tmp_path / "out" / "runs" / c / f"seed_{s}"
        _b0, recs = _log_records(rd)
        assert len(recs) == 3 and all(isinstance(r.get("probe"), dict) for r in recs)
        got = json.loads((tmp_path / "out" / "analysis" / c / f"seed_{s}.json").read_text())
        again = default_analyzer(rd, "ramp")
        assert got["analysis"]["gen0"]["genome"]["source"] == "run log"
        assert json.dumps(got["analysis"], sort_keys=True) == json.dumps(again, sort_keys=True)


def test_series_and_generation_0_restore_nonfinite_strings():
    """A record as a run wrote it holds a non-finite rho as the string "NaN"; as read
    back, as the float.  Both give the same series and generation-0 figures."""
    from neuroevo.study.analysis import _from_record, _series

    def rec(g, rho):
        return {"generation": g, "index": 0, "genes_sha256": "x", "task": None,
                "probe": {"name": "ramp", "muscle1": {"rho": rho}, "muscle2": {"rho": 0.5}}}
    written = [rec(0, "NaN"), rec(1, 0.25), rec(2, "-Infinity")]
    read = [rec(0, float("nan")), rec(1, 0.25), rec(2, float("-inf"))]
    a, b = _series(written, "ramp"), _series(read, "ramp")
    assert json.dumps(a) == json.dumps(b) == json.dumps(
        {"generation": [0, 1, 2], "muscle1": [float("nan"), 0.25, float("-inf")],
         "muscle2": [0.5, 0.5, 0.5]})
    assert json.dumps(_from_record(written[0], "ramp")) == json.dumps(_from_record(read[0], "ramp"))
    assert np.isnan(_from_record(written[0], "ramp")["muscle1"]["rho"])


def test_report_contract_and_numbers(finished):
    study, out, res = finished
    rep = json.loads((out / "study.json").read_text())
    assert rep["reference"] == "a" and rep["complete"] and set(rep) >= {"conditions", "baselines",
                                                                        "reference"}
    assert list(rep["conditions"]) == ["a", "nodesens", "heavy"]
    for c, e in rep["conditions"].items():
        assert e["n"] == 3
        assert set(e["cost"]) >= {"median", "ci95"} and len(e["cost"]["ci95"]) == 2
        for m in ("muscle1", "muscle2"):
            assert set(e[m]["rho"]) >= {"median", "ci95", "wilcoxon_p", "p_vs_reference"}
            assert set(e[m]["concordance"]) >= {"median", "ci95"}
            assert set(e[m]["ordered_share"]) >= {"value", "ci95"}
    # the numbers, recomputed here from the per-run analysis files with scipy directly
    runs = {c: [json.loads((out / f"analysis/{c}/seed_{s}.json").read_text()) for s in (1, 2, 3)]
            for c in ("a", "nodesens", "heavy")}
    cost = {c: [r["best_fitness"] for r in rr] for c, rr in runs.items()}
    for c in runs:
        assert rep["conditions"][c]["cost"]["median"] == float(np.median(cost[c]))
        lo, hi = rep["conditions"][c]["cost"]["ci95"]
        assert min(cost[c]) <= lo <= hi <= max(cost[c])
    assert rep["conditions"]["a"]["cost"]["p_vs_reference"] is None
    raw = [sps.mannwhitneyu(cost[c], cost["a"], alternative="two-sided").pvalue
           for c in ("nodesens", "heavy")]
    lo_i = int(np.argmin(raw))                     # Holm with m = 2, by hand
    adj = [0.0, 0.0]
    adj[lo_i] = min(1.0, 2 * raw[lo_i])
    adj[1 - lo_i] = min(1.0, max(adj[lo_i], raw[1 - lo_i]))
    assert rep["conditions"]["nodesens"]["cost"]["p_vs_reference"] == pytest.approx(adj[0])
    assert rep["conditions"]["heavy"]["cost"]["p_vs_reference"] == pytest.approx(adj[1])
    for c, rr in runs.items():
        rho = [r["analysis"]["final"]["muscle1"]["rho"] for r in rr]
        q = [r["analysis"]["final"]["muscle1"]["rho_null_975"] for r in rr]
        k = sum(1 for x, y in zip(rho, q) if x is not None and x > y)
        assert rep["conditions"][c]["muscle1"]["ordered_share"]["value"] == k / 3
        ok = [x for x in rho if x is not None]
        assert rep["conditions"][c]["muscle1"]["rho"]["median"] == pytest.approx(float(np.median(ok)))
    # files
    rows = (out / "study.csv").read_text().splitlines()
    assert len(rows) == 1 + 9 and rows[0].startswith("condition,seed,generation,cost,probe_cost")
    assert "| heavy | 3 |" in (out / "study.md").read_text()
    for p in ("rho_by_condition.png", "cost_by_condition.png", "rho_over_generations.png"):
        assert (out / "plots" / p).stat().st_size > 1000
    assert rep["checks"]["gen0_rho"]["muscle1"]["n"] >= 1
    rc = rep["checks"]["random_rho"]             # 40 unselected random genomes
    assert rc["k"] == 40 and rc["muscle1"]["ordered_share"]["n"] == 40
    assert set(rep["conditions"]["heavy"]["task"]) == {"muscle1", "muscle2"}
    # the report command prints the same JSON
    t = res.timings
    assert t["n_runs"] == 9 and 0 <= t["outside_share"] <= 1


def test_report_command_json(finished, capsys):
    study, out, res = finished
    before = (out / "study.json").read_text()
    assert main(["study", "report", str(out), "--json", "--no-plots"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["conditions"].keys() == json.loads(before)["conditions"].keys()


def test_run_into_an_existing_study_refused(finished, capsys):
    study, out, res = finished
    assert main(["study", "run", str(study), "--out", str(out)]) == 2
    assert "already holds a study" in capsys.readouterr().err


def test_changed_study_file_refused(tmp_path, capsys):
    study = make(tmp_path, gens=2, seeds="[1]")
    out = tmp_path / "out"
    run_study(study, out, progress=False, report=False)
    study.write_text(study.read_text().replace("plant.mass_kg: 0.08", "plant.mass_kg: 0.09"))
    assert main(["study", "resume", str(out)]) == 2
    err = capsys.readouterr().err
    assert "changed" in err and "mass_kg" in err and "0.09" in err and len(err.splitlines()) == 1
    # a hand-edited resolved study is refused as well
    study.write_text(study.read_text().replace("0.09", "0.08"))
    p = out / "study.resolved.json"
    p.write_text(p.read_text().replace('"mass_kg": 0.08', '"mass_kg": 0.07'))
    assert main(["study", "resume", str(out)]) == 2
    assert "hash" in capsys.readouterr().err


def _kill_midway(cmd, out: pathlib.Path, env):
    """Start ``cmd``; SIGKILL it once a run is finished and a later run is half-way."""
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    deadline = time.time() + 240
    try:
        while time.time() < deadline:
            done = list((out / "analysis").rglob("*.json")) if (out / "analysis").is_dir() else []
            ck = [p for p in (out / "runs").rglob("gen_*.json")] if (out / "runs").is_dir() else []
            started = {p.parent.parent for p in ck}
            if done and len(started) > len(done):
                break
            if proc.poll() is not None:
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the study finished before it could be killed: make it longer"
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
    return len(done)


def test_sigkill_then_resume_is_bit_identical(tmp_path):
    study = make(tmp_path, gens=25, seeds="[1, 2]")
    ref = tmp_path / "ref"
    run_study(study, ref, progress=False)
    out = tmp_path / "killed"
    env = dict(os.environ, PYTHONHASHSEED="0")
    cmd = [sys.executable, "-m", "neuroevo.cli", "study", "run", str(study), "--out", str(out),
           "--no-progress"]
    n_done = _kill_midway(cmd, out, env)
    assert n_done < 6
    assert not (out / "study.json").exists()
    # a partial run folder can also be continued by plain `neuroevo resume` first
    partial = [p for p in (out / "runs").glob("*/seed_*") if not (p / "best_genome.json").exists()]
    if partial:
        resume_run(partial[0], progress=False)
    res = resume_study(out, progress=False)
    assert res.timings["already_done"] >= n_done
    statuses = {r["status"] for r in res.timings["runs"].values()}
    assert "done" in statuses and ({"ran", "resumed"} & statuses)
    same_study(ref, out)


def test_dask_study_same_bits_as_local(tmp_path):
    study = make(tmp_path, gens=3, seeds="[1, 2]")
    local = tmp_path / "local"
    run_study(study, local, progress=False)
    dask = tmp_path / "dask"
    res = run_study(study, dask, dask={"workers": 2}, progress=False)
    assert res.timings["workers"] == 2
    same_study(local, dask)
