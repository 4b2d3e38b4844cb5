"""The size-principle reference controller: wired as documented, and on the ramp
probe it recruits both muscles in size order (issue 10: concordance >= 0.95 and
rho >= 0.8 in both)."""

import numpy as np
import pytest

import genomes
from neuroevo.errors import UserError
from neuroevo.analysis.baselines import BASELINES, make_baseline, size_principle_genes
from neuroevo.config import load_experiment, resolve_encoding, resolve_plant

DEMO = "experiments/demo.yaml"


@pytest.fixture(scope="module")
def demo():
    cfg = load_experiment(DEMO)
    plant = resolve_plant(cfg)
    return cfg, resolve_encoding(cfg, plant), plant


def test_wiring(demo):
    cfg, enc, plant = demo
    g = make_baseline("size-principle", cfg)
    assert g.shape == (enc.n_genes,) and np.all(g >= enc.lower) and np.all(g <= enc.upper)
    net = enc.decode(g)
    ni = enc.n_inter
    names = enc.neuron_names()
    c0 = np.asarray(plant.mu_c0_gf)
    for m, rows in ((1, range(0, 8)), (2, range(8, 16))):
        cols = [ni + u for u in rows]
        w = net.w[0][:, cols]
        # one common drive: every motoneuron of the muscle gets the same weights
        assert np.all(w == w[:, :1])
        assert w.any()
        # thresholds rise with size: bias never rises with C0, and falls from S to FF
        b = net.bias[0][cols]
        order = np.argsort(c0[list(rows)], kind="stable")
        assert np.all(np.diff(b[order]) <= 0) and b[order][0] > b[order][-1]
    # nothing from or to the interneurons; they stay silent (lowest bias)
    assert not net.w[0][enc.n_in:, :].any() and not net.w[0][:, :ni].any()
    assert np.all(net.bias[0][:ni] == enc.params.bias_min_mv)
    drive = [names[j] for j in np.flatnonzero(net.w[0][:, ni])]
    assert "II_1" in drive and "Ia_1" in drive


def test_masks_encoding_gets_masks(demo):
    cfg, _, plant = demo
    enc = genomes.make_encoding("direct", masks=True, evolve_delays=True)
    g = size_principle_genes(enc, plant)
    plain = size_principle_genes(genomes.make_encoding("direct"), plant)
    assert np.array_equal(enc.decode(g).w, genomes.make_encoding("direct").decode(plain).w)


def test_unknown_name_and_unfit_encoding(demo):
    cfg, _, plant = demo
    with pytest.raises(UserError, match="unknown baseline"):
        make_baseline("size", cfg)
    with pytest.raises(UserError, match="input_to_motor"):
        size_principle_genes(genomes.make_encoding("direct", input_to_motor=False), plant)
    assert set(BASELINES) == {"size-principle"}


def test_size_order_on_the_ramp_probe_in_both_muscles(demo):
    from neuroevo.analysis.analyze import analyze_genome
    cfg, _, _ = demo
    res = analyze_genome(cfg, make_baseline("size-principle", cfg), probe="ramp")
    p = res["probe"]
    for m in ("muscle1", "muscle2"):
        assert p[m]["concordance"] >= 0.95, (m, p[m]["concordance"])
        assert p[m]["rho"] >= 0.8, (m, p[m]["rho"])
        assert p[m]["rho"] > p[m]["rho_null_975"]
        # the first recruited is one of the smallest units, the largest recruited is last
        thr = np.array([np.inf if t is None else t for t in p[m]["threshold_N"]])
        size = np.array(p[m]["c0_nominal_gf"])
        assert size[np.argmin(thr)] == size.min()
        rec = np.isfinite(thr)
        assert thr[rec][np.argmax(size[rec])] == thr[rec].max()


def test_graded_pool_size_order_kendall_tau_b():
    """On a graded pool of 40 units a muscle (issue 20) the baseline recruits muscle 1 in
    size order: thresholds never fall as size rises (ties allowed: groups of units come in
    on the same step), and Kendall's tau_b (scipy, ties handled) is clearly positive."""
    from scipy.stats import kendalltau

    from neuroevo.analysis.analyze import analyze_genome
    cfg = load_experiment(DEMO, {"plant.pool": "graded", "plant.pool_units": 40})
    res = analyze_genome(cfg, make_baseline("size-principle", cfg), probe="ramp")
    p = res["probe"]["muscle1"]
    thr = np.array([np.nan if t is None else t for t in p["threshold_N"]])
    size = np.array(p["c0_nominal_gf"])
    assert np.isfinite(thr).all()                              # every unit recruited
    order = np.argsort(size)
    assert np.all(np.diff(thr[order]) >= 0)                    # no reversal
    tau = kendalltau(size, thr)                                # tau_b
    assert tau.statistic > 0.6 and tau.pvalue < 1e-4, tau
