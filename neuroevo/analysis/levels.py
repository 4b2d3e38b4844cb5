"""Per-level figures of the ``levels`` task (issue 21): error, active units, rates and
rotation in each force level's scored window (``docs/recruitment.md``, "Per level").

A level's **window** in an episode is every scored step of that level (the steps
``level_settle_s`` or more into one of its segments, :class:`neuroevo.sim.tasks.LevelsTask`;
a level held in several rounds pools its segments).  With ``T`` the window's length
[s], ``n_u`` a unit's pulses in the window and ``F1``/``ref`` muscle 1's force and the
task's force reference [N] (``Episodes.force_ref``; ``level * F1_max`` for a steady
level):

- ``error``: ``sqrt(mean over the window of ((F1 - ref) / (level F1_max))^2)``, the
  task's relative error restricted to the level;
- per muscle, ``active_units``: units with ``n_u >= 2`` (:data:`ACTIVE_PULSES`);
  ``rate_mean_Hz``: the mean of ``n_u / T`` over the active units (None without any);
  ``rate_peak_Hz``: the highest ``n_u / T`` of the muscle's units;
  ``switches_per_s``: ``recruitment_metrics``' rotation measure with the window as its
  hold window (on/off switches per unit per second between consecutive window steps),
  and ``substitutions_per_s`` the same way (one unit off while another comes on).

Each figure is computed per episode and averaged over the episodes that define it
(:func:`level_metrics`).  Levels are named by their percent
(``neuroevo.study.columns.level_name``: 0.025 -> ``"2.5"``).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

__all__ = ["level_windows", "level_metrics", "episode_level_metrics", "ACTIVE_PULSES",
           "level_key"]

#: pulses in a window that make a unit active there
ACTIVE_PULSES = 2


def level_key(level: float) -> str:
    """A level's name, its percent (``0.025`` -> ``"2.5"``, ``0.1`` -> ``"10"``)."""
    return format(round(100.0 * float(level), 9), "g")


def level_windows(task, seed: int, generation: int, n_episodes: int, n_steps: int, dt: float,
                  plant) -> list[dict]:
    """Per episode ``{"level": (n_steps,) float (the step's level, a fraction of F1_max),
    "scored": (n_steps,) bool, "force_ref": (n_steps,) [N], "f1_max_N": float}`` of a
    ``LevelsTask``'s episodes of ``generation`` (the draws of ``task.make_episodes``:
    the level order of each round from the episode's stream); ``plant``: the task's
    plant (``task_plant``)."""
    from neuroevo.sim.task_base import episode_rng

    ep = task.make_episodes(int(seed), int(generation), float(dt), plant=plant)
    g = int(generation) if task.resample_each_generation else 0
    settle = int(round(task.level_settle_time_s / float(dt)))
    f1 = task.f1_max_n(plant)
    out = []
    for e in range(int(n_episodes)):
        lv = np.asarray(task.force_levels, dtype=np.float64)[task.order(episode_rng(seed, g, e))]
        seg, within = task._segments(int(n_steps), float(dt), lv.shape[0])
        ref = np.asarray(ep.force_ref[e], dtype=np.float64)[:n_steps]
        out.append({"level": lv[seg], "scored": within >= settle, "force_ref": ref,
                    "f1_max_N": f1})
    return out


def episode_level_metrics(trace: dict, window: dict, levels: Sequence[float], c0_nominal,
                          f_max_N) -> dict:
    """``{level name: {"level", "error", "steps", "muscle1": {...}, "muscle2": {...}}}`` of
    one normalised episode trace (module docstring); ``window``: its
    :func:`level_windows` entry."""
    from neuroevo.analysis.recruitment import recruitment_metrics

    dt = float(trace["dt_s"])
    force1 = np.asarray(trace["force"], dtype=np.float64)[:, 0]
    pulses = np.asarray(trace["pulses"]) > 0
    muscle = np.asarray(trace["unit_muscle"], dtype=np.int64)
    n = pulses.shape[0]
    out: dict[str, Any] = {}
    for L in dict.fromkeys(float(x) for x in levels):
        mask = window["scored"][:n] & np.isclose(window["level"][:n], L, rtol=0.0, atol=1e-12)
        k = int(mask.sum())
        name = level_key(L)
        d: dict[str, Any] = {"level": L, "steps": k, "error": None}
        if k == 0:
            out[name] = dict(d, muscle1=None, muscle2=None)
            continue
        rel = (force1[mask] - window["force_ref"][:n][mask]) / (L * window["f1_max_N"])
        d["error"] = float(math.sqrt(float(np.mean(rel * rel))))
        T = k * dt
        counts = pulses[mask].sum(axis=0)
        rot = recruitment_metrics(trace, c0_nominal=c0_nominal, f_max_N=f_max_N,
                                  hold_window=mask)
        for m in (1, 2):
            idx = np.flatnonzero(muscle == m)
            rates = counts[idx] / T
            act = counts[idx] >= ACTIVE_PULSES
            d[f"muscle{m}"] = {
                "active_units": int(act.sum()),
                "rate_mean_Hz": float(rates[act].mean()) if act.any() else None,
                "rate_peak_Hz": float(rates.max()) if idx.size else None,
                "switches_per_s": rot[f"muscle{m}"]["switches_per_s"],
                "substitutions_per_s": rot[f"muscle{m}"]["substitutions_per_s"]}
        out[name] = d
    return out


def _mean(vals):
    xs = [float(v) for v in vals if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(np.mean(xs)) if xs else None


def level_metrics(traces: Sequence[dict], task, seed: int, generation: int, plant) -> dict:
    """``{"levels": {name: {"level", "error", "muscle1": {...}, "muscle2": {...}}},
    "n_episodes"}``: :func:`episode_level_metrics` of each episode trace of a ``levels``
    task run (its episodes of ``generation``; ``plant``: ``task_plant(task, params)``),
    each figure the mean over the episodes that define it."""
    from neuroevo.analysis.recruitment import unit_sizes

    if not traces:
        return {"levels": {}, "n_episodes": 0}
    dt = float(traces[0]["dt_s"])
    n = int(np.asarray(traces[0]["pulses"]).shape[0])
    wins = level_windows(task, seed, generation, len(traces), n, dt, plant)
    c0, fmax = unit_sizes(plant)
    per = [episode_level_metrics(tr, w, task.force_levels, c0, fmax)
           for tr, w in zip(traces, wins)]
    out: dict[str, Any] = {}
    for name in per[0]:
        eps = [p[name] for p in per]
        d: dict[str, Any] = {"level": eps[0]["level"], "error": _mean(e["error"] for e in eps)}
        for m in ("muscle1", "muscle2"):
            keys = ("active_units", "rate_mean_Hz", "rate_peak_Hz", "switches_per_s",
                    "substitutions_per_s")
            d[m] = {k: _mean((e[m] or {}).get(k) for e in eps) for k in keys}
        out[name] = d
    return {"levels": out, "n_episodes": len(traces)}
