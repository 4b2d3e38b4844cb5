"""Fitness terms: the effort modes (spikes, energy) and steadiness, by hand and on the real kernel."""

from types import SimpleNamespace

import numpy as np
import pytest

import genomes
import neuroevo
from neuroevo.errors import UserError
from neuroevo.config import FITNESS_TERMS, parse_experiment
from neuroevo.evolution.fitness import metric_of, score_metrics
from neuroevo.sim.tasks import HoldTask
from plant import PlantParams

PLANT = PlantParams()


def _metrics(n=2):
    """Hand-made metrics of ``n`` individuals, two episodes each."""
    z = np.zeros((n, 2))
    return SimpleNamespace(
        error_rms=np.array([[0.1, 0.3], [0.2, 0.2]])[:n], overshoot=z.copy(), desens=z.copy(),
        pain=z.copy(), contact=z.copy(),
        effort=np.array([[0.2, 0.4], [0.5, 0.5]])[:n],
        effort_energy=np.array([[0.1, 0.3], [0.8, 0.6]])[:n],
        force_cv=np.array([[0.05, 0.15], [0.4, 0.2]])[:n],
        diverged=np.zeros((n, 2), bool))


def test_terms_registry_has_steadiness_last_with_weight_zero():
    cfg = parse_experiment("{}\n")
    assert FITNESS_TERMS[-1] == "steadiness" and cfg.fitness.weights.steadiness == 0.0
    assert cfg.fitness.effort_mode == "spikes"
    assert metric_of("steadiness", cfg.fitness) == "force_cv"
    assert metric_of("effort", cfg.fitness) == "effort"


def test_effort_modes_and_steadiness_by_hand():
    m = _metrics()
    spikes = parse_experiment("fitness: {weights: {error: 1.0, effort: 0.5, desens: 0, pain: 0, "
                              "steadiness: 2.0}}\n").fitness
    energy = parse_experiment("fitness: {effort_mode: energy, weights: {error: 1.0, effort: 0.5, "
                              "desens: 0, pain: 0, steadiness: 2.0}}\n").fitness
    a = score_metrics(m, spikes, 2)
    b = score_metrics(m, energy, 2)
    i_eff, i_st = FITNESS_TERMS.index("effort"), FITNESS_TERMS.index("steadiness")
    assert a.terms[:, i_eff].tolist() == pytest.approx([0.3, 0.5])      # mean of effort
    assert b.terms[:, i_eff].tolist() == pytest.approx([0.2, 0.7])      # mean of effort_energy
    assert a.terms[:, i_st].tolist() == pytest.approx([0.1, 0.3])       # mean of force_cv
    # error 0.2 / 0.2, effort, steadiness 2 x
    assert a.score.tolist() == pytest.approx([0.2 + 0.15 + 0.2, 0.2 + 0.25 + 0.6])
    assert b.score.tolist() == pytest.approx([0.2 + 0.10 + 0.2, 0.2 + 0.35 + 0.6])


def test_steadiness_weight_zero_leaves_the_score_bits():
    m = _metrics()
    base = parse_experiment("{}\n").fitness
    s = score_metrics(m, base, 2)
    w = base.weights
    # the cost without the steadiness term, summed in the same order
    ref = np.zeros(2)
    for i, t in enumerate(FITNESS_TERMS[:-1]):
        ref = ref + getattr(w, t) * s.terms[:, i]
    assert s.score.tobytes() == ref.tobytes()
    # and metrics without force_cv at all score the same (weight 0: not needed)
    d = dict(vars(m))
    d.pop("force_cv")
    d.pop("effort_energy")
    assert score_metrics(SimpleNamespace(**d), base, 2).score.tobytes() == s.score.tobytes()


def test_a_needed_metric_missing_is_an_error():
    m = _metrics()
    d = dict(vars(m))
    d.pop("effort_energy")
    energy = parse_experiment("fitness: {effort_mode: energy}\n").fitness
    with pytest.raises(ValueError, match="effort_energy"):
        score_metrics(SimpleNamespace(**d), energy, 2)


def test_bad_effort_mode_is_a_one_line_error():
    with pytest.raises(UserError) as ei:
        parse_experiment("fitness: {effort_mode: calories}\n", "x.yaml")
    assert "effort_mode" in str(ei.value) and "\n" not in str(ei.value)


def test_kernel_effort_energy_equals_numpy_over_the_traced_pulses():
    # reference: the traced pulses weighted by the plant's nominal C0, by NumPy
    enc = genomes.make_encoding("direct")
    g = enc.random_genomes(np.random.default_rng(31), 3)
    task = HoldTask(episodes=2, duration_s=1.0, settle_s=0.2)
    m = neuroevo.evaluate(g, enc, task, PLANT, 2, 0, trace_individuals=[0, 1, 2])
    c0 = np.asarray(PLANT.mu_c0_gf, dtype=np.float64)
    assert len(set(c0.tolist())) > 1                      # units of different sizes
    n_differs = 0
    for row in range(3):
        p = m.trace[row]["pulses"].astype(np.float64)     # (n_ep, n_steps, n_mu)
        for e in range(2):
            ref = float((p[e] * c0).sum() / (p.shape[1] * c0.sum()))
            assert m.effort_energy[row, e] == pytest.approx(ref, rel=1e-12, abs=1e-15)
            assert m.effort[row, e] == pytest.approx(p[e].mean(), rel=1e-12)
            n_differs += abs(m.effort_energy[row, e] - m.effort[row, e]) > 1e-6
    assert n_differs > 0                                   # the weighting matters
    assert m.effort.max() > 0


def test_equal_use_of_every_unit_costs_the_same_in_both_modes():
    # the normalisation: every unit driven every step (a wired network, one command spike fires
    # every motoneuron) gives effort = effort_energy = 1 up to the first steps before it fires
    from genomes import build_network_arrays
    from neuroevo.sim.closed_loop import run_closed_loop

    n_mu = PLANT.n_mu
    w = np.zeros((1, 14, n_mu))
    w[0, 13, :] = 150.0
    net = build_network_arrays(w, np.ones(w.shape, np.int32), 0.0, 0.02, 20.0, n_sens=13, n_cmd=1,
                               n_inter=0, n_mu=n_mu, tau_e=5e-3, tau_i=10e-3, t_ref=2e-3)
    ep = HoldTask(episodes=1, duration_s=1.0, settle_s=0.1).make_episodes(0, 0, PLANT.dt_s)
    pa = PLANT.kernel_arrays()
    sc, _, div, tr = run_closed_loop(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target,
                                     ep.ext_torque, ep.settle_steps, record=True)
    from neuroevo.sim.closed_loop import trace_columns
    p = tr[0][:, trace_columns(n_mu, 14)["pulses"]]
    rows_all = (p == 1).all(axis=1) | (p == 0).all(axis=1)
    assert rows_all.all()                                  # every unit together, or none
    assert sc["effort"][0, 0] > 0.5
    assert sc["effort_energy"][0, 0] == pytest.approx(sc["effort"][0, 0], rel=1e-12)


# ---- effort_mode metabolic (issue 20) ----------------------------------------------------

#: activation-maintenance heat rates [W/kg] by hand: Umberger, Gerritsen & Martin 2003,
#: 1.28 %FT + 25 -> S (0 % fast) 25, FF (100 %) 153, FR our 50 %: 89
_HEAT = np.array([25.0, 89.0, 153.0])


def test_metabolic_mode_by_hand():
    m = _metrics()
    m.effort_metabolic = np.array([[0.05, 0.15], [0.9, 0.7]])
    fit = parse_experiment("fitness: {effort_mode: metabolic, weights: {error: 1.0, effort: 0.5, "
                           "desens: 0, pain: 0}}\n").fitness
    assert metric_of("effort", fit) == "effort_metabolic"
    s = score_metrics(m, fit, 2)
    assert s.terms[:, FITNESS_TERMS.index("effort")].tolist() == pytest.approx([0.1, 0.8])
    assert s.score.tolist() == pytest.approx([0.2 + 0.05, 0.2 + 0.4])


@pytest.mark.parametrize("pool", ["seed", "graded"])
@pytest.mark.parametrize("kernel", ["lockstep", "pair"])
def test_kernel_effort_metabolic_equals_numpy_over_the_traced_pulses(pool, kernel):
    plant = PlantParams(pool=pool, pool_units=5, pool_fraction_S=0.6, pool_fraction_FR=0.2,
                        pool_fraction_FF=0.2)
    enc = genomes.make_encoding("direct", n_mu=plant.n_mu)
    g = enc.random_genomes(np.random.default_rng(7), 3)
    task = HoldTask(episodes=2, duration_s=1.0, settle_s=0.2)
    m = neuroevo.evaluate(g, enc, task, plant, 2, 0, trace_individuals=[0, 1, 2], kernel=kernel)
    w = np.asarray(plant.mu_c0_gf) * _HEAT[np.asarray(plant.mu_type)]   # cost of a pulse
    for row in range(3):
        p = m.trace[row]["pulses"].astype(np.float64)     # (n_ep, n_steps, n_mu)
        for e in range(2):
            ref = float((p[e] * w).sum() / (p.shape[1] * w.sum()))
            assert m.effort_metabolic[row, e] == pytest.approx(ref, rel=1e-12, abs=1e-15)
    assert m.effort_metabolic.max() > 0


def test_metabolic_cost_orders_s_below_ff_per_unit_force():
    # the same force-time (sum of C0 over the pulses) bought with S pulses or with FF pulses
    p = PlantParams(pool="graded", pool_units=40)
    c0, t = np.asarray(p.mu_c0_gf), np.asarray(p.mu_type)
    w = np.asarray(p.mu_cost)
    s_unit, ff_unit = np.flatnonzero(t == 0)[-1], np.flatnonzero(t == 2)[0]
    per_gf = w / c0                                       # cost per gf of force-time
    assert per_gf[s_unit] * 6 < per_gf[ff_unit]          # 25 vs 153 W/kg: 6.1x
    assert per_gf[s_unit] == pytest.approx(25.0) and per_gf[ff_unit] == pytest.approx(153.0)
