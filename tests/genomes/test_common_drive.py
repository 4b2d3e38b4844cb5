"""The common_drive encoding: decoded arrays against hand computations, the recruitment order
of hand-built beta > 0, = 0, < 0 genomes counted from the spike raster (first spike per
motoneuron), the unit gene index, the plant check and NIR export."""

import warnings

import numpy as np
import pytest

import genomes
from neuroevo.errors import UserError
from genomes import make_encoding, run_network


def _genes(enc, **named):
    """Genes at their lower bounds, with the named ones set (``named``: gene name -> value)."""
    g = enc.lower.copy()
    names = enc.gene_names()
    for k, v in named.items():
        g[names.index(k)] = v
    return g


def test_decode_by_hand():
    enc = make_encoding("common_drive", n_cmd=2, n_inter=2)
    assert enc.unit_muscle.tolist() == [0] * 8 + [1] * 8
    g = _genes(enc, **{"drive[m1<-cmd0]": 10.0, "drive[m2<-in1]": 5.0, "sign[in1]": -0.5,
                       "sign[in0]": 0.5, "drive[m1<-in0]": 2.0,
                       "gain[mn0]": 0.5, "gain[mn3]": 0.8, "gain[mn9]": 0.25,
                       "threshold[mn0]": 7.0, "threshold[mn9]": -3.0,
                       "tau_m[m1]": 12.0, "tau_m[m2]": 30.0, "w[Ia_1->in0]": 4.0})
    net = enc.decode(g)
    n_in, ni = 13 + 2, 2
    cmd0, in0, in1 = 13, n_in, n_in + 1
    w = net.w[0]
    assert w[cmd0, ni + 0] == 10.0 * 0.5
    assert w[cmd0, ni + 3] == pytest.approx(10.0 * 0.8)
    assert w[in0, ni + 3] == pytest.approx(2.0 * 0.8)
    assert w[in1, ni + 9] == -5.0 * 0.25           # inhibitory interneuron: sign -1
    assert w[cmd0, ni + 9] == 0.0 and w[in1, ni + 0] == 0.0   # the other muscle's drive
    assert w[0, 0] == 4.0                          # Ia_1 -> in0, the direct encoding's genes
    # every motoneuron of muscle 1 gets the same drive vector, scaled by its gain
    gains = g[enc.slices["gain"]]
    col = w[:, ni:ni + 8] / np.where(gains[:8] > 0, gains[:8], np.inf)
    assert np.allclose(col[:, [0, 3]], col[:, [3, 0]])
    assert net.bias[0, ni + 0] == 20.0 - 7.0 and net.bias[0, ni + 9] == 20.0 + 3.0
    assert net.bias[0, ni + 1] == 20.0 - (-10.0)   # threshold at its lower bound
    assert np.all(net.tau_m[0, ni:ni + 8] == 12e-3) and np.all(net.tau_m[0, ni + 8:] == 30e-3)
    assert enc.n_genes == len(enc.gene_names())


def test_sized_thresholds_by_hand():
    enc = make_encoding("common_drive", order="sized", n_mu=8, n_inter=0,
                        unit_sizes=[1, 2, 4, 8, 3, 3, 6, 12], unit_muscle=[1, 1, 1, 1, 2, 2, 2, 2])
    g = _genes(enc, **{"theta0[m1]": 5.0, "beta[m1]": 0.5, "theta0[m2]": 6.0, "beta[m2]": -1.0})
    thr = enc.thresholds(g)[0]
    assert thr.tolist() == pytest.approx([5.0, 7.0710678118654755, 10.0, 14.142135623730951,
                                          6.0, 6.0, 3.0, 1.5])
    assert enc.decode(g).bias[0].tolist() == pytest.approx([20.0 - t for t in thr])
    rep = enc.order_report(g)
    assert rep["beta"] == {"muscle1": 0.5, "muscle2": -1.0}
    assert rep["theta0_mv"] == {"muscle1": 5.0, "muscle2": 6.0}


def _onsets(enc, g, ramp_hz=800.0, n_steps=400):
    """First spike sub-step of every motoneuron under a command-0 rate ramping 0 -> ramp_hz."""
    net = enc.decode(g)
    rates = np.zeros((1, n_steps, net.n_in))
    rates[0, :, net.n_sens] = np.linspace(0.0, ramp_hz, n_steps)
    sp = run_network(net, rates, record_spikes=True, parallel=False).spikes[0][:, net.mn0:]
    first = np.array([np.flatnonzero(sp[:, m])[0] if sp[:, m].any() else -1 for m in range(net.n_mu)])
    assert np.all(first >= 0), first
    return first


GRADED = [1.0, 1.39, 1.93, 2.68, 3.73, 5.18, 7.2, 10.0]


@pytest.mark.parametrize("beta", [0.5, 0.0, -0.5])
def test_beta_sets_the_recruitment_order_on_a_graded_pool(beta):
    """Equal gains, one shared drive from a ramping input: onsets ascend with size (beta > 0),
    coincide (beta = 0), descend (beta < 0); sizes graded 10-fold, as Fuglevand et al. 1993."""
    enc = make_encoding("common_drive", order="sized", n_inter=0, n_cmd=1, n_mu=16, t_ref_ms=2,
                        unit_sizes=GRADED + GRADED, unit_muscle=[1] * 8 + [2] * 8)
    named = {f"gain[mn{m}]": 1.0 for m in range(16)}
    named.update({"drive[m1<-cmd0]": 5.0, "drive[m2<-cmd0]": 5.0, "tau_m[m1]": 10.0,
                  "tau_m[m2]": 10.0, "theta0[m1]": 3.0, "theta0[m2]": 3.0,
                  "beta[m1]": beta, "beta[m2]": beta})
    first = _onsets(enc, _genes(enc, **named))
    for mus in (first[:8], first[8:]):
        d = np.diff(mus)   # the units in size order
        if beta > 0:
            assert np.all(d > 0), mus
        elif beta < 0:
            assert np.all(d < 0), mus
        else:
            assert np.all(d == 0), mus


@pytest.mark.parametrize("beta", [0.5, 0.0, -0.5])
def test_beta_on_the_seed_pool_orders_the_three_sizes(beta):
    """The seed pool (5 S, 2 FR, 1 FF per muscle, sizes tied within a type): S, FR, FF onsets."""
    enc = make_encoding("common_drive", order="sized", n_inter=0, n_cmd=1)
    named = {f"gain[mn{m}]": 1.0 for m in range(16)}
    named.update({"drive[m1<-cmd0]": 5.0, "drive[m2<-cmd0]": 5.0, "tau_m[m1]": 10.0,
                  "tau_m[m2]": 10.0, "theta0[m1]": 3.0, "theta0[m2]": 3.0,
                  "beta[m1]": beta, "beta[m2]": beta})
    first = _onsets(enc, _genes(enc, **named))
    for mus in (first[:8], first[8:]):
        s, fr, ff = mus[:5], mus[5:7], mus[7]
        assert len(set(s)) == 1 and len(set(fr)) == 1      # tied sizes: one onset per type
        if beta > 0:
            assert s[0] < fr[0] < ff
        elif beta < 0:
            assert s[0] > fr[0] > ff
        else:
            assert s[0] == fr[0] == ff


def test_free_thresholds_order_the_onsets():
    enc = make_encoding("common_drive", n_inter=0, n_cmd=1)
    thr = [9.0, 3.0, 6.0, 12.0, 4.0, 5.0, 7.0, 8.0]
    named = {f"gain[mn{m}]": 1.0 for m in range(16)}
    named.update({f"threshold[mn{m}]": t for m, t in enumerate(thr)})
    named.update({f"threshold[mn{8 + m}]": t for m, t in enumerate(thr)})
    named.update({"drive[m1<-cmd0]": 5.0, "drive[m2<-cmd0]": 5.0, "tau_m[m1]": 10.0, "tau_m[m2]": 10.0})
    first = _onsets(enc, _genes(enc, **named))
    assert np.array_equal(np.argsort(first[:8], kind="stable"), np.argsort(thr, kind="stable"))


@pytest.mark.parametrize("order", ["free", "sized"])
def test_unit_gene_index_moves_a_motoneuron(order):
    enc = make_encoding("common_drive", order=order)
    U = enc.unit_gene_index()
    assert U.shape == (16, 2 if order == "free" else 1) and U.dtype == np.int64
    assert np.array_equal(enc.unit_gene_index(16), U)
    names = enc.gene_names()
    assert [names[i] for i in U[3]] == (["gain[mn3]", "threshold[mn3]"] if order == "free" else ["gain[mn3]"])
    with pytest.raises(ValueError, match="12 motor units"):
        enc.unit_gene_index(12)
    g = enc.random_genomes(np.random.default_rng(0), 1)[0]
    perm = np.arange(16)
    perm[:8] = [3, 0, 1, 2, 7, 6, 5, 4]            # within muscle 1
    g2 = g.copy()
    g2[U] = g[U[perm]]                             # unit u gets the motoneuron genes of perm[u]
    a, b = enc.decode(g), enc.decode(g2)
    ni = enc.n_inter
    assert np.array_equal(b.w[0][:, ni:], a.w[0][:, ni + perm])
    if order == "free":
        assert np.array_equal(b.bias[0, ni:], a.bias[0, ni + perm])
    else:                                          # thresholds stay with the unit's size
        assert np.array_equal(b.bias[0, ni:], a.bias[0, ni:])
    assert np.array_equal(b.w[0][:, :ni], a.w[0][:, :ni])
    # analyze's reassignment: unit i's motoneuron moves to unit assign[i]
    assign = np.argsort(perm)                      # unit perm[u]'s motoneuron goes to unit u
    assert np.array_equal(g[enc.motoneuron_gene_index(assign)], g2)
    with pytest.raises(ValueError, match="permutation"):
        enc.motoneuron_gene_index(np.zeros(16, dtype=int))


def test_bad_parameters_name_the_key():
    with pytest.raises(UserError, match=r"order: Input should be 'free' or 'sized'"):
        make_encoding("common_drive", order="random")
    with pytest.raises(UserError, match="masks"):
        make_encoding("common_drive", masks=True)
    with pytest.raises(UserError, match="unit_sizes: expected n_mu = 16 values"):
        make_encoding("common_drive", unit_sizes=[1.0, 2.0])
    with pytest.raises(UserError, match="beta_min must be < beta_max"):
        make_encoding("common_drive", beta_min=1.0, beta_max=0.0)


def test_check_plant_refuses_other_sizes_or_muscles():
    from plant import PlantParams

    pp = PlantParams()
    make_encoding("common_drive", order="sized").check_plant(pp)       # the seed pool: fine
    other = make_encoding("common_drive", order="sized", unit_sizes=list(range(1, 17)))
    with pytest.raises(UserError, match=r"^encoding.params.unit_sizes: the plant's nominal C0"):
        other.check_plant(pp)
    make_encoding("common_drive", order="free", unit_sizes=list(range(1, 17))).check_plant(pp)
    swapped = make_encoding("common_drive", unit_muscle=[2] * 8 + [1] * 8)
    with pytest.raises(UserError, match=r"^encoding.params.unit_muscle"):
        swapped.check_plant(pp)


def test_nir_export_records_the_factors_and_warns_of_noise():
    """The graph is the equivalent network (tests/export checks its spikes); beside it the
    metadata hold the factors (gains, thresholds, beta) and, with noise, what was left out."""
    import json

    from neuroevo.export import NIRExportWarning, genome_to_nir

    enc = make_encoding("common_drive", order="sized", t_ref_ms=0)
    g = enc.random_genomes(np.random.default_rng(1), 1)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        graph = genome_to_nir(enc, g)
    assert graph.metadata["exact"]
    cd = json.loads(graph.metadata["common_drive"])
    assert cd["order"] == "sized" and cd["beta"]["muscle1"] == g[enc.slices["beta"]][0]
    assert cd["threshold_mv"] == pytest.approx(enc.thresholds(g)[0].tolist())
    noisy = make_encoding("common_drive", order="sized", t_ref_ms=0, mn_noise_sigma_mV=1.0)
    with pytest.warns(NIRExportWarning, match="motoneuron noise"):
        graph2 = genome_to_nir(noisy, g)
    assert not graph2.metadata["exact"]
    assert json.loads(graph2.metadata["mn_noise"])["mn_noise_sigma_mV"] == 1.0
    assert genomes.ENCODINGS["common_drive"] is type(enc)
