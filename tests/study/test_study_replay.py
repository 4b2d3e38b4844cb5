"""A tiny registered study end to end (2 conditions x 2 seeds x 2 generations, population
6, the levels task with a sized common drive): the new per-run columns, the verdicts in
study.json/.md, the champions and condition configs, and ``neuroevo study replay`` from
the results alone, re-measured to the study's own row."""
import csv
import json
import math
import shutil

import numpy as np
import pytest
import yaml

from neuroevo.cli import main

BASE = """\
name: tinylv
seed: 5
population: 6
generations: 2
encoding: {name: common_drive, params: {order: sized}}
task: {name: levels, episodes: 2, duration_s: 2.0, force_levels: [0.025, 0.1],
       resample_each_generation: true, encoder_noise_sigma: 0.05}
algorithm: {name: ga, elitism: 1}
checkpoint: {interval: 1, keep: 2}
"""

STUDY = """\
name: tinylv-study
base: base.yaml
conditions:
  a: {}
  b: {fitness.weights.effort: 0.05}
seeds: [1, 2]
reference: a
probe: null
predictions:
  seeds: 2
  alpha: 0.05
  correction: holm
  hypotheses:
    - id: H1
      theory: "Senn et al. 1997"
      statement: "size order on the task"
      statistic: task_muscle1_tau_b
      test: wilcoxon
      condition: a
      direction: greater
      sesoi: 0.1
    - id: H2
      theory: "the seed"
      statement: "error at 10 %"
      statistic: task_level10_error
      test: mannwhitney
      conditions: [a, b]
      direction: less
      sesoi: 0.05
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from neuroevo.study.run import run_study
    tmp = tmp_path_factory.mktemp("regstudy")
    (tmp / "base.yaml").write_text(BASE)
    (tmp / "study.yaml").write_text(STUDY)
    out = tmp / "out"
    run_study(tmp / "study.yaml", out, progress=False, threads=1)
    res = tmp / "results"                        # what is committed: no run folders
    res.mkdir()
    for f in ("study.json", "study.csv", "study.md"):
        shutil.copy(out / f, res / f)
    for d in ("champions", "conditions"):
        shutil.copytree(out / d, res / d)
    return out, res


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_columns_are_the_ones_validated(study):
    from neuroevo.study.columns import study_columns, union_columns
    from neuroevo.study.folder import load_resolved
    out, _ = study
    rs, _ = load_resolved(out)
    head = (out / "study.csv").read_text().splitlines()[0].split(",")
    assert head == union_columns(study_columns(rs.experiments))
    rows = _rows(out / "study.csv")
    assert len(rows) == 4
    for r in rows:
        for c in ("task_muscle1_tau_b", "task_level2.5_error", "task_level10_error",
                  "task_muscle1_level10_active_units", "beta_muscle1", "beta_muscle2"):
            assert r[c] != "", (c, r["condition"], r["seed"])
        # the sized common drive's beta is the champion's gene (by the genome file)
        g = json.loads((out / "champions" / f"{r['condition']}-s{r['seed']}.json").read_text())
        from genomes.io import load_genome
        rec = load_genome(out / "champions" / f"{r['condition']}-s{r['seed']}.json")
        beta = rec.encoding.order_report(rec.genes)["beta"]
        assert float(r["beta_muscle1"]) == beta["muscle1"]
        assert g["metadata"]["seed"] == int(r["seed"])


def test_level_errors_combine_to_the_task_error(study):
    """Independent of the per-level code: the levels task scores
    sqrt(mean over levels of each level's mean squared relative error) per episode
    (equal scored steps per level), so with the same per-level windows the level errors
    of each episode recombine to the kernel's error term."""
    from neuroevo.analysis.analyze import traced_population
    from neuroevo.analysis.levels import episode_level_metrics, level_windows
    from neuroevo.analysis.recruitment import unit_sizes
    from neuroevo.config import resolve_encoding, resolve_plant
    from neuroevo.sim.evaluate import task_plant
    from neuroevo.study.results import condition_config
    from genomes.io import load_genome
    _, res = study
    cfg = condition_config(res, "a", 1)
    meta = load_genome(res / "champions" / "a-s1.json")
    pp = resolve_plant(cfg)
    enc = resolve_encoding(cfg, pp)
    gen, idx = meta.metadata["generation"], meta.metadata["index"]
    m, tr = traced_population(meta.genes[None, :], enc, cfg.task, pp, cfg.seed, gen, idx, [0])
    params = task_plant(cfg.task, pp)
    c0, fmax = unit_sizes(params)
    wins = level_windows(cfg.task, cfg.seed, gen, 2, len(tr[0][0]["theta"]), tr[0][0]["dt_s"],
                         params)
    kernel = np.asarray(m.error_rms)[0]             # (n_ep,): the kernel's own score
    for e in range(2):
        lv = episode_level_metrics(tr[0][e], wins[e], cfg.task.force_levels, c0, fmax)
        # 2 s, two 1 s levels, a quarter unscored: 75 scored steps each at 10 ms
        assert [lv[k]["steps"] for k in ("2.5", "10")] == [75, 75]
        rec = math.sqrt(np.mean([lv[k]["error"] ** 2 for k in ("2.5", "10")]))
        assert rec == pytest.approx(float(kernel[e]), rel=1e-9)


def test_verdicts_in_the_report(study, capsys):
    out, _ = study
    rep = json.loads((out / "study.json").read_text())
    sec = rep["predictions"]
    assert [h["id"] for h in sec["hypotheses"]] == ["H1", "H2"]
    assert sec["complete"] and sec["bootstrap_seed"] == 20261215
    rows = _rows(out / "study.csv")
    a = [float(r["task_muscle1_tau_b"]) for r in rows if r["condition"] == "a"]
    assert sec["hypotheses"][0]["estimate"] == pytest.approx(float(np.median(a)))
    for h in sec["hypotheses"]:
        assert h["verdict"] in ("supported", "not supported", "inconclusive")
    md = (out / "study.md").read_text()
    assert "## Registered hypotheses (verdicts)" in md and "| H2 | the seed |" in md
    assert main(["study", "report", str(out), "--no-plots"]) == 0
    assert "Registered hypotheses" in capsys.readouterr().out


def test_incomplete_study_marks_its_verdicts(study, tmp_path):
    out, _ = study
    part = tmp_path / "part"
    shutil.copytree(out, part, ignore=shutil.ignore_patterns("runs"))
    (part / "analysis" / "b" / "seed_2.json").unlink()
    assert main(["study", "report", str(part), "--no-plots"]) == 0
    sec = json.loads((part / "study.json").read_text())["predictions"]
    assert not sec["complete"] and sec["missing"] == ["b/seed_2"]
    assert all(not h["complete"] for h in sec["hypotheses"])
    assert sec["hypotheses"][1]["n"] == [2, 1]
    assert "(incomplete)" in (part / "study.md").read_text()


def test_condition_config_is_the_runs_config(study):
    from neuroevo.config import config_hash
    from neuroevo.runs.run import load_run_config
    from neuroevo.study.results import condition_config
    out, res = study
    for c in ("a", "b"):
        for s in (1, 2):
            assert config_hash(condition_config(res, c, s)) == \
                config_hash(load_run_config(out / "runs" / c / f"seed_{s}"))
    assert "seed" not in yaml.safe_load((res / "conditions" / "a.yaml").read_text())


def test_champion_file_is_the_runs_champion_and_replays(study, tmp_path, capsys):
    from neuroevo.runs.champion import find_champion
    from genomes.io import load_genome
    out, res = study
    ch = find_champion(out / "runs" / "b" / "seed_2")
    rec = load_genome(res / "champions" / "b-s2.json")
    assert rec.genes.tobytes() == ch.genes.tobytes()
    assert (rec.metadata["generation"], rec.metadata["index"]) == (ch.generation, ch.index)
    # `neuroevo replay --genome` reads it (the run's own encoding)
    assert main(["replay", str(out / "runs" / "b" / "seed_2"), "--genome",
                 str(res / "champions" / "b-s2.json"), "--out", str(tmp_path / "g.mcap")]) == 0
    capsys.readouterr()


def test_study_replay_from_the_results_alone_re_measures_the_row(study, tmp_path, capsys):
    """The replay log of (b, seed 2) from results/ (no run folder), measured with the
    study's windows, gives the study's own row: task order figures and per-level ones."""
    from neuroevo.study.replay import replay_columns
    _, res = study
    mcap = tmp_path / "b2.mcap"
    assert main(["study", "replay", str(res), "--condition", "b", "--seed", "2",
                 "--out", str(mcap)]) == 0
    assert "equal bit for bit" in capsys.readouterr().out
    got = replay_columns(mcap, res, "b", 2)
    row = next(r for r in _rows(res / "study.csv") if (r["condition"], r["seed"]) == ("b", "2"))
    keys = [k for k in got if k in row and row[k] != ""]
    for k in ("task_muscle1_rho", "task_muscle1_tau_b", "task_muscle2_recruitment_range",
              "task_muscle1_switches_per_s", "task_level10_error",
              "task_muscle1_level2.5_rate_peak_Hz", "task_muscle2_level10_active_units"):
        assert k in keys, k
    assert len(keys) > 40
    for k in keys:
        assert float(got[k]) == float(row[k]), k


BAD = [
    (["--condition", "zz", "--seed", "1"], ["condition: 'zz'", "a, b"]),
    (["--condition", "a", "--seed", "7"], ["seed: 7", "1, 2"]),
    (["--condition", "a", "--seed", "1", "--probe", "wobble"], ["probe: ", "wobble"]),
]


@pytest.mark.parametrize("args,words", BAD)
def test_study_replay_bad_input_one_line_exit_2(study, tmp_path, capsys, args, words):
    _, res = study
    rc = main(["study", "replay", str(res), *args, "--out", str(tmp_path / "x.mcap")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, (w, err)
    assert "--" not in err, err          # the library names the parameter, not the flag
    assert not (tmp_path / "x.mcap").exists()


def test_study_replay_of_a_folder_without_results(tmp_path, capsys):
    rc = main(["study", "replay", str(tmp_path / "none"), "--condition", "a", "--seed", "1",
               "--out", str(tmp_path / "x.mcap")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "no such results folder" in err
    (tmp_path / "empty").mkdir()
    rc = main(["study", "replay", str(tmp_path / "empty"), "--condition", "a", "--seed", "1",
               "--out", str(tmp_path / "x.mcap")])
    assert rc == 2 and "not a study's results folder" in capsys.readouterr().err


def test_probe_replay_measures_what_analyze_measures(study, tmp_path):
    """``--probe ramp``: the log re-measured gives analyze_genome's probe figures of the
    champion (the probe's seed and windows)."""
    from neuroevo.analysis.analyze import analyze_genome
    from neuroevo.study.replay import replay_champion, replay_columns
    from neuroevo.study.results import condition_config
    from genomes.io import load_genome
    _, res = study
    r = replay_champion(res, "a", 2, out=tmp_path / "p.mcap", probe="ramp")
    assert r["matches"] is None and r["probe"] == "ramp"
    got = replay_columns(tmp_path / "p.mcap", res, "a", 2, probe="ramp")
    ana = analyze_genome(condition_config(res, "a", 2),
                         load_genome(res / "champions" / "a-s2.json").genes, probe="ramp")
    for m in ("muscle1", "muscle2"):
        for k in ("rho", "tau_b", "concordance", "switches_per_s", "force_cv"):
            v = ana["probe"][m][k]
            if v is None:
                assert f"probe_{m}_{k}" not in got
            else:
                assert got[f"probe_{m}_{k}"] == v, (m, k)


def test_resume_keeps_the_registered_predictions(study):
    """A predictions block edited after the study started: resume warns and the report
    keeps the stored (registered) block."""
    from neuroevo.study.run import resume_study
    out, _ = study
    p = out.parent / "study.yaml"
    text = p.read_text()
    try:
        p.write_text(text.replace("sesoi: 0.05", "sesoi: 0.5"))
        said = []
        resume_study(out, progress=False, threads=1, warn=said.append)
        assert any("predictions block differs" in w for w in said), said
        sec = json.loads((out / "study.json").read_text())["predictions"]
        assert sec["hypotheses"][1]["sesoi"] == 0.05
    finally:
        p.write_text(text)
