"""Dideriksen et al.'s test in studies (``permutations: K``) and the batched probe paths.

Expectations that do not come from the code under test:

- a genome whose motoneurons are identical copies within each muscle is the same
  genome under every reassignment, so every permuted cost is the original's, bit for
  bit, and the one-sided p is exactly 1 (ties are not "better");
- a genome in which one motoneuron (the one driving muscle 1's largest, FF unit) fires
  and every other is silent holds the limb best where it is: a reassignment that moves
  that motoneuron onto a smaller unit costs more, one that leaves it costs the same bits;
- the random-genome sample, evaluated as one traced population, gives each genome the
  metrics that ``analyze_genome`` gives it alone.
"""
import json

import numpy as np
import pytest
import yaml

from neuroevo.analysis.analyze import analyze_genome
from neuroevo.cli import main
from neuroevo.config import resolve_encoding, resolve_plant, validate_dict
from neuroevo.study.run import _trim, permutation_summary, random_job, run_study
from test_study_run import BASE          # the tiny hold runs of the study tests

STUDY = """\
name: perm-study
base: base.yaml
conditions:
  a: {{}}
  nodesens: {{fitness.weights.desens: 0.0}}
seeds: [1, 2]
reference: a
probe: null
{extra}"""


def _cfg():
    return validate_dict(yaml.safe_load(BASE.format(gens=3)), "tiny")


def _objects(cfg):
    pp = resolve_plant(cfg)
    return pp, resolve_encoding(cfg, pp)


def _motoneuron_genes(enc, m):
    """Gene positions of motoneuron ``m`` (its incoming weights, bias, tau_m), found from
    the gene names, not from the reassignment code."""
    names = enc.gene_names()
    mn = f"mn{m}"                                  # the motoneuron of unit m
    w = [i for i, n in enumerate(names) if n.startswith("w[") and n.endswith(f"->{mn}]")]
    own = [i for i, n in enumerate(names) if n in (f"bias[{mn}]", f"tau_m[{mn}]")]
    return w, own


def test_gene_names_give_each_motoneuron_its_genes():
    cfg = _cfg()
    _, enc = _objects(cfg)
    w0, own0 = _motoneuron_genes(enc, 0)
    w7, own7 = _motoneuron_genes(enc, 7)
    assert len(w0) == len(w7) > 0 and len(own0) == len(own7) == 2
    assert not set(w0 + own0) & set(w7 + own7)


def _identical_motoneurons(enc, pp, rng):
    g = enc.random_genomes(rng, 1)[0].copy()
    mus = np.asarray(pp.mu_muscle)
    for muscle in np.unique(mus):
        units = np.flatnonzero(mus == muscle)
        w_ref, own_ref = _motoneuron_genes(enc, int(units[0]))
        for u in units[1:]:
            w, own = _motoneuron_genes(enc, int(u))
            g[w] = g[w_ref]
            g[own] = g[own_ref]
    return g


def test_identical_motoneurons_every_permutation_same_bits():
    cfg = _cfg()
    pp, enc = _objects(cfg)
    g = _identical_motoneurons(enc, pp, np.random.default_rng(3))
    res = analyze_genome(cfg, g, probe=None, permutations=12, seed=4)
    perm = res["permutations"]
    orig = np.float64(perm["original_cost"]).tobytes()
    assert all(np.float64(r["cost"]).tobytes() == orig for r in perm["random"])
    assert np.float64(perm["size_order"]["cost"]).tobytes() == orig
    s = permutation_summary(perm)
    assert s["k"] == 12 and s["n_random_at_or_below"] == 12
    assert s["p"] == 1.0 and s["beats"] is False
    assert s["random_delta_median"] == 0.0 and s["size_order_delta"] == 0.0


def _one_ff_motoneuron(enc, pp):
    """Every weight 0, every bias at its lower bound, but muscle 1's FF motoneuron at its
    upper bound: that motoneuron fires tonically and drives the largest unit."""
    lo, hi = np.asarray(enc.lower, dtype=float), np.asarray(enc.upper, dtype=float)
    g = np.clip(np.zeros(enc.n_genes), lo, hi)
    names = enc.gene_names()
    for i, n in enumerate(names):
        if n.startswith("bias["):
            g[i] = lo[i]
    mus, typ = np.asarray(pp.mu_muscle), np.asarray(pp.mu_type)
    ff = int(np.flatnonzero((mus == 0) & (typ == typ.max()))[0])
    _, own = _motoneuron_genes(enc, ff)
    for i in own:
        if names[i].startswith("bias["):
            g[i] = hi[i]
    return g, ff


def test_assignment_that_matters():
    cfg = _cfg()
    pp, enc = _objects(cfg)
    g, ff = _one_ff_motoneuron(enc, pp)
    res = analyze_genome(cfg, g, probe=None, permutations=24, seed=0)
    perm = res["permutations"]
    orig = perm["original_cost"]
    stay = moved = 0
    for r in perm["random"]:
        a = r["assignment"]                       # the unit each motoneuron now drives
        if a[ff] == ff:
            assert np.float64(r["cost"]).tobytes() == np.float64(orig).tobytes()
            stay += 1
        else:
            assert r["cost"] > orig, (a[ff], r["cost"], orig)
            moved += 1
    assert moved > 0
    s = permutation_summary(perm)
    assert s["n_random_at_or_below"] == stay
    assert s["p"] == (1 + stay) / 25
    assert s["beats"] == ((1 + stay) / 25 <= 0.05)
    assert s["random_delta_median"] > 0


def test_random_sample_batched_same_bits_as_one_by_one():
    """``random_job`` evaluates its genomes as one traced population on the probe; each
    genome's figures are those ``analyze_genome`` computes for it alone."""
    cfg = _cfg()
    pp, enc = _objects(cfg)
    d = yaml.safe_load(BASE.format(gens=3))
    k, seed = 3, 11
    batched = random_job(validate_dict(d, "x").model_dump(mode="json"), "ramp", k=k, seed=seed)
    genes = enc.random_genomes(np.random.default_rng(seed), k)
    assert len(batched["genomes"]) == k
    for r in range(k):
        alone = _trim(analyze_genome(cfg, genes[r], probe="ramp"))
        one = {m: alone[m] for m in ("muscle1", "muscle2")}
        assert json.dumps(batched["genomes"][r], sort_keys=True) == json.dumps(one, sort_keys=True)


@pytest.fixture(scope="module")
def perm_study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("perm")
    (tmp / "base.yaml").write_text(BASE.format(gens=3))
    (tmp / "study.yaml").write_text(STUDY.format(extra="permutations: 6\n"))
    res = run_study(tmp / "study.yaml", tmp / "out", progress=False)
    return tmp / "out", res


def test_study_reports_the_test_per_run_and_condition(perm_study):
    out, res = perm_study
    rep = json.loads((out / "study.json").read_text())
    assert rep["permutations"] == 6
    for c in ("a", "nodesens"):
        pm = rep["conditions"][c]["permutations"]
        runs = []
        for s in (1, 2):
            a = json.loads((out / "analysis" / c / f"seed_{s}.json").read_text())
            assert a["permutations"] == 6
            runs.append(a["analysis"]["final"]["permutations"])
            # the run's own reanalysis by `neuroevo analyze --permutations 6 --seed S`
            from neuroevo.analysis.analyze import analyze_run
            again = permutation_summary(analyze_run(out / "runs" / c / f"seed_{s}", probe=None,
                                                    permutations=6, seed=s)["permutations"])
            assert again == runs[-1]
        ps = sorted(r["p"] for r in runs)
        assert pm["n"] == 2 and pm["k"] == 6
        assert pm["p"]["median"] == pytest.approx((ps[0] + ps[1]) / 2)
        k = sum(r["p"] <= 0.05 for r in runs)
        assert pm["beats"]["k"] == k and pm["beats"]["n"] == 2
        better = sum(r["size_order_cost"] < r["original_cost"] for r in runs)
        assert pm["size_order_better"]["k"] == better
        for r in runs:
            assert r["p"] == (1 + sum(c <= r["original_cost"] for c in r["random_costs"])) / 7
    lines = (out / "study.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert "perm_p" in header and "perm_size_order_delta" in header
    # the size-ordered reassignment's cost minus the median random one, from the run's own
    # figures (the median of its random costs computed here)
    i_c, i_s, i_d = (header.index(k) for k in ("condition", "seed", "perm_size_minus_random"))
    for line in lines[1:]:
        row = line.split(",")
        a = json.loads((out / "analysis" / row[i_c] / f"seed_{row[i_s]}.json").read_text())
        pr = a["analysis"]["final"]["permutations"]
        want = pr["size_order_cost"] - float(np.median(pr["random_costs"]))
        assert float(row[i_d]) == pytest.approx(want, rel=1e-12, abs=1e-15)
    md = (out / "study.md").read_text()
    assert "Dideriksen" in md and "K = 6" in md


def test_off_by_default_leaves_the_report_as_it_was(perm_study, tmp_path):
    (tmp_path / "base.yaml").write_text(BASE.format(gens=3))
    (tmp_path / "study.yaml").write_text(STUDY.format(extra=""))
    run_study(tmp_path / "study.yaml", tmp_path / "out", progress=False)
    rep = json.loads((tmp_path / "out" / "study.json").read_text())
    assert "permutations" not in rep
    assert all("permutations" not in e for e in rep["conditions"].values())
    a = json.loads((tmp_path / "out" / "analysis" / "a" / "seed_1.json").read_text())
    assert "permutations" not in a and "permutations" not in a["analysis"]["final"]
    assert "perm_p" not in (tmp_path / "out" / "study.csv").read_text()
    assert "Dideriksen" not in (tmp_path / "out" / "study.md").read_text()
    # the runs and their other figures are those of the study with the test on
    on = json.loads((perm_study[0] / "analysis" / "a" / "seed_1.json").read_text())
    final_on = dict(on["analysis"]["final"])
    final_on.pop("permutations")
    assert final_on == a["analysis"]["final"]


@pytest.mark.parametrize("value,words", [
    ("-1", [">= 0"]), ("2.5", ["integer"]), ("true", ["integer"]), ("'4'", ["integer"]),
    ("100000", ["<= 10000"]), ("[3]", ["integer"]),
])
def test_bad_permutations_one_line_exit_2(tmp_path, capsys, value, words):
    (tmp_path / "base.yaml").write_text(BASE.format(gens=3))
    (tmp_path / "study.yaml").write_text(STUDY.format(extra=f"permutations: {value}\n"))
    rc = main(["study", "validate", str(tmp_path / "study.yaml")])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "permutations" in err and all(w in err for w in words), err


def test_permutations_change_the_study_hash_only_when_on(tmp_path):
    from neuroevo.study.schema import parse_study, study_hash
    (tmp_path / "base.yaml").write_text(BASE.format(gens=3))
    h0 = study_hash(parse_study(STUDY.format(extra=""), "s", folder=tmp_path))
    h00 = study_hash(parse_study(STUDY.format(extra="permutations: 0\n"), "s", folder=tmp_path))
    h5 = study_hash(parse_study(STUDY.format(extra="permutations: 5\n"), "s", folder=tmp_path))
    assert h0 == h00 != h5


def test_probe_costs_of_the_reassignments_can_be_left_out():
    """A study reports the reassignments' task costs only, so its analyzer asks for no
    probe costs (``permutation_probe_costs=False``): the same task costs and summary,
    bit for bit, as with them, and no probe figures in the rows."""
    cfg = _cfg()
    pp, enc = _objects(cfg)
    g = enc.random_genomes(np.random.default_rng(3), 1)[0]
    on = analyze_genome(cfg, g, probe="ramp", permutations=5, seed=2)["permutations"]
    off = analyze_genome(cfg, g, probe="ramp", permutations=5, seed=2,
                         permutation_probe_costs=False)["permutations"]
    assert all("probe_cost" in r for r in on["random"] + [on["size_order"]])
    assert not any("probe_cost" in r or "probe_delta" in r
                   for r in off["random"] + [off["size_order"]])
    strip = lambda r: {k: v for k, v in r.items() if not k.startswith("probe_")}  # noqa: E731
    assert [strip(r) for r in on["random"]] == off["random"]
    assert strip(on["size_order"]) == off["size_order"]
    assert permutation_summary(on) == permutation_summary(off)
