"""Episode metrics -> fitness terms -> a weighted cost or a vector of objectives.

Every fitness in the workbench is a *cost*: lower is better.

Terms (``neuroevo.config.fitness.FITNESS_TERMS``, the one list of their names; each the mean over a generation's episodes):

======== ================= =================================================
term     metric            meaning
======== ================= =================================================
error    ``error_rms``     RMS angle error after the settling window [rad]
overshoot ``overshoot``    overshoot past the target [rad]
desens   ``desens``        desensitization integral, normalised [-]
effort   ``effort``        effort (spikes / motor-unit activity), normalised [-]
pain     ``pain``          nociceptor integral, normalised [-]
contact  ``contact``       obstacle contact (withdraw) [-]
======== ================= =================================================

A diverged episode (``diverged`` flag set, or any of its metrics not finite)
scores :data:`DIVERGED_TERM` in *every* term, so its weighted cost is
``DIVERGED_TERM * sum(weights)``: finite, and worse than any episode that ran
(real terms are O(1)).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from neuroevo.config.fitness import FITNESS_TERMS, FitnessConfig

__all__ = ["DIVERGED_TERM", "METRIC_OF_TERM", "Scores", "score_metrics", "n_objectives"]

#: Value of every term of a diverged episode (a finite "worst").
DIVERGED_TERM = 1.0e6

#: Which ``Metrics`` field feeds which term (the field of the same name, but for error).
METRIC_OF_TERM = {t: {"error": "error_rms"}.get(t, t) for t in FITNESS_TERMS}


def n_objectives(fitness: FitnessConfig) -> int:
    """Columns of ``Scores.fit``: the objective terms in multiobjective mode, else 1."""
    return len(fitness.objective_terms()) if fitness.mode == "multiobjective" else 1


class Scores(NamedTuple):
    """Fitness of one evaluated batch.

    terms:     (n_pop, n_terms) float64, the terms in FITNESS_TERMS order (mean over episodes)
    score:     (n_pop,) float64, weighted cost sum_t w_t terms_t (always computed)
    fit:       (n_pop, n_obj) float64, what the algorithm minimises: ``score[:, None]`` in
               weighted mode, the objective terms in multiobjective mode
    diverged:  (n_pop,) int64, number of diverged episodes per individual
    """
    terms: np.ndarray
    score: np.ndarray
    fit: np.ndarray
    diverged: np.ndarray


def _metric(metrics, name: str):
    if isinstance(metrics, dict):
        return metrics.get(name)
    return getattr(metrics, name, None)


def score_metrics(metrics, fitness: FitnessConfig, n_pop: int) -> Scores:
    """Turn kernel metrics (named arrays ``(n_pop, n_episodes)``) into :class:`Scores`."""
    div = _metric(metrics, "diverged")
    if div is None:
        raise ValueError("metrics lack the 'diverged' array")
    div = np.asarray(div).astype(bool)
    if div.ndim != 2 or div.shape[0] != n_pop:
        raise ValueError(f"metrics.diverged has shape {div.shape}, expected ({n_pop}, n_episodes)")
    per_ep = np.zeros((len(FITNESS_TERMS),) + div.shape)
    weights = fitness.weights
    bad = div.copy()
    for i, term in enumerate(FITNESS_TERMS):
        arr = _metric(metrics, METRIC_OF_TERM[term])
        if arr is None:
            if getattr(weights, term) > 0 or (fitness.mode == "multiobjective"
                                              and term in fitness.objective_terms()):
                raise ValueError(f"metrics lack {METRIC_OF_TERM[term]!r}, needed by term {term!r}")
            continue
        arr = np.asarray(arr, dtype=np.float64)
        if arr.shape != div.shape:
            raise ValueError(f"metrics.{METRIC_OF_TERM[term]} has shape {arr.shape}, "
                             f"expected {div.shape}")
        per_ep[i] = arr
        bad |= ~np.isfinite(arr)
    per_ep[:, bad] = DIVERGED_TERM
    terms = per_ep.mean(axis=2).T.copy()                      # (n_pop, n_terms)
    w = np.array([getattr(weights, t) for t in FITNESS_TERMS])
    score = np.zeros(n_pop)
    for i in range(len(FITNESS_TERMS)):   # fixed summation order, per individual (no BLAS)
        score = score + w[i] * terms[:, i]
    if fitness.mode == "multiobjective":
        idx = [FITNESS_TERMS.index(t) for t in fitness.objective_terms()]
        fit = terms[:, idx].copy()
    else:
        fit = score[:, None].copy()
    return Scores(terms=terms, score=score, fit=fit, diverged=bad.sum(axis=1).astype(np.int64))
