"""The evolutionary algorithms, as ask/tell state machines over numpy arrays.

Each algorithm holds its current population as arrays (``genes (n, n_genes)``
float64 inside the encoding's bounds, ``fit (n, n_obj)`` costs, ``score (n,)``
weighted cost, ``terms (n, n_terms)``, ``diverged (n,)``), proposes the genes of
the next batch to evaluate (:meth:`propose`) and takes their scores back
(:meth:`accept`).  The whole batch is evaluated by one kernel call in the loop
(``neuroevo.evolution.loop``).  Generation 0 evaluates the initial population.

- ``ga``: generational GA.  The ``elitism`` best (by score) are copied; the
  rest are chosen by the selection operator, then crossover (pairs, prob.
  ``cxpb``) and mutation (prob. ``mutpb``) as in ``deap.algorithms.varAnd``.
  Every individual is re-evaluated each generation (so a generation is
  compared on one set of episodes).
- ``mu_plus_lambda``: ``deap.algorithms.varOr`` makes ``lambda`` offspring of
  the ``mu = population`` parents; survivors are selected from parents +
  offspring by the selection operator (default ``best``: truncation).
  Parents keep their fitness.
- ``cmaes``: ``deap.cma.Strategy`` in the unit cube ``u = (x - lower) / (upper - lower)``
  with initial step ``sigma`` and centroid at a random genome.  Samples are
  drawn by this module, not by ``Strategy.generate`` (which uses numpy's global
  RNG): ``u = centroid + sigma * z @ BD.T`` with ``z`` standard normal from a
  ``Generator`` keyed ``SeedSequence([seed, CMA_STREAM, generation])``; samples
  are clipped into the cube (repair) and the strategy is updated with the
  clipped samples.  The strategy's whole state (arrays and scalars) is
  checkpointed.
- ``nsga2``: parents by ``tools.selTournamentDCD`` on crowding distance,
  offspring by varAnd, survivors ``tools.selNSGA2(parents + offspring, mu, nd="log")``
  (the O(M N log N) non-dominated sort of Fortin et al.).

``engine: numpy`` (ga, mu_plus_lambda, nsga2): selection stays DEAP's, the
variation (varAnd / varOr with the named operators) is
``operators.NumpyVariation`` on the gene array, drawing from a Generator keyed
``SeedSequence([seed, VARY_STREAM, generation])``.

Random streams: numpy Generators keyed by ``SeedSequence([seed, STREAM, ...])``
(stateless: nothing to save); DEAP's draws come from the loop's Python random
state (``operators.PyRandom``), which the caller makes global around
``propose``/``accept``.
"""
from __future__ import annotations

import numpy as np
from deap import cma, tools

from neuroevo.evolution.operators import (Individual, NumpyVariation, Variation, clone, fits_of,
                                fitness_handles, genes_of, make_individuals)

__all__ = ["make_algorithm", "ALGORITHMS", "INIT_STREAM", "CMA_STREAM"]

INIT_STREAM = 0x1A17_0001   #: SeedSequence tag of the initial population
CMA_STREAM = 0x0C3A_0002    #: SeedSequence tag of CMA-ES samples
VARY_STREAM = 0x7A21_0003   #: SeedSequence tag of ``engine: numpy`` variation


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), *map(int, key)]))


class _Base:
    """Common state: the current population arrays."""
    name = "base"

    def __init__(self, cfg, lower, upper, random_genomes, n_obj: int):
        self.cfg = cfg
        self.alg = cfg.algorithm
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        self.n_genes = self.lower.shape[0]
        self.random_genomes = random_genomes
        self.n_obj = n_obj
        self.n = cfg.population
        self.genes = np.zeros((0, self.n_genes))
        self.fit = np.zeros((0, n_obj))
        self.score = np.zeros(0)
        self.terms = np.zeros((0, 0))
        self.diverged = np.zeros(0, dtype=np.int64)
        #: optional ``(k, n_genes)`` genomes that replace the first k initial rows
        self.seed_genes = None

    def _initial(self) -> np.ndarray:
        g = self.random_genomes(_rng(self.cfg.seed, INIT_STREAM), self.n)
        g = np.array(g, dtype=np.float64)
        if g.shape != (self.n, self.n_genes):
            raise ValueError(f"random_genomes gave shape {g.shape}, expected "
                             f"({self.n}, {self.n_genes})")
        if self.seed_genes is not None:
            k = min(self.n, self.seed_genes.shape[0])
            g[:k] = self.seed_genes[:k]
        return np.clip(g, self.lower, self.upper)

    def _set_pop(self, genes, scores, idx=None):
        if idx is None:
            idx = np.arange(genes.shape[0])
        self.genes = np.ascontiguousarray(genes[idx])
        self.fit = np.ascontiguousarray(scores.fit[idx])
        self.score = np.ascontiguousarray(scores.score[idx])
        self.terms = np.ascontiguousarray(scores.terms[idx])
        self.diverged = np.ascontiguousarray(scores.diverged[idx])

    # ---- checkpoint ---------------------------------------------------------
    def get_state(self):
        """``(json_dict, arrays)`` of the algorithm's state."""
        arrays = {"pop_genes": self.genes, "pop_fit": self.fit, "pop_score": self.score,
                  "pop_terms": self.terms, "pop_diverged": self.diverged}
        return {}, arrays

    def set_state(self, js: dict, arrays: dict):
        self.genes = arrays["pop_genes"]
        self.fit = arrays["pop_fit"]
        self.score = arrays["pop_score"]
        self.terms = arrays["pop_terms"]
        self.diverged = arrays["pop_diverged"]


class GA(_Base):
    name = "ga"

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.var = Variation(self.alg.crossover, self.alg.mutation, self.lower, self.upper,
                             self.alg.selection)
        self.nvar = NumpyVariation(self.alg.crossover, self.alg.mutation, self.lower,
                                   self.upper) if self.alg.engine == "numpy" else None

    def propose(self, g: int) -> np.ndarray:
        if g == 0:
            return self._initial()
        e = self.alg.elitism
        elite = np.argsort(self.score, kind="stable")[:e]
        if self.nvar is not None:
            chosen = self.var.sel(fitness_handles(self.fit, self.n_obj), self.n - e)
            idx = np.array([c.fitness.idx for c in chosen], dtype=np.int64)
            new = self.nvar.var_and(self.genes[idx], self.alg.cxpb, self.alg.mutpb,
                                    _rng(self.cfg.seed, VARY_STREAM, g))
            return np.ascontiguousarray(np.vstack([self.genes[elite], new]))
        inds = make_individuals(self.genes, self.fit, self.n_obj)
        chosen = self.var.sel(inds, self.n - e)
        off = self.var.var_and(chosen, self.alg.cxpb, self.alg.mutpb)
        new = self.var.clip(genes_of(off)) if off else np.zeros((0, self.n_genes))
        return np.ascontiguousarray(np.vstack([self.genes[elite], new]))

    def accept(self, g, genes, scores):
        self._set_pop(genes, scores)


class MuPlusLambda(_Base):
    name = "mu_plus_lambda"

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.var = Variation(self.alg.crossover, self.alg.mutation, self.lower, self.upper,
                             self.alg.selection)
        self.lam = self.alg.lambda_ or self.n
        self.nvar = NumpyVariation(self.alg.crossover, self.alg.mutation, self.lower,
                                   self.upper) if self.alg.engine == "numpy" else None

    def propose(self, g):
        if g == 0:
            return self._initial()
        if self.nvar is not None:
            return self.nvar.var_or(self.genes, self.lam, self.alg.cxpb, self.alg.mutpb,
                                    _rng(self.cfg.seed, VARY_STREAM, g))
        inds = make_individuals(self.genes, self.fit, self.n_obj)
        off = self.var.var_or(inds, self.lam, self.alg.cxpb, self.alg.mutpb)
        return self.var.clip(genes_of(off))

    def accept(self, g, genes, scores):
        if g == 0:
            self._set_pop(genes, scores)
            return
        all_genes = np.vstack([self.genes, genes])
        fit = np.vstack([self.fit, scores.fit])
        inds = fitness_handles(fit, self.n_obj)      # selection reads fitness only
        chosen = self.var.sel(inds, self.n)
        idx = np.array([ind.fitness.idx for ind in chosen], dtype=np.int64)
        merged = _concat_scores(self, scores)
        self._set_pop(all_genes, merged, idx)


class _Merged:
    __slots__ = ("fit", "score", "terms", "diverged")


def _concat_scores(pop: _Base, scores):
    m = _Merged()
    m.fit = np.vstack([pop.fit, scores.fit])
    m.score = np.concatenate([pop.score, scores.score])
    m.terms = np.vstack([pop.terms, scores.terms])
    m.diverged = np.concatenate([pop.diverged, scores.diverged])
    return m


class CMAES(_Base):
    name = "cmaes"

    def __init__(self, *a, **k):
        seed_genes = k.pop("seed_genes", None)
        super().__init__(*a, **k)
        self.seed_genes = seed_genes
        self.span = self.upper - self.lower
        centroid = (self._initial()[0] - self.lower) / self.span
        mu = self.alg.mu if self.alg.mu is not None else self.n // 2
        self.strategy = cma.Strategy(centroid=centroid.tolist(), sigma=self.alg.sigma,
                                     lambda_=self.n, mu=mu)

    def propose(self, g):
        s = self.strategy
        z = _rng(self.cfg.seed, CMA_STREAM, g).standard_normal((self.n, self.n_genes))
        u = s.centroid + s.sigma * np.dot(z, s.BD.T)
        u = np.clip(u, 0.0, 1.0)
        return np.clip(self.lower + u * self.span, self.lower, self.upper)

    def accept(self, g, genes, scores):
        u = (genes - self.lower) / self.span
        inds = make_individuals(u, scores.fit, self.n_obj)
        self.strategy.update(inds)
        self._set_pop(genes, scores)

    def get_state(self):
        js, arrays = super().get_state()
        scal = {}
        for k, v in self.strategy.__dict__.items():
            if isinstance(v, np.ndarray):
                arrays[f"cma.{k}"] = v
            elif k == "params":
                scal[k] = {kk: (vv.tolist() if isinstance(vv, np.ndarray) else vv)
                           for kk, vv in v.items()}
            elif isinstance(v, (bool, int, float, np.integer, np.floating)):
                scal[k] = {"int": int(v)} if isinstance(v, (bool, int, np.integer)) \
                    else {"float": float(v)}
            else:
                raise TypeError(f"cma.Strategy attribute {k!r} of type {type(v)} not saved")
        js["cma"] = scal
        return js, arrays

    def set_state(self, js, arrays):
        super().set_state(js, arrays)
        st = cma.Strategy.__new__(cma.Strategy)
        d = {}
        for k, v in js["cma"].items():
            if k == "params":
                d[k] = dict(v)
            elif "int" in v:
                d[k] = int(v["int"])
            else:
                d[k] = float(v["float"])
        for k, v in arrays.items():
            if k.startswith("cma."):
                d[k[4:]] = np.array(v)
        st.__dict__.update(d)
        self.strategy = st


class NSGA2(_Base):
    name = "nsga2"

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.var = Variation(self.alg.crossover, self.alg.mutation, self.lower, self.upper)
        self.nvar = NumpyVariation(self.alg.crossover, self.alg.mutation, self.lower,
                                   self.upper) if self.alg.engine == "numpy" else None

    def _inds(self, genes, fit):
        inds = make_individuals(genes, fit, self.n_obj)
        for i, ind in enumerate(inds):
            ind.fitness.idx = i
        return inds

    def propose(self, g):
        if g == 0:
            return self._initial()
        if self.nvar is not None:
            inds = fitness_handles(self.fit, self.n_obj)
        else:
            inds = self._inds(self.genes, self.fit)
        for front in tools.sortLogNondominated(inds, len(inds)):
            tools.emo.assignCrowdingDist(front)
        chosen = tools.selTournamentDCD(inds, len(inds))
        if self.nvar is not None:
            idx = np.array([c.fitness.idx for c in chosen], dtype=np.int64)
            return self.nvar.var_and(self.genes[idx], self.alg.cxpb, self.alg.mutpb,
                                     _rng(self.cfg.seed, VARY_STREAM, g))
        parents = [clone(x) for x in chosen]
        off = self.var.var_and(parents, self.alg.cxpb, self.alg.mutpb)
        return self.var.clip(genes_of(off))

    def accept(self, g, genes, scores):
        if g == 0:
            inds = fitness_handles(scores.fit, self.n_obj)
            chosen = tools.selNSGA2(inds, self.n, nd="log")
            idx = np.array([ind.fitness.idx for ind in chosen], dtype=np.int64)
            self._set_pop(genes, scores, idx)
            return
        all_genes = np.vstack([self.genes, genes])
        merged = _concat_scores(self, scores)
        inds = fitness_handles(merged.fit, self.n_obj)
        chosen = tools.selNSGA2(inds, self.n, nd="log")
        idx = np.array([ind.fitness.idx for ind in chosen], dtype=np.int64)
        self._set_pop(all_genes, merged, idx)


ALGORITHMS = {"ga": GA, "mu_plus_lambda": MuPlusLambda, "cmaes": CMAES, "nsga2": NSGA2}


def make_algorithm(cfg, lower, upper, random_genomes, seed_genes=None):
    """The algorithm object of ``cfg.algorithm`` for genes bounded by ``lower``/``upper``.

    ``seed_genes`` ``(k, n_genes)``: genomes that replace the first k rows of the
    initial population (CMA-ES: the first is the initial centroid).
    """
    n_obj = len(cfg.fitness.objective_terms()) if cfg.fitness.mode == "multiobjective" else 1
    cls = ALGORITHMS[cfg.algorithm.name]
    if cls is CMAES:
        return cls(cfg, lower, upper, random_genomes, n_obj, seed_genes=seed_genes)
    algo = cls(cfg, lower, upper, random_genomes, n_obj)
    algo.seed_genes = seed_genes
    return algo


# keep linters quiet about re-exported names used by subclasses
_ = (Individual, fits_of)
