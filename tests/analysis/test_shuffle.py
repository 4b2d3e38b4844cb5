"""``analyze --shuffle K`` (issue 20 section 6) on a hand-built genome whose best
assignment is known: every weight 0, every motoneuron silent (bias at its lower bound)
but the one driving muscle 1's FF unit (bias at its upper bound: it fires tonically
whatever the limb does, since no input reaches it).  Scored on effort alone in
``effort_mode: energy`` (each pulse costs its unit's nominal C0), the cost is
proportional to the C0 of the unit that motoneuron drives: the original (on the FF
unit) is the worst assignment, size order (onto the first S unit) the best, and each
shuffle costs ``original * C0[unit] / C0[FF]``, with the seed pool's C0 (S 0.767, FR
3.063, FF 6.107 gf, written out here to 8 digits, not read from the code under test)."""
import numpy as np
import pytest
import yaml

from neuroevo.errors import UserError
from neuroevo.analysis.analyze import SHUFFLE_STREAM, analyze_genome, permute_motoneurons
from neuroevo.config import resolve_encoding, resolve_plant, validate_dict

C0 = [0.76719263] * 5 + [3.06305284] * 2 + [6.10700479]      # muscle 1: 5 S, 2 FR, 1 FF [gf]

BASE = """\
name: shuffle
seed: 5
population: 6
generations: 2
encoding: {name: direct, params: {n_cmd: 2, n_inter: 2}}
task: {name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}
fitness: {mode: weighted, effort_mode: energy,
          weights: {error: 0.0, overshoot: 0.0, desens: 0.0, effort: 1.0, pain: 0.0}}
algorithm: {name: ga, elitism: 1}
"""


def _setup():
    cfg = validate_dict(yaml.safe_load(BASE), "shuffle")
    pp = resolve_plant(cfg)
    enc = resolve_encoding(cfg, pp)
    names = enc.gene_names()
    lo, hi = np.asarray(enc.lower), np.asarray(enc.upper)
    g = np.clip(np.zeros(enc.n_genes), lo, hi)
    for i, n in enumerate(names):                      # found by name, not by unit_gene_index
        if n.startswith("bias["):
            g[i] = hi[i] if n == "bias[mn7]" else lo[i]
    return cfg, enc, g


def test_unit_gene_index_matches_the_gene_names():
    cfg, enc, _ = _setup()
    U = enc.unit_gene_index()
    names = enc.gene_names()
    assert U.shape[0] == 16
    for u in range(16):
        own = sorted(i for i, n in enumerate(names)
                     if n.endswith(f"->mn{u}]") or n in (f"bias[mn{u}]", f"tau_m[mn{u}]"))
        assert sorted(U[u].tolist()) == own
        # one template order: the same presynaptic neuron in the same column
        assert [names[i].replace(f"mn{u}", "mnX") for i in U[u]] == \
               [names[i].replace("mn0", "mnX") for i in U[0]]


def test_shuffle_on_a_genome_where_size_order_is_best():
    cfg, enc, g = _setup()
    res = analyze_genome(cfg, g, probe=None, shuffle=16, seed=2)
    sh = res["shuffle"]
    cost0 = sh["original_cost"]
    assert cost0 > 0 and res["task"]["cost"] == cost0
    # size order moves the firing motoneuron (the only one recruited) onto unit 0, an S unit
    assert sh["size_order_assignment"][7] == 0
    assert sh["size_order_cost"] == pytest.approx(cost0 * C0[0] / C0[7], rel=1e-7)
    assert sh["size_order_delta"] < 0
    n_better = 0
    for a, c, d in zip(sh["assignments"], sh["costs"], sh["delta"]):
        unit = a[7]
        if unit < 8:
            assert c == pytest.approx(cost0 * C0[unit] / C0[7], rel=1e-7)
        assert d == pytest.approx(c - cost0, abs=1e-15) and d <= 0.0
        n_better += unit != 7
        # a shuffle permutes within each muscle
        assert sorted(a[:8]) == list(range(8)) and sorted(a[8:]) == list(range(8, 16))
    assert sh["share_better"] == n_better / 16
    assert sh["delta_median"] == pytest.approx(float(np.median(sh["delta"])))
    assert sh["share_better_than_size_order"] == 0.0        # nothing beats size order
    assert sh["stream"] == [5, SHUFFLE_STREAM, 2]
    # the named stream: the same shuffles again, others with another seed
    again = analyze_genome(cfg, g, probe=None, shuffle=16, seed=2)["shuffle"]
    assert again["assignments"] == sh["assignments"] and again["costs"] == sh["costs"]
    other = analyze_genome(cfg, g, probe=None, shuffle=16, seed=3)["shuffle"]
    assert other["assignments"] != sh["assignments"]


def test_size_order_is_worst_when_the_motoneuron_starts_on_an_s_unit():
    cfg, enc, g = _setup()
    # move the firing motoneuron onto unit 0 (an S unit) by hand: swap mn0's and mn7's bias
    names = enc.gene_names()
    b0, b7 = names.index("bias[mn0]"), names.index("bias[mn7]")
    g[b0], g[b7] = g[b7], g[b0]
    sh = analyze_genome(cfg, g, probe=None, shuffle=8, seed=0)["shuffle"]
    assert sh["size_order_delta"] == 0.0                    # already in size order
    assert all(d >= 0.0 for d in sh["delta"]) and sh["share_better"] == 0.0


def test_identity_and_bad_input():
    cfg, enc, g = _setup()
    assert np.array_equal(permute_motoneurons(enc, g, np.arange(16)), g)
    with pytest.raises(UserError, match="shuffle: expected an integer >= 0"):
        analyze_genome(cfg, g, probe=None, shuffle=-1)
