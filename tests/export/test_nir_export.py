"""NIR export (neuroevo.export, docs/export.md): round trip, an independent interpreter, the CLI.

The reference for "the network's spike raster" is the workbench itself:
``genomes.run_network`` fed with the input rates of a closed-loop episode
recorded by ``neuroevo.sim.evaluate(..., trace_individuals=[0])`` (the
reconstruction is checked against the trace's per-step spike counts).  The
NIR side is ``tests/export/nir_interpreter.py``, written from NIR's node
equations without ``genomes/``.

Genome files in ``data/`` are the best of two short runs of experiments/hold.yaml
(``neuroevo run experiments/hold.yaml --generations 40 --seed 5 --out RUN`` with
``--set encoding.params.t_ref_ms=0`` for ``hold_tref0_genome.json``; without it,
i.e. t_ref = 2 ms, for ``hold_tref2_genome.json``).
"""
from __future__ import annotations

import importlib.util
import json
import math
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import nir

import genomes
from genomes.io import load_genome, save_genome
from neuroevo.cli import main
from neuroevo.export import NIRExportWarning, controller_to_nir, export_run, genome_to_nir, write_nir
from nir_interpreter import NIRInterpreter

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DATA = HERE / "data"
DURATION_S = 2.0


# --------------------------------------------------------------------------- recorded episodes
def record_episode(enc, genes, seed=3, duration_s=DURATION_S):
    """A closed-loop hold episode of ``genes``: ``(net, rates (n_steps, n_in), raster (n_sub, n_neurons))``.

    ``rates``: the encoders' input rates of every plant step, rebuilt from the
    trace (plant_init's afferents at step 0, then the afferents after each
    step; the command code of the target); ``raster``: ``run_network`` on them.
    """
    from genomes.encoders import command_rates_np
    from neuroevo.sim.evaluate import evaluate, task_plant
    from neuroevo.sim.tasks import make_task
    from plant import PlantParams
    from plant.layout import NJS, NMO, NMS, N_SENS
    from plant.step import plant_init

    task = make_task({"name": "hold", "duration_s": duration_s, "episodes": 1, "settle_s": 0.5})
    pp = task_plant(task, PlantParams())
    m = evaluate(np.asarray(genes)[None], enc, task, pp, seed, 0, trace_individuals=[0])
    tr = m.trace[0]
    ep = task.make_episodes(seed, 0, float(pp.dt_s))
    ka = pp.kernel_arrays()
    js, ms, mo, sens = np.zeros(NJS), np.zeros((NMS, pp.n_mu)), np.zeros((2, NMO)), np.zeros(N_SENS)
    plant_init(ka.pj, ka.pmu, ka.pm, ep.theta0[0], ep.omega0[0], js, ms, mo, sens)
    net = enc.decode(np.asarray(genes)[None])
    cmd = command_rates_np(tr["target"][0], net.cmd_centers, net.cmd_width, net.cmd_rate_max,
                           net.cmd_rate_base)
    rates = np.concatenate([np.vstack([sens[None], tr["afferents"][0][:-1]]), cmd], axis=1)
    raster = genomes.run_network(net, rates[None], record_spikes=True).spikes[0]
    per_step = raster.reshape(-1, net.substeps, raster.shape[1]).sum(axis=1)
    # the rebuilt inputs drive exactly the closed loop's network
    assert np.array_equal(per_step[:, :net.n_sens], tr["sensory_spikes"][0])
    assert np.array_equal(per_step[:, net.n_sens:net.n_in], tr["command_spikes"][0])
    assert np.array_equal(per_step[:, net.mn0:], tr["mn_spikes"][0])
    assert raster.shape[0] == round(duration_s / net.dt_n)
    return net, rates, raster


def workbench_membrane(net, rates):
    """``(v, raster)`` per sub-step from ``genomes.network.network_substep`` stepped by hand."""
    from genomes.encoders import encoder_increments
    from genomes.network import alloc_state, network_reset, network_substep

    st = alloc_state(net, 1)
    ph, v, ie, ii, rf, re_, ri, spk, inc = (x[0] for x in (st.phase, st.v, st.i_e, st.i_i, st.refr,
                                                             st.ring_e, st.ring_i, st.spk, st.inc))
    network_reset(ph, v, ie, ii, rf, re_, ri, spk, net.v_reset)
    n_sub = rates.shape[0] * net.substeps
    vs, rast = np.zeros((n_sub, net.n_post)), np.zeros((n_sub, net.n_neurons), dtype=np.uint8)
    zero = np.zeros(net.n_in)
    t = 0
    for step in range(rates.shape[0]):
        encoder_increments(rates[step, :net.n_sens], rates[step, net.n_sens:], net.dt_n, zero, inc)
        for _ in range(net.substeps):
            network_substep(t, inc, ph, v, ie, ii, rf, re_, ri, spk, net.w[0], net.delay[0],
                            net.decay_m[0], net.bias_term[0], net.prop_e[0], net.prop_i[0],
                            net.theta[0], net.decay_e, net.decay_i, net.v_reset, net.n_ref)
            vs[t], rast[t] = v, spk
            t += 1
    return vs, rast


def interpret(graph, net, raster, record_state=()):
    return NIRInterpreter(graph, net.dt_n).run(
        {"input": raster[:, :net.n_in].astype(np.float64)},
        record=["inter", "motor", "output"], record_state=list(record_state))


def _read_back(tmp_path, graph, name="c.nir"):
    path = write_nir(tmp_path / name, graph)
    return nir.read(path)


@pytest.fixture(scope="module")
def tref0():
    rec = load_genome(DATA / "hold_tref0_genome.json")
    assert rec.encoding.params.t_ref_ms == 0.0
    net, rates, raster = record_episode(rec.encoding, rec.genes)
    return rec, net, rates, raster


# --------------------------------------------------------------------------- the graph itself
def test_gains_and_parameters_are_the_derived_values():
    """Every parameter against a value computed here from the genes and the textbook formulas."""
    enc = genomes.make_encoding("direct", t_ref_ms=0)
    g = enc.random_genomes(np.random.default_rng(7), 1)[0]
    G = genome_to_nir(enc, g)
    dt, n_in, ni = 1e-3, enc.n_in, enc.n_inter
    tau_m = g[enc.slices["tau_m"]] * 1e-3
    bias = g[enc.slices["bias"]]
    for s, tau_s in (("exc", 5e-3), ("inh", 10e-3)):
        li = G.nodes[f"syn_{s}"]
        assert np.all(li.tau == tau_s) and np.all(li.v_leak == 0.0)
        # one step of input u into tau dI/dt = -I + r u, held: I += r (1 - e^{-dt/tau}) u = u
        np.testing.assert_allclose(li.r * (1 - math.exp(-dt / tau_s)), 1.0, rtol=1e-14)
        # textbook propagator of an exponential current into the membrane over dt
        d_m, d_s = np.exp(-dt / tau_m), math.exp(-dt / tau_s)
        P = tau_s / (tau_s - tau_m) * (d_s - d_m)
        gain = P / (1 - d_m)
        gi, gm = G.nodes[f"gain_{s}_inter"].weight, G.nodes[f"gain_{s}_motor"].weight
        np.testing.assert_allclose(np.diag(gi[:, :ni]), gain[:ni], rtol=1e-9)
        np.testing.assert_allclose(np.diag(gm[:, ni:]), gain[ni:], rtol=1e-9)
        assert np.count_nonzero(gi) == ni and np.count_nonzero(gm) == enc.n_mu
    for pop, sl in (("inter", slice(0, ni)), ("motor", slice(ni, None))):
        lif = G.nodes[pop]
        np.testing.assert_array_equal(lif.tau, tau_m[sl])
        np.testing.assert_array_equal(lif.v_leak, bias[sl])
        assert np.all(lif.r == 1.0) and np.all(lif.v_reset == 0.0)
        assert np.all(lif.v_threshold < 20.0) and np.all(np.nextafter(lif.v_threshold, np.inf) == 20.0)
    # weights: Dale (inputs excitatory), magnitudes from the genes, by post then pre
    wg = g[enc.slices["w"]]
    sign_inter = np.where(g[enc.slices["sign"]] > 0, 1.0, -1.0)
    W_in = G.nodes["w_exc_input_d1"].weight            # (n_post, n_in)
    k = 0
    for i in range(enc.n_post):
        for j in range(enc.n_pre):
            if not enc.conn[j, i]:
                continue
            if j < n_in:
                assert W_in[i, j] == wg[k]
            else:
                a = j - n_in
                s = "exc" if sign_inter[a] > 0 else "inh"
                other = "inh" if s == "exc" else "exc"
                val = wg[k] * sign_inter[a]
                assert G.nodes[f"w_{s}_inter_d1"].weight[i, a] == (val if wg[k] != 0 else 0.0)
                if f"w_{other}_inter_d1" in G.nodes:
                    assert G.nodes[f"w_{other}_inter_d1"].weight[i, a] == 0.0
            k += 1
    assert k == enc.n_conn
    assert np.all(G.nodes["delay_exc_d1"].delay == dt)
    m = G.metadata
    assert m["dt"] == dt and m["exact"] and m["n_ref"] == 0 and m["integration"] == "zoh"
    assert list(m["presynaptic_sign"][:n_in]) == [1] * n_in
    assert list(m["presynaptic_sign"][n_in:]) == sign_inter.astype(int).tolist()
    units = json.loads(m["motor_units"])
    assert [u["type"] for u in units[:8]] == ["S"] * 5 + ["FR"] * 2 + ["FF"]
    assert [u["muscle"] for u in units] == [1] * 8 + [2] * 8
    names = json.loads(G.nodes["input"].metadata["names"])
    assert names[:2] == ["Ia_1", "Ia_2"] and names[13:] == [f"cmd{c}" for c in range(6)]
    enc_meta = json.loads(m["encoders"])
    assert enc_meta["command"]["center_rad"][-1] == pytest.approx(math.pi)


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    return type(a)(b) == a if not isinstance(a, str) else a == b


@pytest.mark.parametrize("params", [{}, {"t_ref_ms": 0.0, "evolve_delays": True, "dale": False}],
                         ids=["default", "delays_signed"])
def test_round_trip_gives_every_parameter_and_edge_back(tmp_path, params):
    enc = genomes.make_encoding("direct", **params)
    g = enc.random_genomes(np.random.default_rng(1), 1)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NIRExportWarning)
        G = genome_to_nir(enc, g, metadata={"note": "round trip", "x": [1, 2]})
    H = _read_back(tmp_path, G)
    assert list(H.edges) == list(G.edges)
    assert set(H.nodes) == set(G.nodes)
    for name, node in G.nodes.items():
        back = H.nodes[name]
        assert type(back) is type(node), name
        for f in node.__dataclass_fields__:
            if f in ("input_type", "output_type"):
                continue
            assert _same(getattr(node, f), getattr(back, f)), (name, f)
        assert all(np.array_equal(node.input_type[k], back.input_type[k]) for k in node.input_type)
        assert all(np.array_equal(node.output_type[k], back.output_type[k]) for k in node.output_type)
    assert _same(G.metadata, H.metadata)
    assert json.loads(H.metadata["source"]) == {"note": "round trip", "x": [1, 2]}
    if params.get("evolve_delays"):
        delays = sorted({n.metadata["delay_steps"] for n in H.nodes.values() if isinstance(n, nir.Delay)})
        assert delays == list(range(1, 6))        # every delay 1..max_delay has its group
        assert any(k.startswith("w_inh_input") for k in H.nodes)  # signed per connection


def test_round_trip_detects_a_changed_value(tmp_path):
    """The comparison above is not vacuous: an altered file is seen as different."""
    import h5py
    enc = genomes.make_encoding("direct", t_ref_ms=0)
    G = genome_to_nir(enc, enc.random_genomes(np.random.default_rng(2), 1)[0])
    path = write_nir(tmp_path / "a.nir", G)
    with h5py.File(path, "r+") as f:
        f["node/nodes/motor/v_leak"][3] += 1e-12
    H = nir.read(path)
    assert not _same(G.nodes["motor"].v_leak, H.nodes["motor"].v_leak)
    assert _same(G.nodes["inter"].v_leak, H.nodes["inter"].v_leak)


# --------------------------------------------------------------------------- exact replay, t_ref = 0
def test_interpreter_reproduces_the_spike_raster_exactly(tmp_path, tref0, record_property):
    rec, net, rates, raster = tref0
    H = _read_back(tmp_path, genome_to_nir(rec.encoding, rec.genes))
    assert H.metadata["exact"]
    out = interpret(H, net, raster, record_state=["inter", "motor"])
    ni = net.n_inter
    inter_ref, motor_ref = raster[:, net.n_in:net.mn0], raster[:, net.mn0:]
    # a controller that does something: every population fires, over 2 s
    assert raster.shape[0] == 2000 and inter_ref.sum() > 100 and motor_ref.sum() > 100
    assert np.array_equal(out["inter"], inter_ref)
    assert np.array_equal(out["motor"], motor_ref)
    assert np.array_equal(out["output"], motor_ref)
    # membrane potentials agree to rounding (the only difference: the order of the float operations)
    v_ref, rast2 = workbench_membrane(net, rates)
    assert np.array_equal(rast2, raster)
    dv = max(np.abs(out["state:inter"] - v_ref[:, :ni]).max(), np.abs(out["state:motor"] - v_ref[:, ni:]).max())
    record_property("max_abs_dv_mV", float(dv))
    print(f"t_ref 0: {int(inter_ref.sum())} interneuron + {int(motor_ref.sum())} motoneuron spikes "
          f"identical; max |dv| = {dv:.3g} mV")
    assert dv < 1e-9


@pytest.mark.parametrize("seed,params", [(0, {}), (4, {"evolve_delays": True}),
                                         (5, {"dale": False, "evolve_delays": True})])
def test_interpreter_exact_for_random_controllers(tmp_path, seed, params):
    """Random genomes: delays 1..5 grouped, signed weights without Dale's law."""
    enc = genomes.make_encoding("direct", t_ref_ms=0, **params)
    g = enc.random_genomes(np.random.default_rng(seed), 1)[0]
    net, rates, raster = record_episode(enc, g, duration_s=1.0)
    out = interpret(_read_back(tmp_path, genome_to_nir(enc, g)), net, raster)
    assert raster[:, net.n_in:].sum() > 100
    assert np.array_equal(out["inter"], raster[:, net.n_in:net.mn0])
    assert np.array_equal(out["motor"], raster[:, net.mn0:])


def test_a_potential_exactly_at_threshold_fires_in_both():
    """v == theta fires in the workbench (>=); NIR's rule is v > v_threshold.  With
    tau_m = dt / ln 2 (decay exactly 0.5) and bias 40 mV, v is exactly 20.0 mV after
    every step from reset: the workbench fires every step, and so must the graph."""
    dt = 1e-3
    net = genomes.build_network_arrays(
        np.zeros((1, 14, 2)), np.ones((1, 14, 2), dtype=np.int32), np.array([[40.0, 39.0]]),
        dt / math.log(2.0), 20.0, n_sens=13, n_cmd=1, n_inter=0, n_mu=2, tau_e=5e-3,
        tau_i=10e-3, t_ref=0.0)
    assert net.bias_term[0, 0] == 20.0 and net.decay_m[0, 0] == 0.5   # the premise, exactly
    raster = genomes.run_network(net, np.zeros((1, 3, 14)), record_spikes=True).spikes[0]
    assert raster[:, 14].all() and raster[:, 15].sum() == 15          # 19.5, 29.25 -> every 2nd
    out = NIRInterpreter(controller_to_nir(net), dt).run({"input": raster[:, :14].astype(float)},
                                                         record=["motor"])
    assert np.array_equal(out["motor"], raster[:, 14:])


def test_the_interpreter_is_not_lenient(tmp_path, tref0):
    """Break one gain, or drop a delay step: the raster differs (the exact test can fail)."""
    rec, net, rates, raster = tref0
    G = genome_to_nir(rec.encoding, rec.genes)
    G.nodes["gain_exc_motor"].weight[G.nodes["gain_exc_motor"].weight != 0] = 1.0  # no ZOH gain
    out = interpret(G, net, raster)
    assert not np.array_equal(out["motor"], raster[:, net.mn0:])
    G = genome_to_nir(rec.encoding, rec.genes)
    G.nodes["delay_exc_d1"].delay[:] = 2e-3
    out = interpret(G, net, raster)
    assert not np.array_equal(out["inter"], raster[:, net.n_in:net.mn0])


# --------------------------------------------------------------------------- t_ref = 2 ms
def test_tref_2ms_warns_and_the_spike_count_deviation_is_reported(tmp_path, record_property):
    rec = load_genome(DATA / "hold_tref2_genome.json")
    assert rec.encoding.params.t_ref_ms == 2.0
    net, rates, raster = record_episode(rec.encoding, rec.genes)
    with pytest.warns(NIRExportWarning, match="t_ref = 2 ms"):
        G = genome_to_nir(rec.encoding, rec.genes)
    H = _read_back(tmp_path, G)
    assert not H.metadata["exact"] and H.metadata["t_ref"] == pytest.approx(2e-3)
    assert H.metadata["n_ref"] == 2
    out = interpret(H, net, raster)
    # what the graph runs is the same network without the refractory period ...
    no_ref = genomes.run_network(net._replace(n_ref=0), rates[None], record_spikes=True).spikes[0]
    assert np.array_equal(out["inter"], no_ref[:, net.n_in:net.mn0])
    assert np.array_equal(out["motor"], no_ref[:, net.mn0:])
    # ... so its spike counts deviate from the workbench's (t_ref = 2 ms)
    ref = {"inter": raster[:, net.n_in:net.mn0].sum(0), "motor": raster[:, net.mn0:].sum(0)}
    got = {k: out[k].sum(0) for k in ref}
    lines, rel = [], {}
    for k in ref:
        rel[k] = (got[k].sum() - ref[k].sum()) / ref[k].sum()
        per = np.abs(got[k] - ref[k]) / np.maximum(ref[k], 1)
        lines.append(f"{k}: {int(ref[k].sum())} -> {int(got[k].sum())} spikes ({rel[k]:+.1%}), "
                     f"per neuron median |dev| {np.median(per):.1%}, max {per.max():.1%}")
        record_property(f"tref2_{k}_rel_dev", float(rel[k]))
    tot_ref = sum(int(v.sum()) for v in ref.values())
    tot = sum(int(v.sum()) for v in got.values())
    rel_tot = (tot - tot_ref) / tot_ref
    record_property("tref2_total_rel_dev", float(rel_tot))
    print(f"t_ref 2 ms over {DURATION_S:g} s (open loop, same inputs): " + "; ".join(lines)
          + f"; total {tot_ref} -> {tot} ({rel_tot:+.1%})")
    assert ref["motor"].sum() > 100 and ref["inter"].sum() > 100
    assert tot != tot_ref                       # the refractory period matters here ...
    assert abs(rel_tot) < 0.75                  # ... but the graph is the same controller, roughly
    assert all(abs(r) < 1.0 for r in rel.values())


# --------------------------------------------------------------------------- the command
@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two tiny real runs (t_ref 0 via the experiment config, and the default 2 ms)."""
    from neuroevo.config import validate_dict
    from neuroevo.runs.run import start_run
    base = tmp_path_factory.mktemp("runs")
    out = {}
    for key, params in (("t0", {"t_ref_ms": 0}), ("t2", {})):
        cfg = validate_dict({"name": f"tiny_{key}", "seed": 5, "population": 4, "generations": 2,
                             "encoding": {"name": "direct", "params": {"n_inter": 4, **params}},
                             "task": {"name": "hold", "episodes": 1, "duration_s": 0.3,
                                      "settle_s": 0.1}})
        start_run(cfg, base / key, progress=False)
        out[key] = base / key
    return out


def _cli(capsys, argv):
    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_export_command_default_is_the_checkpoints_best(capsys, runs, tmp_path):
    code, out, err = _cli(capsys, ["export", runs["t0"], "--format", "nir", "--out", tmp_path / "a.nir"])
    assert code == 0 and err == ""
    assert out.count("\n") == 1 and "exact" in out and "approximate" not in out
    code, info, _ = _cli(capsys, ["inspect", runs["t0"], "--json"])
    info = json.loads(info)
    H = nir.read(tmp_path / "a.nir")
    src = json.loads(H.metadata["source"])
    assert src["genes_sha256"] == info["best_genome_sha256"]
    assert src["generation"] == info["best_generation"] and src["genome_source"] == "checkpoint"
    assert src["checkpoint_generation"] == info["generation"]
    assert H.nodes["inter"].tau.shape == (4,) and H.metadata["exact"]
    enc = json.loads(H.metadata["encoding"])
    assert enc["params"]["t_ref_ms"] == 0.0 and enc["params"]["n_inter"] == 4


def test_export_command_generation_and_genome_file(capsys, runs, tmp_path):
    from neuroevo.runs.runlog import read_generations
    recs = read_generations(runs["t0"])
    code, out, _ = _cli(capsys, ["export", runs["t0"], "--generation", 0, "--out", tmp_path / "g0.nir"])
    assert code == 0
    src = json.loads(nir.read(tmp_path / "g0.nir").metadata["source"])
    assert src["genes_sha256"] == recs[0]["best"]["genes_sha256"] and src["genome_source"] == "runlog"
    code, out, _ = _cli(capsys, ["export", runs["t0"], "--genome", runs["t0"] / "best_genome.json",
                                 "--out", tmp_path / "f.nir"])
    assert code == 0
    src = json.loads(nir.read(tmp_path / "f.nir").metadata["source"])
    assert src["genome_source"] == "file"


def test_export_command_warns_once_on_stderr_for_tref(capsys, runs, tmp_path):
    code, out, err = _cli(capsys, ["export", runs["t2"], "--out", tmp_path / "b.nir"])
    assert code == 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: t_ref = 2 ms")
    assert "approximate (t_ref 2 ms omitted)" in out
    assert nir.read(tmp_path / "b.nir").metadata["t_ref"] == pytest.approx(2e-3)
    with pytest.warns(NIRExportWarning):      # library callers get a Python warning
        res = export_run(runs["t2"], out=tmp_path / "c.nir")
    assert res.warnings and not res.exact


def _fails(capsys, argv, needle):
    code, out, err = _cli(capsys, argv)
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], lines
    assert "Traceback" not in err
    return lines[0]


def test_export_command_bad_input_is_one_line_exit_2(capsys, runs, tmp_path):
    r = runs["t0"]
    _fails(capsys, ["export", r, "--format", "onnx", "--out", tmp_path / "a.onnx"],
           "unknown export format")
    _fails(capsys, ["export", r, "--out", tmp_path / "nowhere" / "a.nir"], "does not exist")
    other = genomes.make_encoding("direct", n_inter=6, t_ref_ms=0)
    save_genome(tmp_path / "other.json", other, other.random_genomes(np.random.default_rng(0), 1)[0])
    _fails(capsys, ["export", r, "--genome", tmp_path / "other.json", "--out", tmp_path / "o.nir"],
           "n_inter 6 (run: 4)")
    bare = tmp_path / "no_ckpt"
    shutil.copytree(r, bare, ignore=shutil.ignore_patterns("checkpoints"))
    _fails(capsys, ["export", bare, "--out", tmp_path / "n.nir"], "no checkpoints found")
    _fails(capsys, ["export", tmp_path / "missing", "--out", tmp_path / "m.nir"], "no such run folder")
    _fails(capsys, ["export", r, "--generation", 7, "--out", tmp_path / "m.nir"], "not in the run log")
    _fails(capsys, ["export", r, "--generation", 0, "--genome", r / "best_genome.json",
                    "--out", tmp_path / "m.nir"], "not both")
    (tmp_path / "junk.json").write_text("{")
    _fails(capsys, ["export", r, "--genome", tmp_path / "junk.json", "--out", tmp_path / "m.nir"],
           "junk.json")
    assert not list(tmp_path.glob("*.nir")) and not list(tmp_path.glob(".*.tmp"))


def test_tref_zero_is_an_encoding_option_and_the_default_is_unchanged():
    from neuroevo.config import resolve_encoding, validate_dict
    assert genomes.DirectEncodingParams().t_ref_ms == 2.0
    base = {"name": "x", "task": {"name": "hold"}}
    assert resolve_encoding(validate_dict(base)).decode(
        np.zeros((1, genomes.make_encoding("direct").n_genes))).n_ref == 2
    cfg = validate_dict({**base, "encoding": {"params": {"t_ref_ms": 0}}})
    enc = resolve_encoding(cfg)
    assert enc.params.t_ref_ms == 0.0 and enc.decode(np.zeros((1, enc.n_genes))).n_ref == 0


def test_controller_to_nir_takes_decoded_networks_of_a_population():
    enc = genomes.make_encoding("direct", t_ref_ms=0, n_inter=0)
    genes = enc.random_genomes(np.random.default_rng(3), 3)
    net = enc.decode(genes)
    G = controller_to_nir(net, index=2)
    assert "inter" not in G.nodes and "w_exc_inter_d1" not in G.nodes
    assert np.array_equal(G.nodes["motor"].v_leak, net.bias[2])
    from neuroevo.errors import UserError
    with pytest.raises(UserError, match="index 3"):
        controller_to_nir(net, index=3)


# --------------------------------------------------------------------------- Brian2 (slow tier)
def _brian2_python() -> str | None:
    if importlib.util.find_spec("brian2") is not None:
        return sys.executable
    py = ROOT / ".venv-brian2" / "bin" / "python"
    if py.exists() and subprocess.run([str(py), "-c", "import brian2"], capture_output=True).returncode == 0:
        return str(py)
    return None


@pytest.mark.slow
def test_the_graph_in_brian2_fires_the_same_spike_totals(tmp_path, tref0):
    py = _brian2_python()
    if py is None:
        pytest.skip("brian2 is not importable (not in .venv, no .venv-brian2: create it as "
                    "benchmarks/brian2_network.py says)")
    from nir_brian2 import graph_to_spec
    rec, net, rates, raster = tref0
    H = _read_back(tmp_path, genome_to_nir(rec.encoding, rec.genes))
    np.savez(tmp_path / "spec.npz", **graph_to_spec(H, net.dt_n, {"input": raster[:, :net.n_in]}))
    p = subprocess.run([py, str(HERE / "nir_brian2.py"), str(tmp_path / "spec.npz"),
                        str(tmp_path / "b2.json")], capture_output=True, text=True, cwd=tmp_path,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    b2 = json.loads((tmp_path / "b2.json").read_text())
    ours = {"inter": raster[:, net.n_in:net.mn0].sum(0), "motor": raster[:, net.mn0:].sum(0)}
    tot_b2 = sum(sum(v) for v in b2.values())
    tot = int(sum(v.sum() for v in ours.values()))
    print(f"Brian2: {tot_b2} LIF spikes, workbench {tot}; per neuron equal: "
          f"{all(np.array_equal(np.asarray(b2[k]), ours[k]) for k in ours)}")
    assert tot > 100
    assert abs(tot_b2 - tot) <= 0.01 * tot
