"""genomes.network.run_network against an independent NumPy LIF network (fast tier, issue 13).

The reference below is written from the model (docs/controllers.md), not from the
kernel: pulse-generator inputs (phase += rate (1 + noise) dt, fire at 1, keep the
remainder), exact-step LIF neurons with exponential excitatory and inhibitory synaptic
currents (the textbook propagator tau_s / (tau_s - tau_m) (e^{-dt/tau_s} - e^{-dt/tau_m})),
an absolute refractory period, and synaptic delays kept as a queue of future arrivals
indexed by absolute sub-step (no ring).  Motoneurons do not project; a motor unit's pulse
for a plant step is the OR of its motoneuron's spikes over the step's sub-steps.
Random networks with interneurons, both signs of weight, every delay 1..5 and encoder
noise: the spike rasters must be identical.
"""
import numpy as np
import pytest

from genomes.network import build_network_arrays, run_network

N_SENS, N_CMD, N_INTER, N_MU = 13, 3, 12, 8
DT, SUBSTEPS, MAX_DELAY = 1e-3, 10, 5
TAU_E, TAU_I, T_REF = 5e-3, 10e-3, 2e-3


def _random_networks(n_pop, seed):
    rng = np.random.default_rng(seed)
    n_pre, n_post = N_SENS + N_CMD + N_INTER, N_INTER + N_MU
    mask = rng.random((n_pop, n_pre, n_post)) < 0.35
    w = np.where(mask, rng.normal(0.0, 9.0, (n_pop, n_pre, n_post)), 0.0)
    w[:, :N_SENS + N_CMD, :] = np.abs(w[:, :N_SENS + N_CMD, :]) * 1.5   # inputs excite
    delay = rng.integers(1, MAX_DELAY + 1, (n_pop, n_pre, n_post))
    bias = rng.uniform(0.0, 14.0, (n_pop, n_post))
    tau_m = rng.uniform(0.008, 0.04, (n_pop, n_post))
    theta = rng.uniform(10.0, 20.0, (n_pop, n_post))
    return dict(w=w, delay=delay, bias=bias, tau_m=tau_m, theta=theta)


def reference(w, delay, bias, tau_m, theta, rates, noise, *, v_reset=0.0):
    """Raster ``(n_sub, n_neurons)`` uint8 and pulses ``(n_steps, n_mu)`` of one network."""
    n_steps, n_in = rates.shape
    n_pre, n_post = w.shape
    n_sub = n_steps * SUBSTEPS
    dm = np.exp(-DT / tau_m)
    de, di = np.exp(-DT / TAU_E), np.exp(-DT / TAU_I)
    pe = TAU_E / (TAU_E - tau_m) * (de - dm)
    pi = TAU_I / (TAU_I - tau_m) * (di - dm)
    n_ref = int(round(T_REF / DT))
    arrive_e = np.zeros((n_sub + MAX_DELAY + 1, n_post))
    arrive_i = np.zeros((n_sub + MAX_DELAY + 1, n_post))
    phase = np.zeros(n_in)
    v = np.full(n_post, v_reset)
    ie, ii = np.zeros(n_post), np.zeros(n_post)
    refr = np.zeros(n_post, dtype=int)
    raster = np.zeros((n_sub, n_in + n_post), np.uint8)
    pulses = np.zeros((n_steps, N_MU), np.uint8)
    for step in range(n_steps):
        inc = np.maximum(rates[step] * (1.0 + noise[step]), 0.0) * DT
        for s in range(SUBSTEPS):
            t = step * SUBSTEPS + s
            phase = phase + inc
            f_in = phase >= 1.0
            phase = np.where(f_in, np.minimum(phase - 1.0, 1.0), phase)
            ie = ie + arrive_e[t]
            ii = ii + arrive_i[t]
            held = refr > 0
            v_new = v * dm + bias * (1.0 - dm) + ie * pe + ii * pi
            f_post = ~held & (v_new >= theta)
            v = np.where(held | f_post, v_reset, v_new)
            refr = np.where(held, refr - 1, np.where(f_post, n_ref, 0))
            ie, ii = ie * de, ii * di
            spikes = np.concatenate([f_in, f_post])
            raster[t] = spikes
            for j in np.nonzero(spikes[:n_pre])[0]:          # motoneurons do not project
                for i in np.nonzero(w[j])[0]:
                    if w[j, i] > 0:
                        arrive_e[t + delay[j, i], i] += w[j, i]
                    else:
                        arrive_i[t + delay[j, i], i] += w[j, i]
            pulses[step] |= f_post[N_INTER:].astype(np.uint8)
    return raster, pulses


@pytest.fixture(scope="module")
def case():
    n_pop, n_steps = 3, 250
    p = _random_networks(n_pop, seed=5)
    net = build_network_arrays(p["w"], p["delay"], p["bias"], p["tau_m"], p["theta"],
                               n_sens=N_SENS, n_cmd=N_CMD, n_inter=N_INTER, n_mu=N_MU,
                               tau_e=TAU_E, tau_i=TAU_I, t_ref=T_REF, dt_n=DT, substeps=SUBSTEPS,
                               max_delay=MAX_DELAY)
    rng = np.random.default_rng(6)
    rates = rng.uniform(0.0, 150.0, (n_pop, n_steps, N_SENS + N_CMD))
    rates[:, :, 2] = 0.0                                    # a silent input
    rates[:, 100:140, 4] = 2000.0                           # a saturated one (every sub-step)
    noise = 0.3 * rng.standard_normal((n_pop, n_steps, N_SENS + N_CMD))
    run = run_network(net, rates, noise, record_spikes=True)
    return p, rates, noise, run


def test_the_networks_are_busy(case):
    """Every population of neurons fires, inhibition and every delay are in use."""
    p, _r, _n, run = case
    counts = run.counts
    n_in = N_SENS + N_CMD
    assert counts[:, n_in:n_in + N_INTER].sum(axis=1).min() > 100       # interneurons
    assert counts[:, n_in + N_INTER:].sum(axis=1).min() > 100           # motoneurons
    assert (p["w"] < 0).any() and set(np.unique(p["delay"])) == set(range(1, MAX_DELAY + 1))


@pytest.mark.parametrize("k", range(3))
def test_run_network_equals_the_numpy_reference(case, k):
    p, rates, noise, run = case
    raster, pulses = reference(p["w"][k], p["delay"][k], p["bias"][k], p["tau_m"][k],
                               p["theta"][k], rates[k], noise[k])
    assert np.array_equal(run.spikes[k], raster)
    assert np.array_equal(run.pulses[k], pulses)
    assert np.array_equal(run.counts[k], raster.sum(axis=0))


def test_negative_control_delays_matter(case):
    """The comparison can tell: the reference with every delay one sub-step longer differs."""
    p, rates, noise, run = case
    longer = np.minimum(p["delay"][0] + 1, MAX_DELAY)
    raster, _ = reference(p["w"][0], longer, p["bias"][0], p["tau_m"][0], p["theta"][0],
                          rates[0], noise[0])
    assert not np.array_equal(run.spikes[0], raster)
