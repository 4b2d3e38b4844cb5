"""Encodings: registry, bounds, vectorised decode, Dale's law, masks, delays, parameters."""

import numpy as np
import pytest
from pydantic import ValidationError

from genomes import ENCODINGS, DirectEncodingParams, make_encoding, run_network
from neuroevo.errors import UserError

# every registered encoding with a few parameter variants (a new encoding adds its own)
VARIANTS = {
    "direct": [{}, {"dale": False}, {"masks": True, "evolve_delays": True, "n_inter": 5, "n_cmd": 3},
               {"recurrent": False, "input_to_motor": False, "n_inter": 4, "n_mu": 6}],
    "common_drive": [{}, {"order": "sized", "mn_noise_sigma_mV": 1.5},
                     {"order": "sized", "dale": False, "input_to_motor": False, "n_inter": 4,
                      "n_mu": 6, "unit_sizes": [1.0, 2.0, 4.0, 1.0, 3.0, 9.0],
                      "unit_muscle": [1, 1, 1, 2, 2, 2]}],
}
CASES = [(name, p) for name in sorted(ENCODINGS) for p in VARIANTS.get(name, [{}])]
IDS = [f"{n}-{i}" for n in sorted(ENCODINGS) for i in range(len(VARIANTS.get(n, [{}])))]


def test_every_encoding_has_variants_listed():
    assert set(VARIANTS) == set(ENCODINGS)


@pytest.fixture(params=CASES, ids=IDS)
def enc(request):
    name, params = request.param
    return make_encoding(name, **params)


def test_bounds_and_names(enc):
    assert enc.lower.shape == enc.upper.shape == (enc.n_genes,)
    assert enc.lower.dtype == np.float64
    assert np.all(enc.lower < enc.upper)
    names = enc.gene_names()
    assert len(names) == enc.n_genes and len(set(names)) == enc.n_genes


def test_random_genomes_within_bounds_and_seeded(enc):
    g = enc.random_genomes(np.random.default_rng(3), 20)
    assert g.shape == (20, enc.n_genes)
    assert np.all(g >= enc.lower) and np.all(g <= enc.upper)
    assert np.array_equal(g, enc.random_genomes(np.random.default_rng(3), 20))


def test_decode_shapes_dtypes_contiguity(enc):
    net = enc.decode(enc.random_genomes(np.random.default_rng(0), 5))
    n_pre, n_post = net.n_pre, net.n_post
    assert net.n_pop == 5 and net.n_sens == 13
    assert net.n_in == 13 + net.n_cmd and n_pre == net.n_in + net.n_inter
    assert n_post == net.n_inter + net.n_mu and net.mn0 == n_pre
    assert net.w.shape == net.delay.shape == (5, n_pre, n_post)
    assert net.delay.dtype == np.int32 and net.w.dtype == np.float64
    for f in ("bias", "tau_m", "theta", "decay_m", "bias_term", "prop_e", "prop_i"):
        a = getattr(net, f)
        assert a.shape == (5, n_post) and a.dtype == np.float64 and a.flags.c_contiguous, f
    assert net.w.flags.c_contiguous and net.delay.flags.c_contiguous
    assert net.delay.min() >= 1 and net.delay.max() <= net.ring_len - 1
    assert np.all((net.decay_m > 0) & (net.decay_m < 1))
    assert net.cmd_centers.shape == (net.n_cmd,)


def test_batch_decode_equals_row_decode_bitwise(enc):
    g = enc.random_genomes(np.random.default_rng(1), 9)
    batch = enc.decode(g)
    for k in (0, 3, 8):
        one = enc.decode(g[k])
        for f in ("w", "delay", "bias", "tau_m", "theta", "decay_m", "bias_term", "prop_e", "prop_i"):
            assert np.array_equal(getattr(one, f)[0], getattr(batch, f)[k]), f
            assert getattr(one, f)[0].tobytes() == getattr(batch, f)[k].tobytes(), f


def test_out_of_bounds_genes_are_clipped(enc):
    rng = np.random.default_rng(2)
    g = enc.random_genomes(rng, 4)
    span = enc.upper - enc.lower
    wild = g + rng.choice([-3.0, 0.0, 3.0], size=g.shape) * span
    a, b = enc.decode(wild), enc.decode(np.clip(wild, enc.lower, enc.upper))
    for f in ("w", "delay", "bias", "tau_m"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert np.all(a.tau_m > 0)


def test_decode_refuses_nan_and_bad_shape(enc):
    g = enc.random_genomes(np.random.default_rng(0), 2)
    g[1, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        enc.decode(g)
    with pytest.raises(ValueError, match="shape"):
        enc.decode(np.zeros((2, enc.n_genes + 1)))


def test_params_round_trip(enc):
    d = enc.to_dict()
    again = type(enc).from_dict(d)
    assert again == enc and again.to_dict() == d and again.n_genes == enc.n_genes
    assert make_encoding(enc.name, **d) == enc


def test_decoded_networks_run(enc):
    net = enc.decode(enc.random_genomes(np.random.default_rng(4), 6))
    run = run_network(net, np.full((6, 30, net.n_in), 40.0))
    assert run.counts.shape == (6, net.n_neurons) and run.pulses.shape == (6, 30, net.n_mu)
    assert run.counts[:, :net.n_in].sum() > 0


# ---- registry ------------------------------------------------------------------------

def test_unknown_encoding_lists_known_names():
    with pytest.raises(UserError, match=r"unknown encoding 'neat'.*known: common_drive, direct"):
        make_encoding("neat")


@pytest.mark.parametrize("bad,where", [({"n_inter": -1}, "n_inter"), ({"bogus": 1}, "bogus"),
                                       ({"tau_m_min_ms": 60.0}, "tau_m"),
                                       ({"delay_substeps": 9, "max_delay": 3}, "delay_substeps"),
                                       ({"dale": "perhaps"}, "dale")])
def test_bad_parameters_one_line(bad, where):
    with pytest.raises(UserError, match=where) as e:
        make_encoding("direct", **bad)
    assert "\n" not in str(e.value)


def test_params_model_forbids_extra_and_is_frozen():
    with pytest.raises(ValidationError):
        DirectEncodingParams(foo=1)
    p = DirectEncodingParams()
    with pytest.raises(ValidationError):
        p.n_inter = 3


# ---- direct encoding specifics --------------------------------------------------------

def test_direct_default_sizes():
    enc = make_encoding("direct")
    # 16 inter x (19 inputs + 15 other inter) + 16 mn x (19 + 16) = 544 + 560 connections
    assert enc.n_conn == 1104
    assert enc.n_genes == 1104 + 32 + 32 + 16


def test_direct_template_no_autapses_and_switches():
    enc = make_encoding("direct", n_inter=4, n_cmd=2)
    n_in = enc.n_in
    for a in range(4):
        assert not enc.conn[n_in + a, a]
    assert enc.conn[:n_in, :].all()  # inputs reach inter and motoneurons
    enc2 = make_encoding("direct", n_inter=4, n_cmd=2, recurrent=False, input_to_motor=False)
    assert not enc2.conn[n_in:, :4].any() and not enc2.conn[:n_in, 4:].any()
    net = enc2.decode(enc2.upper)
    assert not net.w[0, :n_in, 4:].any() and not net.w[0, n_in:, :4].any()


def test_dale_law_one_sign_per_presynaptic_neuron():
    enc = make_encoding("direct", dale=True)
    g = enc.random_genomes(np.random.default_rng(7), 30)
    net = enc.decode(g)
    w = net.w
    assert np.all(w[:, :net.n_in, :] >= 0)  # afferents and command neurons excite
    sign_genes = g[:, enc.slices["sign"]]
    for a in range(net.n_inter):
        out = w[:, net.n_in + a, :]
        exc = sign_genes[:, a] > 0
        assert np.all(out[exc] >= 0) and np.all(out[~exc] <= 0)
    assert (w < 0).any() and (w > 0).any()
    # without Dale, one neuron's outgoing weights take both signs
    enc2 = make_encoding("direct", dale=False)
    w2 = enc2.decode(enc2.random_genomes(np.random.default_rng(7), 5)).w
    assert ((w2[:, 0, :] > 0).any(axis=1) & (w2[:, 0, :] < 0).any(axis=1)).all()


def test_mask_genes_remove_connections():
    enc = make_encoding("direct", masks=True)
    g = enc.random_genomes(np.random.default_rng(8), 4)
    net = enc.decode(g)
    m = g[:, enc.slices["mask"]] > 0
    vals = net.w[:, enc.pre_idx, enc.post_idx]
    assert np.all(vals[~m] == 0) and np.all(vals[m] != 0)


def test_delay_genes_round_to_bounded_integers():
    enc = make_encoding("direct", evolve_delays=True, max_delay=4)
    g = enc.random_genomes(np.random.default_rng(9), 3)
    sl = enc.slices["delay"]
    g[0, sl.start] = 2.4
    g[0, sl.start + 1] = 2.6
    g[0, sl.start + 2] = 99.0
    net = enc.decode(g)
    d = net.delay[:, enc.pre_idx, enc.post_idx]
    assert d[0, :3].tolist() == [2, 3, 4]
    assert d.min() >= 1 and d.max() <= 4 and len(np.unique(d)) == 4


def test_gene_names_address_the_weights():
    enc = make_encoding("direct", dale=False)
    names = enc.gene_names()
    g = np.zeros(enc.n_genes)
    g[names.index("w[cmd0->mn3]")] = 7.5
    g[names.index("w[Ia_1->in2]")] = -2.5
    g[names.index("bias[mn0]")] = 12.0
    g[names.index("tau_m[in1]")] = 33.0
    net = enc.decode(g)
    cmd0, ia1 = 13, 0
    assert net.w[0, cmd0, net.n_inter + 3] == 7.5 and net.w[0, ia1, 2] == -2.5
    assert np.count_nonzero(net.w) == 2
    assert net.bias[0, net.n_inter] == 12.0 and net.tau_m[0, 1] == pytest.approx(0.033)
