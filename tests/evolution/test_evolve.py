"""The generation loop, algorithms, operators and fitness (a cheap stand-in evaluator).

The real kernel is exercised by test_resume.py / test_cli.py; here the
evaluator is a closed-form function of the genes so every algorithm can be run
for many generations in milliseconds.
"""
import random
from types import SimpleNamespace

import numpy as np
import pytest

from neuroevo.config import FITNESS_TERMS, parse_experiment
from neuroevo.evolution.algorithms import ALGORITHMS
from neuroevo.evolution.loop import Evolution, genome_sha256
from neuroevo.evolution.fitness import DIVERGED_TERM, score_metrics
from neuroevo.evolution.operators import fitness_class

N_GENES = 8
LOWER = -2.0 * np.ones(N_GENES)
UPPER = 3.0 * np.ones(N_GENES)


def random_genomes(rng, n):
    return rng.uniform(LOWER, UPPER, size=(n, N_GENES))


def evaluate(genes, generation):
    """error = RMS distance to 0.5 (two episodes); effort = mean |gene|; gene 0 > 2.9 diverges."""
    n = genes.shape[0]
    e = np.sqrt(((genes - 0.5) ** 2).mean(axis=1))
    m = {k: np.zeros((n, 2)) for k in ("overshoot", "desens", "pain", "contact")}
    m["error_rms"] = np.stack([e, 1.1 * e], axis=1)
    m["effort"] = np.stack([np.abs(genes).mean(axis=1)] * 2, axis=1)
    m["diverged"] = np.zeros((n, 2), bool)
    m["diverged"][genes[:, 0] > 2.9, 1] = True
    return SimpleNamespace(**m)


def _cfg(alg, extra=""):
    alg, _, engine = alg.partition("-")
    if ALGORITHMS[alg].multiobjective:
        extra += "fitness: {mode: multiobjective, objectives: [error, effort]}\n"
    eng = f", engine: {engine}" if engine else ""
    return parse_experiment(f"population: 12\nalgorithm: {{name: {alg}{eng}}}\n{extra}",
                            "t.yaml")


def _engines(cls):
    """The engines an algorithm's schema offers beyond the default (e.g. ``numpy``)."""
    field = cls.Config.model_fields.get("engine")
    if field is None:
        return []
    import typing
    return [e for e in typing.get_args(field.annotation) if e != field.default]


#: Every registered algorithm, and each with every non-default engine ("ga-numpy").
ALGS = list(ALGORITHMS) + [f"{n}-{e}" for n, cls in ALGORITHMS.items() for e in _engines(cls)]


def test_algs_cover_the_registry():
    assert {"ga", "mu_plus_lambda", "cmaes", "nsga2", "ga-numpy", "mu_plus_lambda-numpy",
            "nsga2-numpy"} <= set(ALGS)
    from neuroevo.config import experiment_json_schema
    alg = experiment_json_schema()["properties"]["algorithm"]
    assert set(alg["discriminator"]["mapping"]) == set(ALGORITHMS)   # schema <-> registry


def _evolution(cfg):
    return Evolution.from_config(cfg, LOWER, UPPER, random_genomes, evaluate)


def _run(cfg, n):
    ev = _evolution(cfg)
    for _ in range(n):
        ev.step()
    return ev


@pytest.mark.parametrize("alg", ALGS)
def test_improves_and_stays_in_bounds(alg):
    ev = _evolution(_cfg(alg))
    seen = []
    orig = ev.evaluate

    def spy(genes, g):
        seen.append(genes.copy())
        return orig(genes, g)
    ev.evaluate = spy
    for _ in range(25):
        ev.step()
    allg = np.vstack(seen)
    assert allg.dtype == np.float64
    assert np.all(allg >= LOWER) and np.all(allg <= UPPER)
    first, last = ev.records[0], ev.records[-1]
    assert last["best_fitness"] < first["best_fitness"]
    assert last["error"]["min"] < first["error"]["min"]
    # hall of fame: best-first, distinct
    assert np.all(np.diff(ev.hof_score) >= 0)
    assert len({g.tobytes() for g in ev.hof_genes}) == len(ev.hof_genes)
    assert last["best_sha256"] == genome_sha256(ev.best_genes)


@pytest.mark.parametrize("alg", ALGS)
def test_same_seed_same_bits_and_global_random_untouched(alg):
    random.seed(123)
    before = random.getstate()
    a = _run(_cfg(alg), 6)
    assert random.getstate() == before          # the loop's stream is its own
    random.random()                               # disturbing the global stream ...
    b = _run(_cfg(alg), 6)
    assert a.records == b.records                 # ... changes nothing
    assert a.best_genes.tobytes() == b.best_genes.tobytes()
    c = _run(_cfg(alg, "seed: 7\n"), 6)
    assert c.records != a.records


@pytest.mark.parametrize("alg", ALGS)
def test_state_round_trip_continues_exactly(alg):
    cfg = _cfg(alg)
    straight = _run(cfg, 8)
    part = _run(cfg, 3)
    state, arrays = part.get_state()
    import json
    state = json.loads(json.dumps(state))       # what a checkpoint stores
    arrays = {k: np.array(v) for k, v in arrays.items()}
    cont = _evolution(cfg)
    cont.set_state(state, arrays)
    for _ in range(5):
        cont.step()
    assert cont.records == straight.records
    assert cont.best_genes.tobytes() == straight.best_genes.tobytes()


def test_built_from_plain_arguments_same_bits_as_from_yaml():
    """Evolution and the algorithms need no ExperimentConfig: plain arguments (operators as
    dicts) give the run the YAML gives, bit for bit."""
    from neuroevo.evolution.algorithms import GA, NSGA2
    cfg = parse_experiment("population: 12\nseed: 3\nalgorithm: {name: ga, elitism: 2, "
                           "cxpb: 0.6, mutation: {name: gaussian, sigma: 0.2}}\n")
    ga = GA(LOWER, UPPER, random_genomes, population=12, seed=3, elitism=2, cxpb=0.6,
            mutation={"name": "gaussian", "sigma": 0.2})
    plain = Evolution(ga, evaluate, seed=3)
    yaml_ = Evolution.from_config(cfg, LOWER, UPPER, random_genomes, evaluate)
    for _ in range(4):
        plain.step(), yaml_.step()
    assert plain.records == yaml_.records
    # a different argument changes the run (the arguments are used)
    other = Evolution(GA(LOWER, UPPER, random_genomes, population=12, seed=3, elitism=2),
                      evaluate, seed=3)
    for _ in range(4):
        other.step()
    assert other.records != plain.records
    nsga = NSGA2(LOWER, UPPER, random_genomes, population=12, n_obj=2)
    with pytest.raises(ValueError, match="objective"):
        Evolution(nsga, evaluate)                       # default fitness: one objective
    ev = Evolution(nsga, evaluate, fitness={"mode": "multiobjective",
                                            "objectives": ["error", "effort"]})
    ev.step()
    assert ev.algo.fit.shape == (12, 2)


def test_registry_matches_the_schema(algorithm_name):
    """Every registered algorithm is an ``algorithm.name`` of the schema, with its model."""
    cfg = _cfg(algorithm_name)
    assert isinstance(cfg.algorithm, ALGORITHMS[algorithm_name].Config)
    assert ALGORITHMS[algorithm_name].name == algorithm_name


def test_ga_elitism_keeps_best():
    ev = _run(_cfg("ga", ""), 1)
    best0 = ev.algo.genes[np.argmin(ev.algo.score)].copy()
    ev.step()
    assert any(np.array_equal(best0, g) for g in ev.algo.genes)


def test_diverged_episode_scores_worst():
    cfg = _cfg("ga")
    m = evaluate(np.zeros((3, N_GENES)), 0)
    m.diverged[1, 0] = True
    m.error_rms[2, 1] = np.nan                    # a NaN metric counts as diverged
    s = score_metrics(m, cfg.fitness, 3)
    assert np.all(np.isfinite(s.score))
    assert s.score[1] > 1e5 and s.score[2] > 1e5 and s.score[0] < 10
    assert list(s.diverged) == [0, 1, 1]
    i = FITNESS_TERMS.index("error")
    assert s.terms[1, i] == pytest.approx((m.error_rms[1, 1] + DIVERGED_TERM) / 2)


def test_weighted_sum_and_objectives():
    cfg = parse_experiment("fitness: {weights: {error: 2.0, effort: 0.5, desens: 0, pain: 0}}\n")
    m = evaluate(np.full((2, N_GENES), 1.5), 0)
    s = score_metrics(m, cfg.fitness, 2)
    e = s.terms[:, FITNESS_TERMS.index("error")]
    f = s.terms[:, FITNESS_TERMS.index("effort")]
    np.testing.assert_allclose(s.score, 2 * e + 0.5 * f, rtol=1e-15)
    cfg2 = _cfg("nsga2")
    s2 = score_metrics(m, cfg2.fitness, 2)
    assert s2.fit.shape == (2, 2)


def test_fitness_class_no_creator():
    from deap import creator
    a, b = fitness_class(2), fitness_class(2)
    assert a is b and a.weights == (-1.0, -1.0)
    assert not hasattr(creator, "FitnessMin2")


def test_unknown_operator_is_refused_at_config():
    from neuroevo.errors import UserError
    with pytest.raises(UserError, match="unknown operator 'cx_magic'"):
        parse_experiment("algorithm: {name: ga, crossover: {name: cx_magic}}\n", "t.yaml")


@pytest.mark.parametrize("cx", ["blend", "sbx"])
@pytest.mark.parametrize("mut", ["gaussian", "polynomial_bounded"])
def test_numpy_operators(cx, mut):
    """engine: numpy: bounds hold, the mutation rate is indpb, blend keeps the pair's sum."""
    from neuroevo.evolution.operators import NumpyVariation
    cfg = parse_experiment(f"algorithm: {{name: ga, engine: numpy, crossover: {{name: {cx}}}, "
                           f"mutation: {{name: {mut}, indpb: 0.2}}}}\n")
    nv = NumpyVariation(cfg.algorithm.crossover, cfg.algorithm.mutation, LOWER, UPPER)
    rng = np.random.default_rng(0)
    x = random_genomes(rng, 400)
    m = nv.mutate(x, rng)
    if mut == "polynomial_bounded":                # bounded by construction; gaussian is
        assert np.all((m >= LOWER) & (m <= UPPER))  # clipped afterwards, as in DEAP's use
    changed = np.mean(m != x)
    assert 0.17 < changed < 0.23
    a, b = nv.crossover(x[:200], x[200:], rng)
    if cx == "blend":
        np.testing.assert_allclose(a + b, x[:200] + x[200:], rtol=0, atol=1e-12)
        assert np.any(a < np.minimum(x[:200], x[200:]))      # blend extends past the parents
    else:
        assert np.all((a >= LOWER) & (a <= UPPER) & (b >= LOWER) & (b <= UPPER))
        assert 0.4 < np.mean(a != x[:200]) < 0.6               # each gene crossed with p 0.5
    v = nv.var_or(x[:10], 50, 0.5, 0.5, np.random.default_rng(1))
    assert v.shape == (50, N_GENES) and np.all((v >= LOWER) & (v <= UPPER))
    # same generator seed, same bits
    assert np.array_equal(nv.var_and(x, 0.7, 0.9, np.random.default_rng(5)),
                          nv.var_and(x, 0.7, 0.9, np.random.default_rng(5)))


def test_numpy_gaussian_mutation_is_deaps_formula_on_the_same_draws():
    """tools.mutGaussian vectorised: with the generator's draws taken in the same order (a
    uniform per gene for the mask, then a normal per gene), each mutated gene is
    ``x + z * sigma * span`` and every other gene is ``x``, to the bit; ``var_and``
    ``in_place`` gives what the copying call gives, in the caller's array."""
    from neuroevo.evolution.operators import NumpyVariation
    cfg = parse_experiment("algorithm: {name: ga, engine: numpy, crossover: {name: blend}, "
                           "mutation: {name: gaussian, sigma: 0.3, indpb: 0.2}}\n")
    nv = NumpyVariation(cfg.algorithm.crossover, cfg.algorithm.mutation, LOWER, UPPER)
    x = random_genomes(np.random.default_rng(0), 300)
    rng = np.random.default_rng(9)
    u = rng.random(x.shape)
    z = rng.standard_normal(x.shape)
    want = np.where(u < 0.2, x + z * (0.3 * (UPPER - LOWER)), x)
    got = nv.mutate(x, np.random.default_rng(9))
    assert got.tobytes() == want.tobytes()
    copy = nv.var_and(x, 0.7, 0.9, np.random.default_rng(5))
    y = x.copy()
    same = nv.var_and(y, 0.7, 0.9, np.random.default_rng(5), in_place=True)
    assert same is y and y.tobytes() == copy.tobytes()
    assert not np.array_equal(x, y)                 # the copying call left x alone
