"""The lockstep kernel against the per-pair kernel (the reference), bit for bit.

Every encoding option that changes the network's shape or synapses, every task,
with and without encoder noise, with traces, several block sizes, serial and
parallel builds, and pairs that diverge (network or plant) beside pairs that
do not.  Expected values come from :mod:`neuroevo.sim.closed_loop`, a separate
implementation (branchy per-pair loops, neuron-major rings).
"""

import math

import numpy as np
import pytest

import genomes
from genomes import build_network_arrays
from neuroevo.sim.closed_loop import METRIC_NAMES, run_closed_loop
from neuroevo.sim.evaluate import task_plant
from neuroevo.sim.lockstep import BLOCK, lane_params, run_lockstep
from neuroevo.sim.tasks import TASKS, HoldTask, make_task
from plant import PlantParams

PLANT = PlantParams()

ENCODINGS = {
    "default": {},
    "masks": {"masks": True},
    "evolved_delays": {"evolve_delays": True, "max_delay": 4},
    "no_dale_no_recurrent": {"dale": False, "recurrent": False},
    "small_no_reflex": {"input_to_motor": False, "n_inter": 5, "n_cmd": 3},
    "no_interneurons": {"n_inter": 0},
    "few_substeps_delay_2": {"substeps": 3, "delay_substeps": 2, "max_delay": 3},
    # no refractory period: a neuron may fire in consecutive sub-steps, so the reset on
    # firing is the only thing between one spike and the next (with n_ref >= 1 the held
    # sub-step resets v again, and a lost reset would not show)
    "no_refractory": {"t_ref_ms": 0.0},
}


def assert_same(a, b):
    sa, spa, da, ta = a
    sb, spb, db, tb = b
    assert tuple(sa) == tuple(sb) == METRIC_NAMES
    for k in METRIC_NAMES:
        assert np.array_equal(sa[k], sb[k]), k
        assert sa[k].dtype == sb[k].dtype, k
    assert np.array_equal(spa, spb) and spa.dtype == spb.dtype
    assert np.array_equal(da, db)
    if ta is None:
        assert tb is None
    else:
        assert ta.shape == tb.shape and np.array_equal(ta, tb)


def both(net, params, ep, noise=None, record=False, **kw):
    pa = params.kernel_arrays()
    args = (net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque, ep.settle_steps, noise)
    return run_closed_loop(*args, record=record), run_lockstep(*args, record=record, **kw)


def episodes(task, params, seed=0):
    try:
        return task.make_episodes(seed, 0, params.dt_s, plant=params)
    except TypeError:  # make_episodes without the plant argument
        return task.make_episodes(seed, 0, params.dt_s)


@pytest.mark.parametrize("name", list(ENCODINGS))
def test_every_encoding_same_bits(name):
    enc = genomes.make_encoding("direct", **ENCODINGS[name])
    net = enc.decode(enc.random_genomes(np.random.default_rng(3), 11))
    ep = HoldTask(episodes=2, duration_s=0.8, settle_s=0.2).make_episodes(1, 0, PLANT.dt_s)
    noise = 0.3 * np.random.default_rng(4).standard_normal((22, ep.n_steps, net.n_in))
    ref, new = both(net, PLANT, ep, noise=noise, record=True)
    assert_same(ref, new)
    assert ref[1].sum() > 0  # the networks do drive the motor units
    if ENCODINGS[name].get("evolve_delays"):  # some presynaptic rows take the synapse-by-synapse path
        assert (lane_params(net, 1).row_delay == 0).any()


@pytest.mark.parametrize("task_name", list(TASKS))
@pytest.mark.parametrize("noisy", [False, True])
def test_every_task_same_bits(task_name, noisy):
    task = make_task({"name": task_name, "episodes": 3, "duration_s": 1.0, "settle_s": 0.2})
    params = task_plant(task, PLANT)
    ep = episodes(task, params, seed=2)
    enc = genomes.make_encoding("direct")
    net = enc.decode(enc.random_genomes(np.random.default_rng(5), 7))
    noise = None
    if noisy:
        noise = 0.2 * np.random.default_rng(6).standard_normal((7 * ep.n_episodes, ep.n_steps, net.n_in))
    assert_same(*both(net, params, ep, noise=noise))
    assert_same(*both(net, params, ep, noise=noise, record=True))


@pytest.mark.parametrize("block", [1, 3, BLOCK, 13, 64])
@pytest.mark.parametrize("parallel", [False, True])
def test_block_size_and_build_do_not_matter(block, parallel):
    enc = genomes.make_encoding("direct")
    net = enc.decode(enc.random_genomes(np.random.default_rng(7), 9))  # 27 pairs: ragged last block
    ep = HoldTask(episodes=3, duration_s=0.5, settle_s=0.1).make_episodes(0, 0, PLANT.dt_s)
    ref, new = both(net, PLANT, ep, record=True, block=block, parallel=parallel)
    assert_same(ref, new)


N_SENS, N_CMD = 13, 1


def _wired(n_pop, extra):
    w = np.zeros((n_pop, N_SENS + N_CMD, PLANT.n_mu))
    w[:, N_SENS, np.asarray(PLANT.mu_muscle) == 0] = 150.0
    extra(w)
    return build_network_arrays(w, np.ones(w.shape, np.int32), 0.0, 0.02, 20.0, n_sens=N_SENS,
                                n_cmd=N_CMD, n_inter=0, n_mu=PLANT.n_mu, tau_e=5e-3, tau_i=10e-3,
                                t_ref=2e-3)


def test_divergence_in_a_block_beside_sane_lanes():
    def blowup(w):  # individuals 1 and 3 overflow their currents; 0, 2, 4 stay sane
        w[1, :, :] = 1e308
        w[3, :N_SENS, :] = -1e308

    net = _wired(5, blowup)
    ep = HoldTask(episodes=2, duration_s=1.0, settle_s=0.2).make_episodes(0, 0, PLANT.dt_s)
    ext = ep.ext_torque.copy()
    ext[1, 10:] = np.nan  # episode 1 of every individual: the plant blows up at step 10
    pa = PLANT.kernel_arrays()
    args = (net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ext, ep.settle_steps)
    ref = run_closed_loop(*args, record=True)
    assert ref[2][[0, 2, 4], 0].tolist() == [False] * 3 and ref[2][:, 1].all() and ref[2][[1, 3]].all()
    for block in (1, 2, BLOCK):
        assert_same(ref, run_lockstep(*args, record=True, block=block))
    assert all(np.all(np.isfinite(ref[0][k])) for k in METRIC_NAMES)
    assert ref[0]["error_rms"][1, 0] == math.pi


def test_delay_rows_are_exact():
    # w_exc / w_inh keep every weight's bits and put +0.0 / -0.0 elsewhere
    enc = genomes.make_encoding("direct", dale=False, evolve_delays=True, max_delay=3)
    net = enc.decode(enc.random_genomes(np.random.default_rng(9), 4))
    lp = lane_params(net, 2)
    w = net.w
    assert np.array_equal(np.where(w > 0, lp.w_exc, 0.0), np.where(w > 0, w, 0.0))
    assert np.array_equal(np.where(w < 0, lp.w_inh, 0.0), np.where(w < 0, w, 0.0))
    assert np.all(np.signbit(lp.w_inh[w >= 0])) and not np.any(np.signbit(lp.w_exc))
    uniform = np.all(net.delay == net.delay[:, :, :1], axis=2)
    assert np.array_equal(lp.row_delay > 0, uniform)
    assert np.array_equal(lp.decay_m, np.repeat(net.decay_m, 2, axis=0))


def test_refuses_bad_block():
    enc = genomes.make_encoding("direct")
    net = enc.decode(enc.random_genomes(np.random.default_rng(0), 1))
    ep = HoldTask(episodes=1, duration_s=0.1, settle_s=0.0).make_episodes(0, 0, PLANT.dt_s)
    pa = PLANT.kernel_arrays()
    with pytest.raises(ValueError, match="block"):
        run_lockstep(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
                     ep.settle_steps, block=0)


def _reference_state(net, params, ep, noise):
    """Run the per-pair kernel's serial build on state rows allocated here, and return them."""
    from genomes.mn_noise import no_mn_noise
    from neuroevo.sim import closed_loop as cl
    from plant.layout import N_SENS as NS, NJS, NMO, NMS

    pa = params.kernel_arrays()
    n_ep, n_steps = ep.target.shape
    n_pairs, n_mu, n_in, n_post = net.n_pop * n_ep, PLANT.n_mu, net.n_in, net.n_post
    st = genomes.alloc_state(net, n_pairs)
    plant_rows = (np.zeros((n_pairs, NJS)), np.zeros((n_pairs, NMS, n_mu)), np.zeros((n_pairs, 2, NMO)),
                  np.zeros((n_pairs, NS)), np.zeros((n_pairs, n_mu), dtype=np.uint8))
    scal = np.zeros((net.n_pop, n_ep, cl.N_METRICS))
    spikes = np.zeros((net.n_pop, n_ep, n_mu), dtype=np.int64)
    div = np.zeros((net.n_pop, n_ep), dtype=np.bool_)
    cl._closed_loop_kernel_serial(
        pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque, ep.settle_steps,
        noise, True, *cl.force_ref_array(None, n_ep, n_steps),   # no force reference: the placeholder
        net.substeps, net.dt_n, net.w, net.delay, net.decay_m, net.bias_term,
        net.prop_e, net.prop_i, net.theta, net.decay_e, net.decay_i, net.v_reset, net.n_ref,
        net.mn0, net.cmd_centers, net.cmd_width, net.cmd_rate_max, net.cmd_rate_base,
        *plant_rows, st.phase, st.v, st.i_e, st.i_i, st.refr, st.ring_e, st.ring_i, st.spk,
        st.inc, st.cmd, scal, spikes, div, False, np.zeros((1, 1, cl.trace_columns(n_mu, n_in)["afferents"].stop)),
        no_mn_noise(n_post))
    return plant_rows, st, div


@pytest.mark.parametrize("name", ["default", "evolved_delays", "few_substeps_delay_2"])
def test_final_state_same_bits(name):
    # outputs depend on the membrane potentials only through spike times, which a last-bit
    # difference rarely moves: compare every pair's final network and plant state as well
    enc = genomes.make_encoding("direct", **ENCODINGS[name])
    net = enc.decode(enc.random_genomes(np.random.default_rng(12), 6))
    ep = HoldTask(episodes=2, duration_s=0.7, settle_s=0.1).make_episodes(2, 0, PLANT.dt_s)
    noise = 0.2 * np.random.default_rng(13).standard_normal((12, ep.n_steps, net.n_in))
    plant_rows, ref, div = _reference_state(net, PLANT, ep, noise)
    pa = PLANT.kernel_arrays()
    *_, st = run_lockstep(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
                          ep.settle_steps, noise, block=5, return_state=True)
    ok = ~div.ravel()
    assert ok.sum() >= 10
    for a, b in zip(plant_rows, (st.js, st.ms, st.mo, st.sens, st.pulses)):
        assert np.array_equal(a[ok], b[ok])
    n_in = net.n_in
    # the lockstep rows of the inputs are padded to whole 8-byte words, with silent inputs
    assert st.phase.shape[1] % 8 == 0 and st.phase.shape[1] >= n_in
    for f in ("phase", "inc", "spk_in"):
        assert not getattr(st, f)[:, n_in:].any(), f
    for f in ("v", "i_e", "i_i", "refr", "cmd"):
        assert np.array_equal(getattr(ref, f)[ok], getattr(st, f)[ok]), f
    for f in ("phase", "inc"):
        assert np.array_equal(getattr(ref, f)[ok], getattr(st, f)[:, :n_in][ok]), f
    assert np.array_equal(ref.ring_e[ok], st.ring_e.transpose(1, 2, 0)[ok])
    assert np.array_equal(ref.ring_i[ok], st.ring_i.transpose(1, 2, 0)[ok])
    assert np.array_equal(ref.spk[ok], np.concatenate([st.spk_in[:, :n_in], st.spk_post], axis=1)[ok])
    assert np.abs(ref.v[ok]).max() > 0 and np.abs(ref.ring_e).max() > 0


@pytest.mark.parametrize("task_name", ["hold", "withdraw"])
def test_evaluate_kernels_agree_with_traces(task_name):
    import neuroevo
    from neuroevo.sim.evaluate import METRIC_FIELDS

    enc = genomes.make_encoding("direct")
    g = enc.random_genomes(np.random.default_rng(21), 6)
    task = make_task({"name": task_name, "episodes": 2, "duration_s": 0.6, "settle_s": 0.1})
    kw = dict(trace_individuals=[1, 4], noise_sigma=0.1)
    a = neuroevo.evaluate(g, enc, task, PLANT, 3, 1, kernel="pair", **kw)
    b = neuroevo.evaluate(g, enc, task, PLANT, 3, 1, **kw)  # the default: lockstep
    assert a.equal(b) and set(METRIC_FIELDS) <= set(b.as_dict())
    for row in (1, 4):
        for key, val in a.trace[row].items():
            assert np.array_equal(np.asarray(val), np.asarray(b.trace[row][key])), key


def test_evaluate_refuses_unknown_kernel():
    import neuroevo
    from neuroevo.errors import UserError

    enc = genomes.make_encoding("direct")
    with pytest.raises(UserError, match="kernel"):
        neuroevo.evaluate(enc.random_genomes(np.random.default_rng(0), 1), enc,
                          HoldTask(episodes=1, duration_s=0.1, settle_s=0.0), PLANT, 0, 0, kernel="fast")


_DELIVER_BOUNDS = r'''
import numpy as np, sys
from numba import njit
from neuroevo.sim.block_network import _deliver
from neuroevo.sim.lanes import NI, I_ALIVE, I_K
width = int(sys.argv[1])
n_in, n_post, n_pop, L = 19, 16, 1, 4          # no interneurons: n_pre = n_in
in_stride = 24
rng = np.random.default_rng(0)
w = rng.normal(size=(n_pop, n_in, n_post))
w_exc = np.where(w > 0, w, 0.0); w_inh = np.where(w < 0, w, -0.0)
row_delay = np.full((n_pop, n_in), 2, np.int32); row_sign = np.full((n_pop, n_in), 3, np.int32)
alive = np.zeros((1, NI), np.int64); alive[0, I_ALIVE] = 1; alive[0, I_K] = 0
spk_in = np.zeros(in_stride, np.uint8); spk_in[:n_in] = 1   # every input spikes at once
spk_post = np.zeros(n_post, np.uint8)
ring_e = np.zeros((L, 1, n_post)); ring_i = np.zeros((L, 1, n_post))
fired = np.zeros(width, np.int32)
@njit(boundscheck=True)
def run(fired, ring_e, ring_i):
    _deliver(1, 0, 1, n_in, alive, spk_in, spk_post, fired, w_exc, w_inh, row_delay, row_sign,
             w, np.ones((n_pop, n_in, n_post), np.int32), ring_e, ring_i)
run(fired, ring_e, ring_i)
# by hand: slot 1 + delay 2 = 3 holds every input's row, summed in input order
exp_e = np.zeros(n_post); exp_i = np.zeros(n_post)
for j in range(n_in):
    exp_e = exp_e + w_exc[0, j]; exp_i = exp_i + w_inh[0, j]
assert np.array_equal(ring_e[3, 0], exp_e) and np.array_equal(ring_i[3, 0], exp_i)
assert not ring_e[[0, 1, 2]].any()
print("ok")
'''


def test_delivery_scratch_holds_a_full_word_of_spikes(tmp_path):
    """Every input spiking at once, no interneurons: the word listing writes one entry past
    the last spike, so the kernel's scratch must be ``in_stride + n_pre - n_in`` wide (checked
    with numba's bounds checks on, in a fresh process); the rings get every row, by hand."""
    import os
    import subprocess
    import sys
    enc = genomes.make_encoding("direct", n_inter=0)
    net = enc.decode(enc.random_genomes(np.random.default_rng(1), 1))
    ep = HoldTask(episodes=1, duration_s=0.02, settle_s=0.0).make_episodes(1, 0, PLANT.dt_s)
    pa = PLANT.kernel_arrays()
    *_, st = run_lockstep(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target,
                          ep.ext_torque, ep.settle_steps, return_state=True)
    assert net.n_in == 19 and net.w.shape[1] == 19 and st.spk_in.shape[1] == 24
    width = st.fired.shape[1]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    ok = subprocess.run([sys.executable, "-c", _DELIVER_BOUNDS, str(width)], env=env,
                        capture_output=True, text=True)
    assert ok.returncode == 0 and ok.stdout.strip() == "ok", ok.stderr[-800:]
    short = subprocess.run([sys.executable, "-c", _DELIVER_BOUNDS, "19"], env=env,
                           capture_output=True, text=True)
    assert short.returncode != 0 and "IndexError" in short.stderr  # the bug this guards against


def _delivery_rows_numpy(w, d):
    """The delivery rows as NumPy expressions (the reference of lanes._delivery_rows)."""
    w_exc = np.where(w > 0.0, w, 0.0)
    w_inh = np.where((w != 0.0) & ~(w > 0.0), w, -0.0)
    if d.shape[2] > 0:
        row_delay = np.where(np.all(d == d[:, :, :1], axis=2), d[:, :, 0], 0).astype(np.int32)
    else:
        row_delay = np.ones(d.shape[:2], dtype=np.int32)
    row_sign = ((w_exc != 0.0).any(axis=2).astype(np.int32)
                | (2 * (w_inh != 0.0).any(axis=2)).astype(np.int32))
    return w_exc, w_inh, row_delay, row_sign


@pytest.mark.parametrize("n_post", [7, 0])
def test_lane_params_delivery_rows_bit_for_bit(n_post):
    """One compiled pass gives the NumPy expressions' bits: +0.0 / -0.0 fills, NaN kept in
    w_inh, rows of one sign, all-zero rows, mixed and shared delays."""
    from neuroevo.sim.lanes import lane_params
    rng = np.random.default_rng(5)
    w = rng.choice([-1.5, -0.0, 0.0, 0.7, 2.0, np.nan], size=(3, 6, n_post))
    if n_post:
        w[0, 0] = 0.0                      # an all-zero row
        w[0, 1] = np.abs(w[0, 1]) + 0.1    # excitatory only
        w[1, 2] = -np.abs(w[1, 2]) - 0.1   # inhibitory only
    d = rng.integers(1, 4, size=(3, 6, n_post)).astype(np.int32)
    if n_post:
        d[0, :3] = 2                       # rows with one shared delay
    enc = genomes.make_encoding("direct")
    net = enc.decode(enc.random_genomes(np.random.default_rng(0), 3))._replace(w=w, delay=d)
    lp = lane_params(net, 2)
    for got, exp in zip((lp.w_exc, lp.w_inh, lp.row_delay, lp.row_sign), _delivery_rows_numpy(w, d)):
        assert got.dtype == exp.dtype and got.shape == exp.shape
        assert np.array_equal(got.view(np.uint8), np.ascontiguousarray(exp).view(np.uint8))
    if n_post:
        assert (lp.row_delay == 0).any() and (lp.row_delay == 2).any()
        assert set(np.unique(lp.row_sign)) == {0, 1, 2, 3}
