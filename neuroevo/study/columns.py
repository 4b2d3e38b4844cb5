"""The per-run columns of a study (``study.csv``, the statistics of ``predictions``), known
before anything runs, and each run's values of them.

:func:`study_columns` gives, from the resolved experiments alone (task name, its
``force_levels``, the encoding and its ``order``) and the study's ``permutations``, the
columns each condition's runs will have, in ``study.csv`` order; :func:`run_values`
gives one analysed run's values (``None`` where undefined).  ``study.csv`` is written
from both (``neuroevo.study.report``), so the columns a ``predictions`` block may name
(validated in ``neuroevo.study.schema``) are the columns the file holds.

Columns (``docs/reference/recruitment_keys.md`` defines each figure):

- ``condition``, ``seed``, ``generation``, ``cost``, ``probe_cost``, ``term_<t>`` (each
  fitness term, ``neuroevo.config.FITNESS_TERMS`` in sorted order);
- per part (``probe``: the champion on the study's probe; ``task``: on the run's own
  task episodes) and muscle: ``<part>_<muscle>_<figure>`` for ``rho``,
  ``rho_null_975``, ``concordance``, ``ordered`` and the figures of
  ``folder.EXTRA_METRICS``;
- ``gen0_<muscle>_rho``; with ``permutations`` > 0, ``perm_<k>`` (Dideriksen's test) and
  ``perm_size_minus_random``, the size-ordered reassignment's cost minus the median
  random one's (< 0: size order beats a random order);
- appended (issue 21): ``<part>_<muscle>_tau_b``, ``..._tau_b_null_975``,
  ``..._recruitment_range``; ``beta_muscle1``, ``beta_muscle2`` when the encoding is
  ``common_drive`` with ``order: sized``; with the ``levels`` task, per level ``L``
  (named by its percent, :func:`level_name`): ``task_level<L>_error`` and per muscle
  ``task_<muscle>_level<L>_<k>`` for ``active_units``, ``rate_mean_Hz``,
  ``rate_peak_Hz``, ``switches_per_s``, ``substitutions_per_s`` (``neuroevo.analysis.levels``).
"""
from __future__ import annotations

import math
from typing import Iterable, Optional

from neuroevo.study.figures import EXTRA_METRICS, MUSCLES, get_metric, is_ordered

__all__ = ["study_columns", "experiment_columns", "run_values", "level_name", "PARTS",
           "ORDER_KEYS", "LEVEL_UNIT_KEYS", "PERM_KEYS"]

PARTS = ("probe", "task")
#: the per-muscle order figures appended in issue 21
ORDER_KEYS = ("tau_b", "tau_b_null_975", "recruitment_range")
#: the per-level, per-muscle figures of the levels task
LEVEL_UNIT_KEYS = ("active_units", "rate_mean_Hz", "rate_peak_Hz", "switches_per_s",
                   "substitutions_per_s")
#: the per-run figures of Dideriksen's test (``perm_<k>``)
PERM_KEYS = ("p", "beats", "original_cost", "random_cost_median", "random_delta_median",
             "size_order_cost", "size_order_delta")
_PER = ("rho", "rho_null_975", "concordance", "ordered")


def level_name(level: float) -> str:
    """A force level (fraction of F1_max, e.g. 0.025) named by its percent: ``"2.5"``
    (``0.02`` -> ``"2"``, ``0.1`` -> ``"10"``; ``neuroevo.analysis.levels.level_key``)."""
    from neuroevo.analysis.levels import level_key
    return level_key(level)


def _levels(exp: dict) -> list[str]:
    task = exp.get("task") or {}
    if task.get("name") != "levels":
        return []
    names: list[str] = []
    for lv in task.get("force_levels") or []:
        n = level_name(lv)
        if n not in names:
            names.append(n)
    return names


def _sized(exp: dict) -> bool:
    enc = exp.get("encoding") or {}
    return enc.get("name") == "common_drive" and (enc.get("params") or {}).get("order") == "sized"


def experiment_columns(exp: dict, permutations: int = 0) -> list[str]:
    """The ``study.csv`` columns of runs of the resolved experiment dict ``exp``."""
    from neuroevo.config import FITNESS_TERMS
    cols = ["condition", "seed", "generation", "cost", "probe_cost"]
    cols += [f"term_{t}" for t in sorted(FITNESS_TERMS)]
    per = list(_PER) + [n for n, _, _ in EXTRA_METRICS]
    for part in PARTS:
        for m in MUSCLES:
            cols += [f"{part}_{m}_{p}" for p in per]
    cols += [f"gen0_{m}_rho" for m in MUSCLES]
    if permutations:
        cols += [f"perm_{k}" for k in PERM_KEYS]
        cols.append("perm_size_minus_random")
    for part in PARTS:
        for m in MUSCLES:
            cols += [f"{part}_{m}_{k}" for k in ORDER_KEYS]
    if _sized(exp):
        cols += [f"beta_{m}" for m in MUSCLES]
    for lv in _levels(exp):
        cols.append(f"task_level{lv}_error")
        for m in MUSCLES:
            cols += [f"task_{m}_level{lv}_{k}" for k in LEVEL_UNIT_KEYS]
    return cols


def study_columns(experiments: dict, permutations: int = 0) -> dict[str, list[str]]:
    """``{condition: its runs' columns}`` of a study's resolved experiments
    (``ResolvedStudy.experiments``)."""
    return {c: experiment_columns(e, permutations) for c, e in experiments.items()}


def union_columns(per_condition: dict[str, list[str]]) -> list[str]:
    """Every condition's columns, first-seen order (the header of ``study.csv``)."""
    out: list[str] = []
    seen: set = set()
    for cols in per_condition.values():
        for c in cols:
            if c not in seen:
                seen.add(c)
                out.append(c)
    return out


def _num(v) -> Optional[float]:
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    v = float(v)
    return None if math.isnan(v) else v


def _part(final: Optional[dict], part: str) -> Optional[dict]:
    if not final:
        return None
    return final if part == "probe" else final.get("task")


def run_values(r: dict) -> dict:
    """``{column: value}`` of one analysed run (a ``folder.collect_runs`` row): floats
    (``None`` where undefined), ``condition`` and ``seed`` as they are, ``ordered`` and
    ``perm_beats`` 0/1 (``None`` without the figures)."""
    final = r.get("final") or {}
    out: dict = {"condition": r["condition"], "seed": r["seed"], "generation": r["generation"],
                 "cost": _num(r["cost"]), "probe_cost": _num(final.get("probe_cost"))}
    for t, v in (r.get("terms") or {}).items():
        out[f"term_{t}"] = _num(v)
    for part in PARTS:
        f = _part(r.get("final"), part)
        for m in MUSCLES:
            for k in ("rho", "rho_null_975", "concordance"):
                out[f"{part}_{m}_{k}"] = get_metric(f, m, k)
            out[f"{part}_{m}_ordered"] = int(is_ordered(f, m)) if f else None
            for name, key, sub in EXTRA_METRICS:
                out[f"{part}_{m}_{name}"] = get_metric(f, m, key, sub)
            for k in ORDER_KEYS:
                out[f"{part}_{m}_{k}"] = get_metric(f, m, k)
    for m in MUSCLES:
        out[f"gen0_{m}_rho"] = get_metric(r.get("gen0"), m, "rho")
    pm = final.get("permutations") if isinstance(final.get("permutations"), dict) else None
    for k in PERM_KEYS:
        if pm is None:
            out[f"perm_{k}"] = None
        else:
            out[f"perm_{k}"] = int(pm[k]) if k == "beats" else _num(pm[k])
    size_c, rand_c = out.get("perm_size_order_cost"), out.get("perm_random_cost_median")
    out["perm_size_minus_random"] = (None if size_c is None or rand_c is None
                                     else size_c - rand_c)
    beta = (final.get("order") or {}).get("beta") or {}
    for m in MUSCLES:
        out[f"beta_{m}"] = _num(beta.get(m))
    for lv, d in ((final.get("task_levels") or {}).get("levels") or {}).items():
        out[f"task_level{lv}_error"] = _num(d.get("error"))
        for m in MUSCLES:
            for k in LEVEL_UNIT_KEYS:
                out[f"task_{m}_level{lv}_{k}"] = _num((d.get(m) or {}).get(k))
    return out


def column_values(rows: Iterable[dict], column: str) -> list:
    """The values of ``column`` over ``rows`` (``None`` where a run lacks it)."""
    return [run_values(r).get(column) for r in rows]
