"""The fused closed-loop kernel: hand-wired networks against the plant, metrics, divergence, traces."""

import math

import numpy as np
import pytest

from genomes import build_network_arrays
from neuroevo.sim.closed_loop import METRIC_NAMES, run_closed_loop, trace_columns
from neuroevo.sim.tasks import HoldTask, WithdrawTask
from plant import PlantParams
from plant.layout import S_CUT

N_SENS, N_CMD = 13, 1
CMD = N_SENS  # presynaptic index of the single command neuron


def wired(params, drive, n_pop=1, scale=150.0, extra=None):
    """Networks with no interneurons; ``drive[m]`` muscles (0/1) get the command neuron's spikes.

    ``drive`` is a list (one entry per individual) of the muscle index driven, or None for none.
    ``extra(w, mu_muscle)`` may add connections.
    """
    n_mu = params.n_mu
    mus = np.asarray(params.mu_muscle)
    w = np.zeros((n_pop, N_SENS + N_CMD, n_mu))
    for k, m in enumerate(drive):
        if m is not None:
            w[k, CMD, mus == m] = scale  # mV per spike: one command spike fires the motoneuron
    if extra is not None:
        extra(w, mus)
    return build_network_arrays(w, np.ones(w.shape, np.int32), 0.0, 0.02, 20.0, n_sens=N_SENS,
                                n_cmd=N_CMD, n_inter=0, n_mu=n_mu, tau_e=5e-3, tau_i=10e-3, t_ref=2e-3)


def test_muscle_1_flexes_muscle_2_extends(run_kernel):
    # gravity off, so that only the muscles move the limb: muscle 1 pulls toward 0, muscle 2 toward pi
    p = PlantParams.from_dict({**PlantParams().to_dict(), "g_m_per_s2": 0.0})
    ep = HoldTask(episodes=1, duration_s=1.5, settle_s=0.1, theta0_deg=90.0,
                  theta0_jitter_deg=0.0).make_episodes(0, 0, p.dt_s)
    net = wired(p, [0, 1, None], n_pop=3)
    _, spk, div, tr = run_kernel(net, p, ep, record=True)
    assert not div.any()
    th = tr[:, :, trace_columns(p.n_mu, net.n_in)["theta"]][:, :, 0]
    th0 = math.pi / 2
    flex, ext, passive = th[0], th[1], th[2]
    assert flex[-1] < th0 - 0.5 and np.all(np.diff(flex[:50]) < 0)   # theta decreases toward 0
    assert ext[-1] > th0 + 0.5 and np.all(np.diff(ext[:50]) > 0)     # toward pi
    assert abs(passive[-1] - th0) < abs(flex[-1] - th0) / 5
    mus = np.asarray(p.mu_muscle)
    assert spk[0, 0][mus == 0].min() > 50 and spk[0, 0][mus == 1].max() == 0
    assert spk[1, 0][mus == 1].min() > 50 and spk[1, 0][mus == 0].max() == 0


def test_muscle_1_flexes_against_gravity(run_kernel):
    p = PlantParams()
    ep = HoldTask(episodes=1, duration_s=1.5, theta0_deg=90.0, theta0_jitter_deg=0.0).make_episodes(0, 0, p.dt_s)
    _, _, div, tr = run_kernel(wired(p, [0]), p, ep, record=True)
    th = tr[0, :, 0]
    assert not div.any()
    assert th[-1] < math.pi / 2 - 0.5


def test_metrics_agree_with_trace(run_kernel):
    p = PlantParams()
    ep = HoldTask(episodes=2, duration_s=1.0, settle_s=0.3, target_deg=60.0, theta0_deg=100.0,
                  theta0_jitter_deg=10.0).make_episodes(3, 0, p.dt_s)
    net = wired(p, [0, 1], n_pop=2, scale=60.0)
    sc, spk, div, tr = run_kernel(net, p, ep, record=True)
    sc0, spk0, div0, none = run_kernel(net, p, ep, record=False)
    assert none is None
    for k in METRIC_NAMES:
        assert np.array_equal(sc[k], sc0[k]), k
    assert np.array_equal(spk, spk0) and np.array_equal(div, div0)
    cols = trace_columns(p.n_mu, net.n_in)
    for k in range(2):
        for e in range(2):
            row = tr[k * 2 + e]
            theta, target = row[:, cols["theta"]][:, 0], row[:, cols["target"]][:, 0]
            assert np.array_equal(target, ep.target[e])
            err = theta[ep.settle_steps:] - target[ep.settle_steps:]
            assert sc["error_rms"][k, e] == pytest.approx(math.sqrt(np.mean(err ** 2)), rel=1e-12)
            assert sc["effort"][k, e] == pytest.approx(row[:, cols["pulses"]].mean(), rel=1e-12)
            assert np.array_equal(row[:, cols["mn_spikes"]].sum(axis=0).astype(np.int64), spk[k, e])
            c0 = row[:, cols["c0"]]
            nominal = np.asarray(p.mu_c0_gf)
            assert sc["desens"][k, e] == pytest.approx(np.mean(1.0 - c0 / nominal), rel=1e-9, abs=1e-15)
            # approach from above (theta0 > target): overshoot = the largest dip below the target
            assert sc["overshoot"][k, e] == pytest.approx(max(0.0, np.max(target - theta)), abs=1e-15)
    assert sc["effort"][0, 0] > 0.1


def test_huge_weights_diverge_to_a_finite_worst_score(run_kernel):
    p = PlantParams()
    ep = HoldTask(episodes=2, duration_s=1.0, settle_s=0.2).make_episodes(0, 0, p.dt_s)

    def recurrent_blowup(w, mus):
        w[:, :N_SENS + N_CMD, :] = 1e308  # every input spike adds 1e308 mV: overflows to inf

    net = wired(p, [0, None], n_pop=2, extra=recurrent_blowup)
    sc, spk, div, _ = run_kernel(net, p, ep)
    assert div.all()
    for k in METRIC_NAMES:
        assert np.all(np.isfinite(sc[k])), k
    assert np.all(sc["error_rms"] == math.pi) and np.all(sc["desens"] == 1.0)
    assert np.all(sc["effort"] == 1.0) and np.all(sc["pain"] == 1.0)
    # every other term at its worst too (closed_loop's docstring): overshoot pi, the contact the
    # whole 1 s episode, withdrawal -pi, the rest 1; the lockstep kernel writes the same
    worst = {"overshoot": math.pi, "contact": 1.0, "withdrawal": -math.pi, "limit": 1.0,
             "force_cv": 1.0, "effort_energy": 1.0, "effort_metabolic": 1.0}
    for kernel in ("pair", "lockstep"):
        sck, _, divk, _ = run_kernel(net, p, ep, kernel=kernel)
        assert divk.all()
        for k, v in worst.items():
            assert np.allclose(sck[k], v, rtol=0, atol=1e-12), (kernel, k)
    # a sane network beside it is unaffected
    both = wired(p, [0, None], n_pop=2)
    sc2, _, div2, _ = run_kernel(both, p, ep)
    assert not div2.any() and np.all(sc2["error_rms"] < math.pi)


def test_withdrawal_reflex_shortens_contact(run_kernel):
    p = PlantParams()
    task = WithdrawTask(obstacle_deg=110.0, theta0_deg=80.0, theta0_jitter_deg=2.0, beyond_deg=30.0,
                        episodes=1, duration_s=2.0, settle_s=0.5)
    pw = PlantParams.from_dict({**p.to_dict(), **task.plant_overrides()})
    ep = task.make_episodes(0, 0, pw.dt_s)

    def reflex(w, mus):  # cutaneous contact -> flexors on, extensors off
        w[1, S_CUT, mus == 0] = 300.0
        w[1, S_CUT, mus == 1] = -300.0

    net = wired(pw, [1, 1], n_pop=2, scale=60.0, extra=reflex)
    sc, _, div, _ = run_kernel(net, pw, ep)
    assert not div.any()
    no_reflex, with_reflex = sc["contact"][0, 0], sc["contact"][1, 0]
    assert no_reflex > 1.0          # pressed into the obstacle most of the episode
    assert with_reflex < 0.5 * no_reflex
    assert sc["withdrawal"][1, 0] > sc["withdrawal"][0, 0]
    assert sc["withdrawal"][0, 0] <= 0.0   # pressed in: on the obstacle's side


def test_shape_mismatch_is_refused(run_kernel):
    p = PlantParams()
    ep = HoldTask(episodes=1, duration_s=0.2, settle_s=0.0).make_episodes(0, 0, p.dt_s)
    net = build_network_arrays(np.zeros((1, N_SENS + N_CMD, 4)), np.ones((1, N_SENS + N_CMD, 4), np.int32),
                               0.0, 0.02, 20.0, n_sens=N_SENS, n_cmd=N_CMD, n_inter=0, n_mu=4,
                               tau_e=5e-3, tau_i=10e-3, t_ref=2e-3)
    with pytest.raises(ValueError, match="motor units"):
        run_kernel(net, p, ep)


def test_plant_blowup_is_flagged_and_stops_cleanly():
    p = PlantParams()
    ep = HoldTask(episodes=2, duration_s=0.5, settle_s=0.1).make_episodes(0, 0, p.dt_s)
    ext = ep.ext_torque.copy()
    ext[1, 10:] = np.nan  # episode 1 only: a NaN push makes theta NaN (an inf one is clamped by the hard limit)
    sc, spk, div, tr = run_closed_loop(wired(p, [0]), *p.kernel_arrays(), ep.theta0, ep.omega0,
                                       ep.target, ext, ep.settle_steps, record=True)
    assert div.tolist() == [[False, True]]
    assert sc["error_rms"][0, 1] == math.pi and sc["error_rms"][0, 0] < math.pi
    assert all(np.all(np.isfinite(sc[k])) for k in METRIC_NAMES)
    assert np.all(tr[1, 11:] == 0.0) and np.all(np.isfinite(tr))  # integration stopped at the bad step


def test_serial_and_parallel_builds_agree_bitwise(run_kernel):
    # guards the numba parallel traps (dropped writes through NamedTuple fields in prange)
    import genomes

    enc = genomes.make_encoding("direct")
    net = enc.decode(enc.random_genomes(np.random.default_rng(8), 3))
    p = PlantParams()
    ep = HoldTask(episodes=2, duration_s=0.5, settle_s=0.1).make_episodes(4, 0, p.dt_s)
    noise = 0.2 * np.random.default_rng(1).standard_normal((6, ep.n_steps, net.n_in))
    a = run_kernel(net, p, ep, noise=noise, record=True, parallel=True)
    b = run_kernel(net, p, ep, noise=noise, record=True, parallel=False)
    for k in METRIC_NAMES:
        assert np.array_equal(a[0][k], b[0][k]), k
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2]) and np.array_equal(a[3], b[3])
    assert a[1].sum() > 0
