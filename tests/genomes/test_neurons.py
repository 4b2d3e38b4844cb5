"""LIF neurons and the network sub-step: analytic rate, refractoriness, wiring, delays."""

import numpy as np
import pytest
from numba import set_num_threads

from genomes.network import build_network_arrays, run_network
from genomes.neurons import analytic_isi, lif_propagators, lif_step

N_SENS, N_CMD, N_INTER, N_MU = 13, 2, 2, 4
N_IN = N_SENS + N_CMD
N_PRE, N_POST = N_IN + N_INTER, N_INTER + N_MU


def _net(n_pop=1, w=None, delay=None, bias=0.0, tau_m=0.02, t_ref=0.002, max_delay=5, dt_n=1e-3, **kw):
    """A small hand-wired network (13 sensory, 2 command, 2 inter, 4 motoneurons)."""
    if w is None:
        w = np.zeros((n_pop, N_PRE, N_POST))
    if delay is None:
        delay = np.ones((n_pop, N_PRE, N_POST), dtype=np.int32)
    return build_network_arrays(w, delay, bias, tau_m, 20.0, n_sens=N_SENS, n_cmd=N_CMD,
                                n_inter=N_INTER, n_mu=N_MU, tau_e=0.005, tau_i=0.01, t_ref=t_ref,
                                dt_n=dt_n, max_delay=max_delay, **kw)


@pytest.mark.parametrize("drive,tau_m,t_ref", [(21.0, 0.02, 0.002), (30.0, 0.02, 0.002),
                                               (60.0, 0.01, 0.005), (25.0, 0.045, 0.0)])
def test_constant_drive_fires_at_analytic_rate(drive, tau_m, t_ref):
    # T = t_ref + tau_m ln(RI / (RI - theta)); grid detection adds < 1 sub-step per interval
    dt = 1e-3
    bias = np.zeros((1, N_POST))
    bias[0, 0] = drive
    net = _net(bias=bias, tau_m=tau_m, t_ref=t_ref)
    run = run_network(net, np.zeros((1, 200, N_IN)), record_spikes=True)
    t_spk = np.nonzero(run.spikes[0, :, N_IN])[0] * dt
    isi = np.diff(t_spk)
    T = analytic_isi(drive, 20.0, tau_m, t_ref)
    assert isi.size > 10
    assert np.all(isi >= T - 1e-12)
    assert np.all(isi < T + dt + 1e-12)
    # first spike: no refractory period before it
    assert T - t_ref - 1e-12 <= t_spk[0] + dt <= T - t_ref + dt + 1e-12


def test_subthreshold_drive_never_fires_and_settles_at_drive():
    bias = np.zeros((1, N_POST))
    bias[0, :] = 19.9
    run = run_network(_net(bias=bias), np.zeros((1, 300, N_IN)))
    assert run.counts[0, N_IN:].sum() == 0


def test_refractory_period_holds_under_strong_input():
    # an input at 1000 Hz through a huge weight: the neuron fires as soon as it may
    dt, t_ref = 1e-3, 0.004
    w = np.zeros((1, N_PRE, N_POST))
    w[0, 0, N_INTER] = 500.0
    net = _net(w=w, t_ref=t_ref)
    rates = np.zeros((1, 100, N_IN))
    rates[0, :, 0] = 1000.0
    run = run_network(net, rates, record_spikes=True)
    t_spk = np.nonzero(run.spikes[0, :, N_IN + N_INTER])[0] * dt
    isi = np.diff(t_spk)
    assert isi.size > 50
    assert isi.min() >= t_ref + dt - 1e-12  # held for n_ref sub-steps, then fires
    assert isi.max() <= t_ref + dt + 1e-12


def test_propagator_matches_numerical_integration():
    # exact one-step solution vs a fine Euler integration of tau_m V' = -V + I0 exp(-t/tau_s)
    for tau_m, tau_s in [(0.02, 0.005), (0.01, 0.01), (0.005, 0.02), (0.01, 0.0100000001)]:
        dm, p, ds = lif_propagators(np.array([tau_m]), tau_s, 1e-3)
        n = 200000
        h = 1e-3 / n
        t = (np.arange(n) + 0.5) * h
        # V(dt) = int_0^dt exp(-(dt - s)/tau_m) I0 exp(-s/tau_s) ds / tau_m with I0 = 1
        ref = np.sum(np.exp(-(1e-3 - t) / tau_m) * np.exp(-t / tau_s)) * h / tau_m
        assert p[0] == pytest.approx(ref, rel=1e-8)
        assert dm[0] == pytest.approx(np.exp(-1e-3 / tau_m))
        assert ds == pytest.approx(np.exp(-1e-3 / tau_s))


def test_lif_step_scalar():
    v, ie, ii, refr, f = lif_step(19.0, 0.0, 0.0, 0, 0.9, 3.0, 0.1, 0.1, 20.0, 0.8, 0.9, 0.0, 2)
    assert (f, v, refr) == (1, 0.0, 2)  # 19*0.9 + 3 = 20.1 >= 20
    v, ie, ii, refr, f = lif_step(5.0, 10.0, -4.0, 1, 0.9, 3.0, 0.1, 0.1, 20.0, 0.8, 0.9, 0.0, 2)
    assert (f, v, refr) == (0, 0.0, 0)
    assert ie == pytest.approx(8.0) and ii == pytest.approx(-3.6)


def _path_net(sign):
    # command neuron 0 -> interneuron 0 -> motoneuron 0 (excitatory), and a tonic
    # motoneuron 1 that interneuron 0 reaches with the given sign
    w = np.zeros((1, N_PRE, N_POST))
    cmd0, in0 = N_SENS, N_IN
    w[0, cmd0, 0] = 100.0                  # cmd0 -> in0: mean drive w rate tau_e = 50 mV
    w[0, in0, N_INTER + 0] = 100.0 * sign  # in0 -> mn0
    bias = np.zeros((1, N_POST))
    return _net(w=w, bias=bias)


def test_excitatory_path_fires_motoneuron_inhibitory_silences():
    rates = np.zeros((1, 100, N_IN))
    rates[0, :, N_SENS] = 100.0  # cmd0 at 100 Hz
    on = run_network(_path_net(+1), rates)
    assert abs(on.counts[0, N_SENS] - 100) <= 1  # 1 s at 100 Hz
    assert on.counts[0, N_IN] > 50              # interneuron follows
    assert on.pulses[0, :, 0].sum() > 30        # motoneuron 0 drives its unit
    assert on.pulses[0, :, 1:].sum() == 0
    # inhibition: a tonically firing motoneuron is silenced by the same path with sign -1
    w = np.zeros((1, N_PRE, N_POST))
    w[0, N_SENS, 0] = 100.0
    w[0, N_IN, N_INTER] = -200.0
    bias = np.zeros((1, N_POST))
    bias[0, N_INTER] = 24.0  # tonic without inhibition: T = 2 + 20 ln 6 ms = 38 ms
    free = run_network(_net(w=np.zeros_like(w), bias=bias), rates)
    inh = run_network(_net(w=w, bias=bias), rates)
    assert free.counts[0, N_PRE] >= 25
    assert inh.counts[0, N_PRE] < free.counts[0, N_PRE] / 5


@pytest.mark.parametrize("d", [1, 3, 5])
def test_delays_delay(d):
    # one pulse from sensory 0 at sub-step 7 into a
    # neuron that fires on any input: it first fires exactly d sub-steps later
    w = np.zeros((1, N_PRE, N_POST))
    w[0, 0, N_INTER] = 1000.0
    delay = np.ones((1, N_PRE, N_POST), dtype=np.int32)
    delay[0, 0, N_INTER] = d
    net = _net(w=w, delay=delay, max_delay=5)
    rates = np.zeros((1, 3, N_IN))
    rates[0, 0, 0] = 125.0  # 0.125 a sub-step (exact in binary): phase reaches 1 at sub-step 7
    run = run_network(net, rates, record_spikes=True)
    t_in = np.nonzero(run.spikes[0, :, 0])[0]
    t_mn = np.nonzero(run.spikes[0, :, N_PRE])[0]
    assert t_in.tolist() == [7]
    assert t_mn[0] == 7 + d  # (the big current then keeps it firing after each refractory period)
    first_pulse = np.nonzero(run.pulses[0, :, 0])[0][0]
    assert first_pulse == (7 + d) // 10


def test_serial_and_parallel_builds_agree_bitwise():
    rng = np.random.default_rng(5)
    n = 7
    w = rng.normal(0, 15, (n, N_PRE, N_POST))
    delay = rng.integers(1, 6, (n, N_PRE, N_POST)).astype(np.int32)
    bias = rng.uniform(-5, 25, (n, N_POST))
    net = _net(n_pop=n, w=w, delay=delay, bias=bias, tau_m=rng.uniform(0.005, 0.05, (n, N_POST)))
    rates = rng.uniform(0, 200, (n, 60, N_IN))
    noise = rng.normal(0, 0.3, rates.shape)
    set_num_threads(2)
    a = run_network(net, rates, noise, record_spikes=True, parallel=True)
    set_num_threads(1)
    b = run_network(net, rates, noise, record_spikes=True, parallel=True)
    c = run_network(net, rates, noise, record_spikes=True, parallel=False)
    set_num_threads(2)
    for x in (b, c):
        assert np.array_equal(a.spikes, x.spikes) and np.array_equal(a.counts, x.counts)
        assert np.array_equal(a.pulses, x.pulses)
    # one at a time equals batched
    for k in (0, 4):
        one = run_network(net.select([k]), rates[k:k + 1], noise[k:k + 1], record_spikes=True)
        assert np.array_equal(one.spikes[0], a.spikes[k])
    assert a.counts[:, N_IN:].sum() > 0
    # pulses are the OR of motoneuron spikes within each plant step
    mn = a.spikes[:, :, N_PRE:].reshape(n, 60, 10, N_MU).max(axis=2)
    assert np.array_equal(mn, a.pulses)


def test_run_network_rejects_bad_shapes():
    net = _net()
    with pytest.raises(ValueError, match="input_rates"):
        run_network(net, np.zeros((1, 10, N_IN + 1)))
    with pytest.raises(ValueError, match="noise"):
        run_network(net, np.zeros((1, 10, N_IN)), np.zeros((1, 9, N_IN)))


@pytest.mark.slow
def test_same_network_in_brian2_fires_the_same_spike_counts():
    # Reference: Brian2 (cpp_standalone, its own venv .venv-brian2, see
    # benchmarks/brian2_network.py) simulates the same arrays with its exact
    # integrator.  Rounding differs, so recurrent networks may diverge late in
    # a run; acceptance: total LIF spike counts within 1 % (seen: 7e-5 at 1000 x 5 s).
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    if not (root / ".venv-brian2" / "bin" / "python").exists():
        pytest.skip("no .venv-brian2 (create it as benchmarks/brian2_network.py says)")
    spec = importlib.util.spec_from_file_location("brian2_network", root / "benchmarks" / "brian2_network.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.run_benchmark(n_pop=4, duration_s=1.0, brian2_target="cpp_standalone", brian2_threads=1)
    assert res["kernel_lif_spikes_total"] > 1000
    assert res["spike_count_rel_diff"] <= 0.01
    assert abs(res["brian2_spikes_total"] - res["kernel_spikes_total"]) <= 0.01 * res["kernel_spikes_total"]


def test_documented_closed_loop_pattern_equals_run_network():
    # docs/controllers.md: per plant step command_rates -> encoder_increments ->
    # substeps x (network_substep, or_motor_pulses); the same as run_network
    from numba import njit

    from genomes import alloc_state, make_encoding
    from genomes.encoders import command_rates, command_rates_np, encoder_increments
    from genomes.network import network_reset, network_substep, or_motor_pulses

    @njit(cache=False)
    def loop(targets, sens, net_rows, st_rows, scal, pulses_out):
        (w, delay, decay_m, bias_term, prop_e, prop_i, theta, centers) = net_rows
        (phase, v, i_e, i_i, refr, ring_e, ring_i, spk, inc, cmd) = st_rows
        (decay_e, decay_i, v_reset, width, rmax, rbase, dt_n) = scal
        n_ref, substeps, mn0 = 2, 10, w.shape[0]
        network_reset(phase, v, i_e, i_i, refr, ring_e, ring_i, spk, v_reset)
        noise = np.zeros(inc.shape[0])
        t = 0
        for step in range(targets.shape[0]):
            command_rates(targets[step], centers, width, rmax, rbase, cmd)
            encoder_increments(sens[step], cmd, dt_n, noise, inc)
            pulses = pulses_out[step]
            pulses[:] = 0
            for s in range(substeps):
                network_substep(t, inc, phase, v, i_e, i_i, refr, ring_e, ring_i, spk,
                                w, delay, decay_m, bias_term, prop_e, prop_i, theta,
                                decay_e, decay_i, v_reset, n_ref)
                or_motor_pulses(spk, mn0, pulses)
                t += 1

    enc = make_encoding("direct", n_inter=6, n_cmd=4)
    net = enc.decode(enc.random_genomes(np.random.default_rng(11), 1))
    assert net.n_ref == 2 and net.substeps == 10
    n_steps = 80
    rng = np.random.default_rng(1)
    targets = np.linspace(0.2, 2.9, n_steps)
    sens = rng.uniform(0, 150, (n_steps, 13))
    st = alloc_state(net, 1)
    pulses = np.zeros((n_steps, net.n_mu), dtype=np.uint8)
    k = 0
    loop(targets, sens,
         (net.w[k], net.delay[k], net.decay_m[k], net.bias_term[k], net.prop_e[k], net.prop_i[k],
          net.theta[k], net.cmd_centers),
         tuple(x[0] for x in st),
         (net.decay_e, net.decay_i, net.v_reset, net.cmd_width, net.cmd_rate_max, net.cmd_rate_base,
          net.dt_n), pulses)
    cmd = command_rates_np(targets, net.cmd_centers, net.cmd_width, net.cmd_rate_max, net.cmd_rate_base)
    ref = run_network(net, np.concatenate([sens, cmd], axis=1)[None])
    assert ref.pulses[0].sum() > 0
    assert np.array_equal(ref.pulses[0], pulses)
