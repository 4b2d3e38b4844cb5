"""DEAP variation and selection operators, by name, on bounded float64 genomes.

Individuals are :class:`Individual` (a ``list`` of floats with a DEAP
``fitness``); fitness classes are made by :func:`fitness_class` without DEAP's
module-global ``creator`` (one class per number of objectives, cached; every
weight is -1: all objectives are costs).

DEAP operators draw from the ``random`` module.  The loop owns one Python
random state (seeded from the experiment seed and saved in every checkpoint).
While a ``with PyRandom(...)`` block is open, DEAP's operator modules
(``deap.tools.selection``, ``crossover``, ``mutation``, ``emo``: their
module-level name ``random``) and this module draw through
:data:`THREAD_RANDOM` instead of the global module: in the thread that opened
the block it is that loop's own ``random.Random``, in any other thread the
global module (so other users of DEAP see no change).  Importing this module
replaces nothing: the first open block points DEAP's modules at
:data:`THREAD_RANDOM`, the last one to close gives them back ``random``.  It used to be the global module's state swapped
in and out, which another thread drawing from ``random`` meanwhile (a Dask
worker's event loop does) silently shifted: runs inside Dask workers lost
their determinism at random generations.  The draws are the same numbers in
the same order as before (the regression table is unchanged).

Operator parameters (``neuroevo.config``):

- ``gaussian``: ``tools.mutGaussian(mu=0, sigma=sigma * (upper - lower), indpb)``,
  then clipped to the bounds;
- ``polynomial_bounded``: ``tools.mutPolynomialBounded(eta, lower, upper, indpb)``;
- ``blend``: ``tools.cxBlend(alpha)``, then clipped;
- ``sbx``: ``tools.cxSimulatedBinaryBounded(eta, lower, upper)``;
- ``tournament``: ``tools.selTournament(tournsize=size)``; ``best``: ``tools.selBest``.

``engine: numpy`` (:class:`NumpyVariation`) applies the same variation formulas
to the whole population at once, drawing from a numpy Generator: about 20x
less time outside the kernel for large populations of long genomes (1000 x 1184
genes: ~0.3 s per generation with DEAP's per-gene Python loops). Selection,
NSGA-II sorting and CMA-ES stay DEAP's in both engines.
"""
from __future__ import annotations

import random
import threading
from functools import lru_cache

import deap.tools.crossover
import deap.tools.emo
import deap.tools.mutation
import deap.tools.selection
import numpy as np
from deap import base, tools

__all__ = ["Individual", "fitness_class", "make_individuals", "genes_of", "fits_of",
           "PyRandom", "Variation", "NumpyVariation", "fitness_handles", "clone",
           "py_random_state", "seeded_py_state", "THREAD_RANDOM"]


class _ThreadRandom(threading.local):
    """Stands in for the ``random`` module: the active :class:`PyRandom`'s generator
    in this thread, else the global ``random`` module.

    A ``threading.local``: in each thread its attributes are the bound methods of that
    thread's current source (:data:`BOUND`: every method DEAP's operators and this
    module call), so a draw is a C-level attribute lookup and a direct call.  (A
    ``__getattr__`` per draw made ``engine: deap`` 4.4x slower at population 1000:
    1.2 s against 0.27 s a generation.)  Any other name goes to the current source.
    """

    #: the methods looked up directly (the rest through ``__getattr__``)
    BOUND = ("random", "gauss", "randint", "randrange", "choice", "sample", "shuffle",
             "uniform")

    def __init__(self):
        self.rng = None             # this thread's active generator (None: the global module)
        self._bind(random)

    def _bind(self, source) -> None:
        for name in self.BOUND:
            setattr(self, name, getattr(source, name))

    def use(self, rng) -> None:
        """Draw from ``rng`` (a ``random.Random``; None: the global module) in this thread."""
        self.rng = rng
        self._bind(random if rng is None else rng)

    def __getattr__(self, name):   # only names not bound above
        return getattr(random if self.rng is None else self.rng, name)


#: What DEAP's operator modules and this module draw from (see the module docstring).
THREAD_RANDOM = _ThreadRandom()

#: The DEAP modules whose module-level ``random`` is :data:`THREAD_RANDOM` while any
#: ``with PyRandom(...)`` block is open (in any thread), and the ``random`` module otherwise.
DEAP_MODULES = (deap.tools.selection, deap.tools.crossover, deap.tools.mutation, deap.tools.emo)

_INSTALL_LOCK = threading.Lock()
_installed = 0          # open ``with PyRandom`` blocks, over all threads


def _install_thread_random() -> None:
    """Point DEAP's operator modules at :data:`THREAD_RANDOM` (the first open block does it)."""
    global _installed
    with _INSTALL_LOCK:
        if _installed == 0:
            for mod in DEAP_MODULES:
                mod.random = THREAD_RANDOM
        _installed += 1


def _uninstall_thread_random() -> None:
    """Give DEAP's operator modules back the ``random`` module (the last open block does it)."""
    global _installed
    with _INSTALL_LOCK:
        _installed -= 1
        if _installed == 0:
            for mod in DEAP_MODULES:
                mod.random = random


class Individual(list):
    """A genome as a list of floats, with a DEAP ``fitness`` attribute."""
    __slots__ = ("fitness",)


@lru_cache(maxsize=None)
def fitness_class(n_obj: int) -> type:
    """A ``deap.base.Fitness`` subclass minimising ``n_obj`` objectives (no ``creator``)."""
    return type(f"FitnessMin{n_obj}", (base.Fitness,), {"weights": (-1.0,) * n_obj})


def make_individuals(genes: np.ndarray, fit: np.ndarray | None, n_obj: int) -> list:
    """Individuals from genes ``(n, n_genes)`` and optional costs ``(n, n_obj)``."""
    cls = fitness_class(n_obj)
    out = []
    rows = genes.tolist()
    fits = fit.tolist() if fit is not None else None
    for i, row in enumerate(rows):
        ind = Individual(row)
        ind.fitness = cls()
        if fits is not None:
            ind.fitness.values = tuple(fits[i])
        out.append(ind)
    return out


def clone(ind: Individual) -> Individual:
    """A fast copy (genes and fitness values); ``deepcopy`` is far slower for long genomes."""
    new = Individual(ind)
    new.fitness = type(ind.fitness)()
    if ind.fitness.valid:
        new.fitness.values = ind.fitness.values
    return new


def genes_of(inds) -> np.ndarray:
    """``(n, n_genes)`` float64 array of the individuals' genes."""
    return np.array(inds, dtype=np.float64)


def fits_of(inds) -> np.ndarray:
    """``(n, n_obj)`` float64 array of the individuals' fitness values (costs)."""
    return np.array([ind.fitness.values for ind in inds], dtype=np.float64)


def seeded_py_state(seed: int) -> list:
    """The initial Python random state for an experiment seed (JSON-ready)."""
    ss = np.random.SeedSequence([int(seed), 0x5EED_DEA9])
    r = random.Random(int.from_bytes(ss.generate_state(4, np.uint64).tobytes(), "little"))
    return state_to_json(r.getstate())


def state_to_json(state) -> list:
    """``random.getstate()`` -> JSON data (lists of ints)."""
    version, internal, gauss = state
    return [version, list(internal), gauss]


def state_from_json(data) -> tuple:
    """JSON data -> a ``random.setstate`` argument."""
    version, internal, gauss = data
    return (int(version), tuple(int(x) for x in internal), gauss)


def py_random_state(state_json) -> "PyRandom":
    return PyRandom(state_json)


class PyRandom:
    """Holds the loop's Python random state; ``with pr:`` makes it what DEAP's operators
    draw from in this thread (:data:`THREAD_RANDOM`), never touching the global module."""

    def __init__(self, state_json):
        self.state = state_from_json(state_json)
        self._rng = None
        self._outer = None

    def __enter__(self):
        self._rng = random.Random()
        self._rng.setstate(self.state)
        self._outer = THREAD_RANDOM.rng
        THREAD_RANDOM.use(self._rng)
        _install_thread_random()
        return self

    def __exit__(self, *exc):
        _uninstall_thread_random()
        self.state = self._rng.getstate()
        THREAD_RANDOM.use(self._outer)
        self._rng = self._outer = None
        return False

    def to_json(self) -> list:
        return state_to_json(self.state)


class Variation:
    """Named DEAP operators bound to the gene bounds ``lower``/``upper`` ``(n_genes,)``."""

    def __init__(self, crossover, mutation, lower: np.ndarray, upper: np.ndarray,
                 selection=None):
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        if self.lower.shape != self.upper.shape or not np.all(self.upper > self.lower):
            raise ValueError("encoding bounds: every upper must exceed its lower")
        lo, up = self.lower.tolist(), self.upper.tolist()
        self.cx = self._crossover(crossover, lo, up)
        self.mut = self._mutation(mutation, lo, up)
        self.sel = self._selection(selection) if selection is not None else None

    def _crossover(self, c, lo, up):
        if c is None:
            return None
        if c.name == "blend":
            alpha = c.alpha
            return lambda a, b: tools.cxBlend(a, b, alpha)
        if c.name == "sbx":
            eta = c.eta
            return lambda a, b: tools.cxSimulatedBinaryBounded(a, b, eta, lo, up)
        raise ValueError(f"unknown crossover {c.name!r}")

    def _mutation(self, m, lo, up):
        if m is None:
            return None
        if m.name == "gaussian":
            sig = (m.sigma * (self.upper - self.lower)).tolist()
            mu0 = [0.0] * len(sig)
            indpb = m.indpb
            return lambda a: tools.mutGaussian(a, mu0, sig, indpb)
        if m.name == "polynomial_bounded":
            eta, indpb = m.eta, m.indpb
            return lambda a: tools.mutPolynomialBounded(a, eta, lo, up, indpb)
        raise ValueError(f"unknown mutation {m.name!r}")

    def _selection(self, s):
        if s.name == "tournament":
            size = s.size
            return lambda inds, k: tools.selTournament(inds, k, tournsize=size)
        if s.name == "best":
            return lambda inds, k: tools.selBest(inds, k)
        raise ValueError(f"unknown selection {s.name!r}")

    def clip(self, genes: np.ndarray) -> np.ndarray:
        """Genes ``(n, n_genes)`` clipped into the bounds (NaN never arises from these operators)."""
        return np.clip(genes, self.lower, self.upper)

    def var_and(self, offspring: list, cxpb: float, mutpb: float) -> list:
        """deap.algorithms.varAnd with a fast clone; call inside ``with PyRandom``."""
        off = [clone(ind) for ind in offspring]
        for i in range(1, len(off), 2):
            if THREAD_RANDOM.random() < cxpb:
                off[i - 1], off[i] = self.cx(off[i - 1], off[i])
                del off[i - 1].fitness.values, off[i].fitness.values
        for i in range(len(off)):
            if THREAD_RANDOM.random() < mutpb:
                off[i], = self.mut(off[i])
                del off[i].fitness.values
        return off

    def var_or(self, population: list, lambda_: int, cxpb: float, mutpb: float) -> list:
        """deap.algorithms.varOr with a fast clone; call inside ``with PyRandom``."""
        off = []
        for _ in range(lambda_):
            op = THREAD_RANDOM.random()
            if op < cxpb:
                a, b = [clone(x) for x in THREAD_RANDOM.sample(population, 2)]
                a, b = self.cx(a, b)
                del a.fitness.values
                off.append(a)
            elif op < cxpb + mutpb:
                a = clone(THREAD_RANDOM.choice(population))
                a, = self.mut(a)
                del a.fitness.values
                off.append(a)
            else:
                off.append(clone(THREAD_RANDOM.choice(population)))
        return off


def fitness_handles(fit: np.ndarray, n_obj: int) -> list:
    """Gene-less individuals carrying only fitness ``(n, n_obj)`` and ``fitness.idx`` (row),
    for DEAP selection when the genes stay in a numpy array."""
    cls = fitness_class(n_obj)
    out = []
    for i, row in enumerate(fit.tolist()):
        ind = Individual()
        ind.fitness = cls()
        ind.fitness.values = tuple(row)
        ind.fitness.idx = i
        out.append(ind)
    return out


class NumpyVariation:
    """The same operators as :class:`Variation`, vectorised over the population (``engine: numpy``).

    Each operator is DEAP's formula applied to whole arrays, with its random
    numbers drawn from a ``numpy.random.Generator`` (the loop keys it
    ``SeedSequence([seed, VARY_STREAM, generation])``) instead of Python's
    ``random``: the same distributions, not the same draws as ``engine: deap``.
    Arrays are ``(n, n_genes)`` float64; results are clipped to the bounds.
    """

    def __init__(self, crossover, mutation, lower: np.ndarray, upper: np.ndarray):
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        if self.lower.shape != self.upper.shape or not np.all(self.upper > self.lower):
            raise ValueError("encoding bounds: every upper must exceed its lower")
        self.span = self.upper - self.lower
        self.cx_cfg, self.mut_cfg = crossover, mutation

    def clip(self, genes: np.ndarray) -> np.ndarray:
        return np.clip(genes, self.lower, self.upper)

    # ---- mutation -------------------------------------------------------------
    def mutate(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Every row mutated: each gene with probability ``indpb``."""
        m = self.mut_cfg
        mask = rng.random(x.shape) < m.indpb
        if m.name == "gaussian":                       # tools.mutGaussian
            y = rng.standard_normal(x.shape)
            y *= m.sigma * self.span                   # the noise, in place
            y += x                                     # x + noise (IEEE addition commutes)
            return np.where(mask, y, x)
        if m.name == "polynomial_bounded":             # tools.mutPolynomialBounded
            rand = rng.random(x.shape)
            xl, xu, span = self.lower, self.upper, self.span
            d1 = (x - xl) / span
            d2 = (xu - x) / span
            pw = 1.0 / (m.eta + 1.0)
            lo = rand < 0.5
            val_lo = 2.0 * rand + (1.0 - 2.0 * rand) * (1.0 - d1) ** (m.eta + 1.0)
            val_hi = 2.0 * (1.0 - rand) + 2.0 * (rand - 0.5) * (1.0 - d2) ** (m.eta + 1.0)
            dq = np.where(lo, np.maximum(val_lo, 0.0) ** pw - 1.0,
                          1.0 - np.maximum(val_hi, 0.0) ** pw)
            new = np.clip(x + dq * span, xl, xu)
            return np.where(mask, new, x)
        raise ValueError(f"unknown mutation {m.name!r}")

    # ---- crossover ------------------------------------------------------------
    def crossover(self, a: np.ndarray, b: np.ndarray, rng: np.random.Generator):
        """Rows of ``a`` paired with rows of ``b``: two children arrays."""
        c = self.cx_cfg
        if c.name == "blend":                          # tools.cxBlend
            gamma = (1.0 + 2.0 * c.alpha) * rng.random(a.shape) - c.alpha
            return (1.0 - gamma) * a + gamma * b, gamma * a + (1.0 - gamma) * b
        if c.name == "sbx":                            # tools.cxSimulatedBinaryBounded
            do = rng.random(a.shape) <= 0.5
            rand = rng.random(a.shape)
            swap = rng.random(a.shape) <= 0.5
            m = do & (np.abs(a - b) > 1e-14)
            x1, x2 = np.minimum(a, b), np.maximum(a, b)
            d = np.where(m, x2 - x1, 1.0)
            xl, xu, eta = self.lower, self.upper, c.eta
            pw = 1.0 / (eta + 1.0)

            def beta_q(beta):
                alpha = 2.0 - beta ** -(eta + 1.0)
                inner = np.where(rand <= 1.0 / alpha, rand * alpha, 1.0 / (2.0 - rand * alpha))
                return inner ** pw

            c1 = 0.5 * (x1 + x2 - beta_q(1.0 + 2.0 * (x1 - xl) / d) * d)
            c2 = 0.5 * (x1 + x2 + beta_q(1.0 + 2.0 * (xu - x2) / d) * d)
            c1, c2 = np.clip(c1, xl, xu), np.clip(c2, xl, xu)
            na = np.where(m, np.where(swap, c2, c1), a)
            nb = np.where(m, np.where(swap, c1, c2), b)
            return na, nb
        raise ValueError(f"unknown crossover {c.name!r}")

    # ---- DEAP's varAnd / varOr on arrays ------------------------------------------
    def var_and(self, x: np.ndarray, cxpb: float, mutpb: float,
                rng: np.random.Generator, *, in_place: bool = False) -> np.ndarray:
        """Pairs (0,1), (2,3), ... crossed with prob. cxpb, then each row mutated with prob. mutpb.
        ``in_place``: vary the float64 array ``x`` itself (a caller's fresh copy) and return
        it, instead of a copy."""
        if not in_place:
            x = np.array(x, dtype=np.float64)
        n = x.shape[0]
        npair = n // 2
        do_cx = rng.random(npair) < cxpb
        i1 = np.arange(0, 2 * npair, 2)[do_cx]
        if i1.size:
            x[i1], x[i1 + 1] = self.crossover(x[i1], x[i1 + 1], rng)
        do_mut = rng.random(n) < mutpb
        if do_mut.any():
            x[do_mut] = self.mutate(x[do_mut], rng)
        return np.clip(x, self.lower, self.upper, out=x)

    def var_or(self, parents: np.ndarray, lambda_: int, cxpb: float, mutpb: float,
               rng: np.random.Generator) -> np.ndarray:
        """``lambda_`` children, each by crossover (first child of two distinct parents),
        mutation, or copy of a random parent."""
        n = parents.shape[0]
        op = rng.random(lambda_)
        p1 = rng.integers(0, n, lambda_)
        p2 = (p1 + 1 + rng.integers(0, max(n - 1, 1), lambda_)) % n
        out = parents[p1].copy()
        cx = op < cxpb
        mu = (op >= cxpb) & (op < cxpb + mutpb)
        if cx.any():
            out[cx] = self.crossover(parents[p1[cx]], parents[p2[cx]], rng)[0]
        if mu.any():
            out[mu] = self.mutate(parents[p1[mu]], rng)
        return self.clip(out)
