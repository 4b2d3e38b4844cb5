"""The generation loop: propose -> one batched evaluation -> score -> accept -> statistics.

:class:`Evolution` runs one generation per :meth:`Evolution.step`.  Its whole
state (algorithm arrays, hall of fame, logbook, Python random state, counters)
comes out of :meth:`Evolution.get_state` as ``(json_dict, arrays)`` and goes
back in with :meth:`Evolution.set_state`; nothing else is needed to continue
bit for bit (numpy streams are keyed by generation, see ``neuroevo.evolution.algorithms``).

Per generation a record goes into a DEAP ``tools.Logbook`` (built with
``tools.MultiStatistics``): ``gen``, ``nevals``, ``evaluations`` (cumulative),
``fitness`` {min, mean, max, std} of the population's weighted cost, one
chapter per fitness term {min, mean, max}, ``diverged`` (individuals of the
batch with a diverged episode), ``diversity`` (mean over genes of the
population's standard deviation divided by the gene range), ``best_fitness``
(hall-of-fame best) and ``best_sha256`` (sha256 of its float64 little-endian
gene bytes).  Wall-clock times are kept apart (:attr:`Evolution.timings`), so
records of a resumed run compare equal to those of a straight one.

The hall of fame holds the ``hall_of_fame`` best distinct genomes ever
evaluated, by weighted cost (ties: the earlier one stays first).

Construction: ``Evolution(GA(lower, upper, random_genomes, population=40), evaluate,
fitness=FitnessConfig(), seed=0)`` from plain arguments, or
:meth:`Evolution.from_config` from an ``ExperimentConfig`` (what a run does).
"""
from __future__ import annotations

import hashlib
import time
from typing import Any, Callable, NamedTuple, Optional

import numpy as np
from deap import tools

from neuroevo.config.experiment import ExperimentConfig
from neuroevo.config.fitness import FITNESS_TERMS, FitnessConfig
from neuroevo.evolution.algorithms import make_algorithm
from neuroevo.evolution.fitness import Scores, n_objectives, score_metrics
from neuroevo.evolution.operators import PyRandom, seeded_py_state

__all__ = ["Evolution", "GenerationResult", "genome_sha256"]


def genome_sha256(genes: np.ndarray) -> str:
    """sha256 hex of a genome's float64 little-endian bytes."""
    return hashlib.sha256(np.ascontiguousarray(genes, dtype="<f8").tobytes()).hexdigest()


class GenerationResult(NamedTuple):
    """What one generation produced (for logging and the progress bar).

    genes: (n_batch, n_genes) evaluated genes; scores: their :class:`Scores`;
    metrics: the evaluator's metrics of the batch; best: index in the batch of
    the lowest weighted cost; record: the logbook record; timing: seconds.
    """
    generation: int
    genes: np.ndarray
    scores: Scores
    metrics: object
    best: int
    record: dict
    timing: dict


def _f(x) -> float:
    return float(x)


class Evolution:
    """One evolutionary run of an algorithm (``neuroevo.evolution.algorithms``).

    Args:
        algorithm: an algorithm object (e.g. ``GA(lower, upper, random_genomes,
            population=40, seed=0)``); its ``lower``/``upper`` ``(n_genes,)`` are the
            gene bounds.
        evaluate: ``evaluate(genes, generation) -> metrics`` (named arrays
            ``(n_batch, n_episodes)``: the ``neuroevo.sim.evaluate`` contract).
        fitness: how metrics become costs: a ``FitnessConfig`` or its dict (None: the
            defaults); its objective count must be the algorithm's ``n_obj``.
        seed: seed of the loop's Python random state (DEAP's operators draw from it).
        hall_of_fame: best distinct genomes kept (>= 1).
    """

    def __init__(self, algorithm, evaluate: Callable, *, fitness: Any = None, seed: int = 0,
                 hall_of_fame: int = 5):
        if fitness is None:
            fitness = FitnessConfig()
        elif isinstance(fitness, dict):
            fitness = FitnessConfig.model_validate(fitness)
        if n_objectives(fitness) != algorithm.n_obj:
            raise ValueError(f"fitness gives {n_objectives(fitness)} objective(s), the "
                             f"algorithm minimises {algorithm.n_obj}")
        if int(hall_of_fame) < 1:
            raise ValueError(f"hall_of_fame: must be >= 1, got {hall_of_fame}")
        self.fitness = fitness
        self.algo = algorithm
        self.lower = algorithm.lower
        self.upper = algorithm.upper
        self.evaluate = evaluate
        self.py = PyRandom(seeded_py_state(seed))
        self.generation = -1          # last completed generation
        self.evaluations = 0
        self.records: list[dict] = []
        self.timings: list[dict] = []
        self.hof_size = int(hall_of_fame)
        n_genes = self.lower.shape[0]
        self.hof_genes = np.zeros((0, n_genes))
        self.hof_score = np.zeros(0)
        self.hof_terms = np.zeros((0, len(FITNESS_TERMS)))
        self.stats = self._make_stats()

    @classmethod
    def from_config(cls, cfg: ExperimentConfig, lower, upper, random_genomes: Callable,
                    evaluate: Callable, initial_genes: Optional[np.ndarray] = None
                    ) -> "Evolution":
        """The run an experiment describes, over genes bounded by ``lower``/``upper``
        ``(n_genes,)``; ``random_genomes(rng, n) -> (n, n_genes)``; ``initial_genes``
        ``(k, n_genes)``: genomes replacing the first k initial rows."""
        algo = make_algorithm(cfg, lower, upper, random_genomes, seed_genes=initial_genes)
        return cls(algo, evaluate, fitness=cfg.fitness, seed=cfg.seed,
                   hall_of_fame=cfg.algorithm.hall_of_fame)

    # ---- statistics -----------------------------------------------------------
    @staticmethod
    def _make_stats() -> tools.MultiStatistics:
        chapters = {"fitness": tools.Statistics(key=lambda row: row[0])}
        for i, t in enumerate(FITNESS_TERMS):
            chapters[t] = tools.Statistics(key=lambda row, i=i: row[i + 1])
        ms = tools.MultiStatistics(**chapters)
        ms.register("min", np.min)
        ms.register("mean", np.mean)
        ms.register("max", np.max)
        return ms

    def _record(self, g: int, nevals: int, scores: Scores) -> dict:
        a = self.algo
        rows = np.column_stack([a.score, a.terms])
        comp = self.stats.compile(list(rows))
        rec = {"gen": g, "nevals": int(nevals), "evaluations": int(self.evaluations)}
        for chap, vals in comp.items():
            rec[chap] = {k: _f(v) for k, v in vals.items()}
        rec["fitness"]["std"] = _f(np.std(a.score))
        rec["diverged"] = int(np.count_nonzero(scores.diverged))
        span = self.upper - self.lower
        rec["diversity"] = _f(np.mean(np.std(a.genes, axis=0) / span)) if a.genes.size else 0.0
        rec["best_fitness"] = _f(self.hof_score[0])
        rec["best_sha256"] = genome_sha256(self.hof_genes[0])
        return rec

    @property
    def logbook(self) -> tools.Logbook:
        """The records as a DEAP Logbook (chapters per fitness term)."""
        lb = tools.Logbook()
        lb.header = ["gen", "nevals", "fitness", "best_fitness"]
        for r in self.records:
            lb.record(**r)
        return lb

    def _update_hof(self, genes: np.ndarray, scores: Scores):
        g = np.vstack([self.hof_genes, genes])
        s = np.concatenate([self.hof_score, scores.score])
        t = np.vstack([self.hof_terms, scores.terms])
        order = np.argsort(s, kind="stable")
        keep, seen = [], set()
        for i in order:
            key = g[i].tobytes()
            if key in seen:
                continue
            seen.add(key)
            keep.append(i)
            if len(keep) == self.hof_size:
                break
        keep = np.array(keep, dtype=np.int64)
        self.hof_genes, self.hof_score, self.hof_terms = g[keep], s[keep], t[keep]

    # ---- the generation -----------------------------------------------------------
    def step(self) -> GenerationResult:
        """Run generation ``self.generation + 1`` and return what it produced."""
        g = self.generation + 1
        t0 = time.perf_counter()
        with self.py:
            genes = self.algo.propose(g)
        t1 = time.perf_counter()
        metrics = self.evaluate(genes, g)
        t2 = time.perf_counter()
        scores = score_metrics(metrics, self.fitness, genes.shape[0])
        with self.py:
            self.algo.accept(g, genes, scores)
        self._update_hof(genes, scores)
        self.evaluations += genes.shape[0]
        rec = self._record(g, genes.shape[0], scores)
        self.records.append(rec)
        self.generation = g
        t3 = time.perf_counter()
        timing = {"gen": g, "vary_s": t1 - t0, "eval_s": t2 - t1, "select_s": t3 - t2}
        self.timings.append(timing)
        best = int(np.argmin(scores.score))
        return GenerationResult(g, genes, scores, metrics, best, rec, timing)

    # ---- checkpoint state -------------------------------------------------------------
    def get_state(self):
        """``(json_dict, arrays)``: everything needed to continue exactly."""
        js, arrays = self.algo.get_state()
        arrays = dict(arrays)
        arrays.update(hof_genes=self.hof_genes, hof_score=self.hof_score,
                      hof_terms=self.hof_terms)
        state = {
            "generation": self.generation,
            "evaluations": self.evaluations,
            "algorithm": self.algo.name,
            "algorithm_state": js,
            "python_random": self.py.to_json(),
            "logbook": self.records,
            "timings": self.timings,
        }
        return state, arrays

    def set_state(self, state: dict, arrays: dict):
        if state["algorithm"] != self.algo.name:
            raise ValueError(f"checkpoint is of algorithm {state['algorithm']!r}, "
                             f"config says {self.algo.name!r}")
        self.algo.set_state(state["algorithm_state"], arrays)
        self.hof_genes = np.array(arrays["hof_genes"])
        self.hof_score = np.array(arrays["hof_score"])
        self.hof_terms = np.array(arrays["hof_terms"])
        self.py = PyRandom(state["python_random"])
        self.generation = int(state["generation"])
        self.evaluations = int(state["evaluations"])
        self.records = list(state["logbook"])
        self.timings = list(state.get("timings", []))

    @property
    def best_genes(self) -> np.ndarray:
        """``(n_genes,)`` the hall of fame's best genome."""
        return self.hof_genes[0]

    @property
    def best_fitness(self) -> float:
        return float(self.hof_score[0])
