"""neuroevo.sim.evaluate: determinism (batch split, threads, seeds, index_offset), traces, refusals."""

import math

import numba
import numpy as np
import pytest

import genomes
import neuroevo
from neuroevo.errors import UserError
from neuroevo.sim.evaluate import METRIC_FIELDS, Metrics
from neuroevo.sim.tasks import HoldTask, TrackTask, WithdrawTask
from plant import PlantParams

ENC = genomes.make_encoding("direct")
PLANT = PlantParams()
TASK = HoldTask(episodes=2, duration_s=1.0, settle_s=0.2)


def genes(n, seed=0, enc=ENC):
    return enc.random_genomes(np.random.default_rng(seed), n)


def test_shapes_and_api():
    m = neuroevo.evaluate(genes(3), ENC, TASK, PLANT, 1, 0)
    assert isinstance(m, neuroevo.Metrics)
    for f in METRIC_FIELDS:
        a = getattr(m, f)
        assert a.shape[:2] == (3, 2), f
        if a.dtype.kind == "f":
            assert np.all(np.isfinite(a)), f
    assert m.spikes_per_mu.shape == (3, 2, PLANT.n_mu)
    assert m.diverged.dtype == np.bool_ and m.trace is None
    assert Metrics.from_dict(m.as_dict()).equal(m)
    assert m.effort.max() > 0.0  # random networks do drive the motor units


def test_batched_equals_one_at_a_time():
    g = genes(4, seed=1)
    whole = neuroevo.evaluate(g, ENC, TASK, PLANT, 5, 2)
    for i in range(4):
        one = neuroevo.evaluate(g[i:i + 1], ENC, TASK, PLANT, 5, 2, index_offset=i)
        for f in METRIC_FIELDS:
            assert np.array_equal(getattr(one, f)[0], getattr(whole, f)[i]), (i, f)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_one_thread_equals_two_threads(assert_same_metrics):
    g = genes(5, seed=2)
    before = numba.get_num_threads()
    m1 = neuroevo.evaluate(g, ENC, TASK, PLANT, 3, 0, threads=1)
    assert numba.get_num_threads() == before
    m2 = neuroevo.evaluate(g, ENC, TASK, PLANT, 3, 0, threads=2)
    assert_same_metrics(m1, m2)


def test_index_offset_split_equals_unsplit_with_noise():
    g = genes(5, seed=3)
    kw = dict(noise_sigma=0.3)
    whole = neuroevo.evaluate(g, ENC, TASK, PLANT, 9, 1, **kw)
    a = neuroevo.evaluate(g[:2], ENC, TASK, PLANT, 9, 1, index_offset=0, **kw)
    b = neuroevo.evaluate(g[2:], ENC, TASK, PLANT, 9, 1, index_offset=2, **kw)
    for f in METRIC_FIELDS:
        assert np.array_equal(np.concatenate([getattr(a, f), getattr(b, f)]), getattr(whole, f)), f
    # the offset matters: the same rows keyed as 0.. differ once noise is on
    wrong = neuroevo.evaluate(g[2:], ENC, TASK, PLANT, 9, 1, index_offset=0, **kw)
    assert not np.array_equal(wrong.spikes_per_mu, whole.spikes_per_mu[2:])
    quiet = neuroevo.evaluate(g, ENC, TASK, PLANT, 9, 1)
    assert not np.array_equal(quiet.spikes_per_mu, whole.spikes_per_mu)


def test_same_seed_same_result_different_seed_different(assert_same_metrics):
    task = TrackTask(episodes=2, duration_s=1.0, settle_s=0.2)
    g = genes(2, seed=4)
    a = neuroevo.evaluate(g, ENC, task, PLANT, 11, 0)
    b = neuroevo.evaluate(g, ENC, task, PLANT, 11, 0)
    c = neuroevo.evaluate(g, ENC, task, PLANT, 12, 0)
    assert_same_metrics(a, b)
    assert not np.array_equal(a.error_rms, c.error_rms)


def test_diverging_genome_gets_flagged_finite_worst_score():
    enc = genomes.make_encoding("direct", w_max_mv=1e308)
    g = genes(2, seed=5, enc=enc)
    g[0] = enc.upper                 # every weight at +1e308 mV: two coincident spikes overflow to inf
    sane = genes(1, seed=5)[0]
    m = neuroevo.evaluate(g, enc, TASK, PLANT, 1, 0)
    assert m.diverged[0].all()
    assert np.all(m.error_rms[0] == math.pi) and np.all(m.effort[0] == 1.0)
    for f in METRIC_FIELDS:
        a = getattr(m, f)
        if a.dtype.kind == "f":
            assert np.all(np.isfinite(a)), f
    ok = neuroevo.evaluate(sane[None], ENC, TASK, PLANT, 1, 0)
    assert not ok.diverged.any()


def test_trace_metrics_equal_untraced_and_trace_contents(assert_same_metrics):
    g = genes(4, seed=6)
    plain = neuroevo.evaluate(g, ENC, TASK, PLANT, 2, 0)
    traced = neuroevo.evaluate(g, ENC, TASK, PLANT, 2, 0, trace_individuals=[3, 1], index_offset=10)
    plain10 = neuroevo.evaluate(g, ENC, TASK, PLANT, 2, 0, index_offset=10)
    assert_same_metrics(plain, traced)
    assert_same_metrics(plain, plain10)   # no noise: the offset changes nothing
    assert sorted(traced.trace) == [1, 3]
    tr = traced.trace[3]
    n_steps = 100
    assert tr["individual"] == 13 and tr["dt_s"] == PLANT.dt_s
    assert tr["theta"].shape == (2, n_steps) and tr["force"].shape == (2, n_steps, 2)
    assert tr["c0"].shape == (2, n_steps, PLANT.n_mu) and tr["afferents"].shape == (2, n_steps, 13)
    assert tr["sensory_spikes"].shape == (2, n_steps, 13)
    assert np.array_equal(tr["mn_spikes"].sum(axis=1), plain.spikes_per_mu[3])
    assert np.allclose(tr["pulses"].mean(axis=(1, 2)), plain.effort[3], rtol=1e-12, atol=0)
    assert np.array_equal(tr["target"], np.broadcast_to(tr["target"][:, :1], tr["target"].shape))


def test_withdraw_applies_obstacle_override():
    task = WithdrawTask(episodes=1, duration_s=1.5, settle_s=0.2)
    m = neuroevo.evaluate(genes(2, seed=7), ENC, task, PLANT, 1, 0)
    assert PLANT.obstacle_enabled is False
    assert m.contact.max() > 0.0   # gravity takes the limb onto the obstacle


@pytest.mark.parametrize("kwargs, needle", [
    (dict(genomes=np.zeros((2, 5))), "genomes"),
    (dict(genomes=np.full((1, ENC.n_genes), np.nan)), "NaN"),
    (dict(threads=0), "threads"),
    (dict(threads=10_000), "threads"),
    (dict(trace_individuals=[7]), "trace_individuals"),
    (dict(index_offset=-1), "index_offset"),
    (dict(task={"name": "hold", "bogus": 1}), "task.bogus"),
])
def test_bad_input_is_one_user_error(kwargs, needle):
    args = dict(genomes=genes(2), encoding=ENC, task=TASK, plant_params=PLANT, seed=0, generation=0)
    args.update(kwargs)
    with pytest.raises(UserError, match=needle):
        neuroevo.evaluate(args.pop("genomes"), args.pop("encoding"), args.pop("task"),
                          args.pop("plant_params"), args.pop("seed"), args.pop("generation"), **args)


def test_import_neuroevo_is_light():
    import subprocess
    import sys

    code = ("import sys, neuroevo; assert 'neuroevo.sim.closed_loop' not in sys.modules, 'kernels imported'; "
            "assert callable(neuroevo.evaluate); assert neuroevo.Metrics is not None; "
            "assert 'neuroevo.sim.closed_loop' not in sys.modules; print('ok')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_every_task_deterministic_across_threads_and_splits(task_name, assert_same_metrics):
    from neuroevo.sim.tasks import make_task

    task = make_task({"name": task_name, "episodes": 2, "duration_s": 1.0, "settle_s": 0.2})
    g = genes(3, seed=9)
    whole = neuroevo.evaluate(g, ENC, task, PLANT, 4, 3, threads=min(2, numba.config.NUMBA_NUM_THREADS))
    one = neuroevo.evaluate(g, ENC, task, PLANT, 4, 3, threads=1)
    assert_same_metrics(whole, one)
    a = neuroevo.evaluate(g[:1], ENC, task, PLANT, 4, 3, index_offset=0)
    b = neuroevo.evaluate(g[1:], ENC, task, PLANT, 4, 3, index_offset=1)
    for f in METRIC_FIELDS:
        assert np.array_equal(np.concatenate([getattr(a, f), getattr(b, f)]), getattr(whole, f)), f
    assert not whole.diverged.any()


def test_task_encoder_noise_is_the_default_noise(assert_same_metrics):
    g = genes(3, seed=6)
    noisy_task = HoldTask(episodes=2, duration_s=1.0, settle_s=0.2, encoder_noise_sigma=0.3)
    from_task = neuroevo.evaluate(g, ENC, noisy_task, PLANT, 9, 1)
    explicit = neuroevo.evaluate(g, ENC, TASK, PLANT, 9, 1, noise_sigma=0.3)
    assert_same_metrics(from_task, explicit)
    assert not np.array_equal(from_task.spikes_per_mu, neuroevo.evaluate(g, ENC, TASK, PLANT, 9, 1).spikes_per_mu)
    # an explicit argument wins over the task's value
    assert_same_metrics(neuroevo.evaluate(g, ENC, noisy_task, PLANT, 9, 1, noise_sigma=0.0),
                neuroevo.evaluate(g, ENC, TASK, PLANT, 9, 1))


def test_force_cv_equals_numpy_over_the_traced_force():
    # independent reference: NumPy's mean and population s.d. of the recorded muscle forces
    # over the post-settle steps, combined as (sd1 + sd2) / (mean1 + mean2)
    task = HoldTask(episodes=2, duration_s=1.0, settle_s=0.3, theta0_jitter_deg=8.0)
    g = genes(3, seed=21)
    m = neuroevo.evaluate(g, ENC, task, PLANT, 4, 0, trace_individuals=[0, 1, 2])
    settle = task.make_episodes(4, 0, PLANT.dt_s).settle_steps
    assert settle == 30
    n_checked = 0
    for row in range(3):
        force = m.trace[row]["force"]                    # (n_ep, n_steps, 2) [N]
        for e in range(2):
            f = force[e, settle:]
            ref = (f[:, 0].std() + f[:, 1].std()) / (f[:, 0].mean() + f[:, 1].mean())
            assert m.force_cv[row, e] == pytest.approx(ref, rel=1e-9, abs=1e-15)
            n_checked += ref > 1e-3
    assert n_checked > 0   # at least one episode with a force that varies


def test_force_cv_of_a_passive_limb_and_of_an_empty_window():
    # no motor-unit drive, gravity off: the forces are passive tension only (small, slow changes)
    from neuroevo.sim.closed_loop import run_closed_loop, trace_columns
    from genomes import build_network_arrays

    p = PlantParams.from_dict({**PLANT.to_dict(), "g_m_per_s2": 0.0})
    n_in = 14
    net = build_network_arrays(np.zeros((1, n_in, p.n_mu)), np.ones((1, n_in, p.n_mu), np.int32),
                               0.0, 0.02, 20.0, n_sens=13, n_cmd=1, n_inter=0, n_mu=p.n_mu,
                               tau_e=5e-3, tau_i=10e-3, t_ref=2e-3)
    pa = p.kernel_arrays()
    ep = HoldTask(episodes=1, duration_s=1.0, settle_s=0.0, theta0_jitter_deg=0.0).make_episodes(0, 0, p.dt_s)
    sc, spk, div, tr = run_closed_loop(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target,
                                       ep.ext_torque, ep.settle_steps, record=True)
    assert spk.sum() == 0 and not div.any()
    f = tr[0, :, trace_columns(p.n_mu, n_in)["force"]]
    assert f.mean() > 0.0
    ref = (f[:, 0].std() + f[:, 1].std()) / (f[:, 0].mean() + f[:, 1].mean())
    assert sc["force_cv"][0, 0] == pytest.approx(ref, rel=1e-9, abs=1e-15)
    # an empty window (settle beyond the episode) gives 0, as error_rms does
    sc2, _, _, _ = run_closed_loop(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target,
                                   ep.ext_torque, ep.n_steps + 5)
    assert sc2["force_cv"][0, 0] == 0.0 and sc2["error_rms"][0, 0] == 0.0
