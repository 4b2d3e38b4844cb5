"""neuroevo.analysis.analyze: the motoneuron reassignment is exact, the episode
aggregate follows its rules, analyze_run reproduces a run's logged cost and
returns the documented keys, bad input is one UserError."""

import json
import math
import shutil

import numpy as np
import pytest

import genomes
from neuroevo.errors import UserError
from neuroevo.analysis.analyze import (PROBES, aggregate_episodes, analyze_genome, analyze_run,
                                       motoneuron_gene_index, permute_motoneurons, resolve_probe)
from neuroevo.metrics.recruitment import random_assignment

TINY = """
name: tiny-analyze
seed: 3
population: 6
generations: 2
task: {name: hold, episodes: 2, duration_s: 1.0, settle_s: 0.2}
encoding: {name: direct, params: {n_inter: 4}}
checkpoint: {interval: 1, keep: 2}
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from neuroevo.config import load_experiment
    from neuroevo.runs.run import start_run
    tmp = tmp_path_factory.mktemp("analyze")
    exp = tmp / "tiny.yaml"
    exp.write_text(TINY)
    cfg = load_experiment(exp)
    start_run(cfg, tmp / "run", progress=False)
    return tmp / "run"


# ---------------------------------------------------------------- reassignment
@pytest.mark.parametrize("opts", [{}, {"masks": True, "evolve_delays": True},
                                  {"dale": False, "input_to_motor": False}])
def test_permutation_moves_each_motoneurons_parameters_whole(opts):
    enc = genomes.make_encoding("direct", n_inter=3, n_cmd=2, **opts)
    rng = np.random.default_rng(5)
    g = enc.random_genomes(rng, 1)[0]
    mus = np.array([1] * 8 + [2] * 8)
    assign = random_assignment(mus, np.random.default_rng(1))
    new = enc.decode(permute_motoneurons(enc, g, assign))
    old = enc.decode(g)
    ni = enc.n_inter
    for i in range(16):                       # old motoneuron i now drives unit assign[i]
        j = ni + int(assign[i])
        for f in ("w", "delay"):
            assert np.array_equal(getattr(new, f)[0][:, j], getattr(old, f)[0][:, ni + i]), (f, i)
        for f in ("bias", "tau_m", "theta"):
            assert getattr(new, f)[0][j] == getattr(old, f)[0][ni + i]
    # the interneurons are untouched
    assert np.array_equal(new.w[0][:, :ni], old.w[0][:, :ni])
    assert np.array_equal(new.bias[0][:ni], old.bias[0][:ni])
    # identity: the same genome
    assert np.array_equal(motoneuron_gene_index(enc, np.arange(16)), np.arange(enc.n_genes))


def test_permuted_network_fires_the_same_spikes_on_the_new_units():
    """Open loop (no plant): the same inputs give motoneuron i's spike train on unit assign[i]."""
    enc = genomes.make_encoding("direct", n_inter=4)
    rng = np.random.default_rng(11)
    g = enc.random_genomes(rng, 1)[0]
    assign = np.random.default_rng(2).permutation(16)
    rates = rng.uniform(0, 150, size=(1, 60, enc.n_in))
    a = genomes.run_network(enc.decode(g), rates)
    b = genomes.run_network(enc.decode(permute_motoneurons(enc, g, assign)), rates)
    assert a.pulses.any()
    for i in range(16):
        assert np.array_equal(b.pulses[0, :, assign[i]], a.pulses[0, :, i])


def test_bad_assignment_refused():
    enc = genomes.make_encoding("direct", n_inter=2)
    with pytest.raises(ValueError):
        motoneuron_gene_index(enc, [0] * 16)


# ---------------------------------------------------------------- aggregate
def _m(rho, thr, minc0, npul, cv):
    base = {"unit_names": ["a", "b"], "rho": rho, "threshold_N": thr, "min_c0_ratio": minc0,
            "n_pulses": npul, "force_cv": cv, "rho_null_975": 0.5, "recruited": [t is not None for t in thr]}
    return {"muscle1": base, "muscle2": dict(base)}


def test_aggregate_episodes_rules():
    eps = [_m(0.2, [1.0, None], {"S": 0.9, "FF": None}, [3, 0], None),
           _m(0.6, [3.0, None], {"S": 0.5, "FF": None}, [4, 1], 0.3),
           _m(None, [8.0, 2.0], {"S": 0.7, "FF": None}, [1, 2], 0.1)]
    a = aggregate_episodes(eps)["muscle1"]
    assert a["rho"] == pytest.approx(0.4)                 # mean of the defined ones
    assert a["threshold_N"] == [3.0, 2.0]                 # median per unit, None left out
    assert a["min_c0_ratio"] == {"S": 0.5, "FF": None}    # minimum per type
    assert a["n_pulses"] == [8, 3]                        # counts summed
    assert a["force_cv"] == pytest.approx(0.2)
    assert a["recruited"] == [True, True]
    assert a["unit_names"] == ["a", "b"] and a["rho_null_975"] == 0.5
    assert aggregate_episodes(eps[:1])["muscle1"] is eps[0]["muscle1"]


# ---------------------------------------------------------------- probes
def test_ramp_probe_is_a_full_ramp_task():
    pr = resolve_probe("ramp")
    assert pr["task"].name == "ramp" and pr["task"].episodes == 1
    assert pr["task"].encoder_noise_sigma == 0.0
    # every key of the task given: a changed default cannot move the probe
    assert set(PROBES["ramp"]["task"]) == set(pr["task_dict"])
    assert resolve_probe(None) is None
    with pytest.raises(UserError, match="unknown probe"):
        resolve_probe("ramps")


# ---------------------------------------------------------------- analyze_run
def test_analyze_run_reproduces_the_logged_cost(run_dir):
    from neuroevo.runs.runlog import read_generations
    res = analyze_run(run_dir, probe="ramp", permutations=2)
    json.dumps(res, allow_nan=False)
    assert res["format"] == "neuroevo-analysis" and res["genome"]["source"] == "checkpoint"
    t = res["task"]
    assert t["matches"] is True and t["cost"] == t["logged_fitness"]
    assert len(t["episodes"]) == 2
    for part in (t, res["probe"]):
        for m in ("muscle1", "muscle2"):
            for k in ("rho", "rho_null_975", "concordance", "threshold_N", "pulse_share",
                      "min_c0_ratio", "switches_per_s", "force_cv"):
                assert k in part[m], (m, k)
            assert len(part[m]["threshold_N"]) == 8
    assert res["probe"]["task"]["name"] == "ramp"
    pm = res["permutations"]
    assert pm["k"] == 2 and len(pm["random"]) == 2
    so = pm["size_order"]
    assert so["delta"] == pytest.approx(so["cost"] - t["cost"], abs=0)
    for r in [so] + pm["random"]:
        a = np.array(r["assignment"])
        assert sorted(a[:8]) == list(range(8)) and sorted(a[8:]) == list(range(8, 16))
    # a given generation's best: the run log's genes and cost
    recs = read_generations(run_dir)
    r0 = analyze_run(run_dir, generation=0, probe=None)
    assert r0["probe"] is None and r0["permutations"] is None
    assert r0["genome"]["genes_sha256"] == recs[0]["best"]["genes_sha256"]
    assert r0["task"]["cost"] == recs[0]["best"]["fitness"] and r0["task"]["matches"]


def test_identity_reassignment_costs_the_same(run_dir):
    """Re-evaluating the genome with its units in their own order changes nothing."""
    from neuroevo.analysis.analyze import _evaluate_costs, _objects
    from neuroevo.runs.run import load_run_config
    from neuroevo.runs import checkpoint as ck
    cfg = load_run_config(run_dir)
    enc, plant = _objects(cfg)
    g = ck.load_latest(run_dir)[1]["hof_genes"][0]
    both = np.stack([g, permute_motoneurons(enc, g, np.arange(16))])
    c = _evaluate_costs(both, enc, cfg.task, plant, cfg.seed, 0, 0, cfg.fitness)
    assert c[0] == c[1]


def test_bad_inputs(run_dir, tmp_path):
    with pytest.raises(UserError, match="unknown probe"):
        analyze_run(run_dir, probe="nope")
    with pytest.raises(UserError, match="permutations"):
        analyze_run(run_dir, permutations=-1)
    # a run folder without a checkpoint
    bare = tmp_path / "bare"
    shutil.copytree(run_dir, bare)
    shutil.rmtree(bare / "checkpoints")
    with pytest.raises(UserError, match="no checkpoints"):
        analyze_run(bare, probe=None)
    # a genome file of another encoding
    from genomes import io as gio
    other = genomes.make_encoding("direct", n_inter=5)
    gio.save_genome(tmp_path / "g.json", other, other.random_genomes(np.random.default_rng(0), 1)[0])
    with pytest.raises(UserError, match="n_inter 5"):
        analyze_run(run_dir, genome_file=tmp_path / "g.json", probe=None)
    from neuroevo.runs.run import load_run_config
    with pytest.raises(UserError, match="genes"):
        analyze_genome(load_run_config(run_dir), np.zeros(7), probe=None)


def test_genome_file_is_analysed_on_generation_0(run_dir, tmp_path):
    from genomes import io as gio
    from neuroevo.runs import checkpoint as ck
    from neuroevo.analysis.analyze import _objects
    from neuroevo.runs.run import load_run_config
    enc, _ = _objects(load_run_config(run_dir))
    g = ck.load_latest(run_dir)[1]["hof_genes"][0]
    gio.save_genome(tmp_path / "best.json", enc, g)
    res = analyze_run(run_dir, genome_file=tmp_path / "best.json", probe=None)
    assert res["genome"]["source"] == "file" and res["genome"]["generation"] == 0
    assert res["task"]["matches"] is None
    assert math.isfinite(res["task"]["cost"])
