"""``inspect``: the summary of a run folder's newest valid checkpoint (``neuroevo inspect --json``).

:func:`inspect_run` reports the run's champion (``neuroevo.runs.champion``), its
counters and hashes, the recruitment-order genes of an encoding that has them
(common_drive's beta) and, for a multiobjective run, the population's Pareto front
(:func:`pareto_front`, ``deap.tools.sortNondominated``).  ``neuroevo.runs.run``
re-exports both.
"""
from __future__ import annotations

import pathlib
from typing import Callable, Optional

import numpy as np
from deap import base, tools

import genomes
from neuroevo.errors import UserError
from neuroevo.config import FITNESS_TERMS
from neuroevo.runs import checkpoint as ck
from neuroevo.runs.champion import find_champion, read_records

__all__ = ["inspect_run", "pareto_front"]


def pareto_front(costs: np.ndarray) -> np.ndarray:
    """The rows of ``costs`` ``(n, n_objectives)`` (all minimised) that no other row
    dominates (``deap.tools.sortNondominated``'s first front; equal rows all kept), in
    their original order."""

    class _Cost(base.Fitness):
        weights = (-1.0,) * costs.shape[1]

    class _Ind:
        __slots__ = ("fitness", "row")

        def __init__(self, row):
            self.row = row
            self.fitness = _Cost(tuple(costs[row]))

    inds = [_Ind(i) for i in range(costs.shape[0])]
    first = tools.sortNondominated(inds, len(inds), first_front_only=True)[0] if inds else []
    return costs[np.sort([ind.row for ind in first]).astype(np.int64)]


def _recruitment_order(config: dict, best) -> Optional[dict]:
    """The champion's recruitment-order genes (``order_report`` of an encoding that has one,
    e.g. common_drive's beta per muscle), or None."""
    enc_cfg = config.get("encoding") or {}
    try:
        enc = genomes.encoding_from_dict(enc_cfg.get("name", "direct"), enc_cfg.get("params") or {})
    except UserError:
        return None
    report = getattr(enc, "order_report", None)
    return report(best) if callable(report) else None


def inspect_run(run_dir, warn: Optional[Callable[[str], None]] = None,
                latest: Optional[tuple] = None) -> dict:
    """Summary of a run's newest valid checkpoint (what ``neuroevo inspect --json`` prints).
    ``latest``: that checkpoint, ``checkpoint.load_latest(run_dir)``, when already loaded.
    ``best_*`` describe the run's champion (``neuroevo.runs.champion``): ``best_generation``
    and ``best_index`` are where it was scored (None when the run log lacks its record)."""
    run_dir = pathlib.Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(f"{run_dir}: no such run folder")
    meta, arrays, path = ck.load_latest(run_dir, warn=warn) if latest is None else latest
    st = meta["state"]
    hof = arrays["hof_genes"]
    best = hof[0]
    try:
        records = read_records(run_dir)
    except UserError:          # an unreadable run log: the checkpoint is still summarised
        records = []
    champ = find_champion(run_dir, records, latest=(meta, arrays, path))
    last = st["logbook"][-1] if st["logbook"] else {}
    info = {
        "run_dir": str(run_dir),
        "checkpoint": f"{ck.CKPT_DIR}/{path.name}",
        "generation": int(meta["generation"]),
        "generations": int(meta["config"].get("generations", 0)),
        "algorithm": st["algorithm"],
        "evaluations": int(st["evaluations"]),
        "best_fitness": float(arrays["hof_score"][0]),
        "best_genome_sha256": champ.genes_sha256,
        "best_terms": {t: float(arrays["hof_terms"][0, i]) for i, t in enumerate(FITNESS_TERMS)},
        "best_generation": None if champ.note else champ.generation,
        "best_index": None if champ.note else champ.index,
        "n_genes": int(best.shape[0]),
        "population_mean_fitness": last.get("fitness", {}).get("mean"),
        "config_hash": meta["config_hash"],
        "code_version": meta["code_version"].get("sha256"),
    }
    order = _recruitment_order(meta["config"], best)
    if order is not None:
        info["recruitment_order"] = order
    fit_cfg = meta["config"].get("fitness", {})
    if fit_cfg.get("mode") == "multiobjective":
        front = pareto_front(np.asarray(arrays["pop_fit"], dtype=np.float64))
        names = fit_cfg.get("objectives") or [
            t for t in FITNESS_TERMS if fit_cfg.get("weights", {}).get(t, 0) > 0]
        info["objectives"] = list(names)
        info["pareto_front"] = front[np.lexsort(front.T[::-1])].tolist()
    return info
