"""The per-step trace computed a range of steps at a time (``lockstep.TraceChunks``,
``trace_stream``) against the whole-episode trace of the per-pair kernel (the reference,
a separate implementation), bit for bit: chunks that do not divide the episode, a chunk of
one step and one of the whole episode; encoder and motoneuron noise (keyed by sub-step,
so a wrong step offset shows), a force task, and a pair that diverges mid-chunk."""

import numpy as np
import pytest

import genomes
from neuroevo.sim.closed_loop import METRIC_NAMES, run_closed_loop
from neuroevo.sim.evaluate import evaluate, mn_noise_for, encoder_noise
from neuroevo.sim.lockstep import TraceChunks
from neuroevo.sim.tasks import HoldTask, LevelsTask
from neuroevo.sim.trace_stream import trace_stream
from plant import PlantParams

NOISE = {"mn_noise_sigma_mV": 2.0, "common_noise_sigma_mV": 1.5, "common_noise_band_hz": [1.0, 3.0]}


def _setup(case):
    if case == "noisy_common_drive":
        plant = PlantParams.from_dict({"pool": "graded", "pool_units": 5})
        enc = genomes.make_encoding("common_drive", order="sized", n_inter=4, n_mu=int(plant.n_mu),
                                    unit_sizes=[float(x) for x in plant.mu_c0_gf],
                                    unit_muscle=[int(m) + 1 for m in plant.mu_muscle], **NOISE)
        task = HoldTask(episodes=2, duration_s=0.6, settle_s=0.2, encoder_noise_sigma=0.3)
    elif case == "levels":
        plant = PlantParams()
        enc = genomes.make_encoding("direct", n_inter=4)
        task = LevelsTask(force_levels=[0.05, 0.2], episodes=1, duration_s=0.6, level_settle_s=0.1,
                          angle_deg=90.0, settle_s=0.1)
    else:
        plant = PlantParams()
        enc = genomes.make_encoding("direct", n_inter=4)
        task = HoldTask(episodes=2, duration_s=0.6, settle_s=0.2)
    g = enc.random_genomes(np.random.default_rng(3), 3)
    if case == "noisy_common_drive":
        g[:, enc.slices["gain"]] = 1.0
    return plant, enc, task, g


def _args(plant, enc, task, g, seed=4, gen=1):
    ep = task.make_episodes(seed, gen, plant.dt_s, plant=plant)
    net = enc.decode(g)
    pa = plant.kernel_arrays()
    noise = encoder_noise(seed, gen, np.arange(g.shape[0]), ep.n_episodes, ep.n_steps, net.n_in,
                          float(task.encoder_noise_sigma))
    kw = dict(force_ref=ep.force_ref)
    mk = lambda: mn_noise_for(enc, net, plant, seed, gen, ep.n_episodes)  # noqa: E731 (state: fresh each run)
    return (net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
            ep.settle_steps, noise), kw, mk, ep


@pytest.mark.parametrize("chunk", [7, 1, 60, 1000])
@pytest.mark.parametrize("case", ["direct", "noisy_common_drive", "levels"])
def test_chunks_are_the_whole_trace(case, chunk):
    plant, enc, task, g = _setup(case)
    args, kw, mk, ep = _args(plant, enc, task, g)
    if case == "direct":   # episode 1 of every individual: the plant blows up at step 25
        ext = args[7].copy()
        ext[1, 25:] = np.nan
        args = args[:7] + (ext,) + args[8:]
    ref_s, ref_spk, ref_div, ref_tr = run_closed_loop(*args, record=True, mn_noise=mk(), **kw)
    assert ep.n_steps == 60 and ref_spk.sum() > 0
    if case == "direct":
        assert ref_div[:, 1].all() and not ref_div[:, 0].all()
    tc = TraceChunks(*args, chunk_steps=chunk, mn_noise=mk(), **kw)
    got = np.full_like(ref_tr, -1.0)
    seen = []
    for q, s0, rows in tc:
        got[q, s0:s0 + rows.shape[0]] = rows
        seen.append((q, s0))
    step = min(chunk, 60)
    assert seen == [(q, s) for q in range(ref_tr.shape[0]) for s in range(0, 60, step)]
    assert np.array_equal(got, ref_tr)
    s, spk, div = tc.outputs()
    for k in METRIC_NAMES:
        assert np.array_equal(s[k], ref_s[k]), k
    assert np.array_equal(spk, ref_spk) and np.array_equal(div, ref_div)


def test_trace_stream_is_evaluates_trace():
    """``trace_stream`` sets up what ``evaluate`` does for the individual (its global index
    keys the encoder noise): the traced evaluation's arrays, chunk by chunk."""
    plant, enc, task, g = _setup("noisy_common_drive")
    ref = evaluate(g[2:3], enc, task, plant, seed=4, generation=1, index_offset=7,
                   trace_individuals=[0])
    ts = trace_stream(g[2], enc, task, plant, 4, 1, index_offset=7, chunk_steps=11)
    parts: dict = {}
    for e, k0, tr in ts:
        parts.setdefault(e, []).append((k0, tr))
    assert sorted(parts) == [0, 1]
    whole = ref.trace[0]
    for e, chunks in parts.items():
        assert [k0 for k0, _ in chunks] == list(range(0, 60, 11))
        for key in ("theta", "q_c", "mn_spikes", "sensory_spikes", "afferents", "time_s"):
            joined = np.concatenate([tr[key][0] if key != "time_s" else tr[key] for _, tr in chunks])
            want = whole[key][e] if key != "time_s" else whole[key]
            assert np.array_equal(joined, want), key
    assert ts.metrics().equal(ref)
    with pytest.raises(Exception, match="chunk_steps"):
        trace_stream(g[2], enc, task, plant, 4, 1, chunk_steps=0)
