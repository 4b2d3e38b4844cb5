"""Recruitment metrics of each generation's best individual, for the run log.

``GenerationRecruitment(spec)(genes, generation, index) -> dict`` re-simulates one
genome with the per-step record on (one kernel call per task, the record build
only: the metrics of a recorded run are bit-identical, so nothing is evaluated
twice) on the run's own task episodes of that generation (as global individual
``index``, so with its encoder noise) and on the probe ``PROBES["ramp"]``
(when this version has the ramp task), and returns the message of the run
log's ``/generation/recruitment`` topic (``neuroevo.runs.runlog.RECRUITMENT_SCHEMA``)::

    {"generation": int, "index": int, "genes_sha256": str, "elapsed_s": float,
     "reused": bool (parts taken from an earlier generation's identical genome),
     "task":  {"muscle1": {...}, "muscle2": {...}} or null,
     "probe": {"name": "ramp", "muscle1": {...}, "muscle2": {...}} or null}

Per muscle the keys :data:`SUMMARY_KEYS` of
``recruitment_metrics`` (the task's episodes aggregated by
``aggregate_episodes``): ``rho``, ``rho_null_975``, ``concordance``,
``pulse_share`` and ``min_c0_ratio`` (per type), ``switches_per_s``,
``force_cv``, ``threshold_fraction`` (per unit).

Switch: the environment variable ``NEUROEVO_RECRUITMENT_LOG``: ``probe`` or ``1``
(the default: the probe only, the comparable figure), ``both`` (probe and the
run's task episodes, about twice the cost), ``task`` (the task only), ``0`` (off:
no recruitment messages).  The cost (``docs/recruitment.md``) is why the task
part is not on by default.
The run loop also leaves it off when the backend's evaluator is not the
default one (tests with stand-in evaluators). It never changes a run's
results: it reads the genes and evaluates on its own.
"""

from __future__ import annotations

import os
import sys
import time
import math
from typing import Any, Mapping, Sequence

import numpy as np

from neuroevo.sim.probes import PROBE_SEED, PROBES, resolve_probe
from neuroevo.metrics.recruitment import recruitment_metrics, unit_sizes
from neuroevo.evolution.loop import genome_sha256

__all__ = ["GenerationRecruitment", "mode_from_env", "ENV_VAR", "traced_episodes", "recruitment_of_best",
           "aggregate_episodes", "SUMMARY_KEYS"]

ENV_VAR = "NEUROEVO_RECRUITMENT_LOG"

#: Per-muscle keys of the short summaries (run log, text output, study tables).
SUMMARY_KEYS = ("rho", "rho_null_975", "concordance", "pulse_share", "min_c0_ratio",
                "switches_per_s", "force_cv", "threshold_fraction")


# ---------------------------------------------------------------------------
# aggregating the per-episode metrics
# ---------------------------------------------------------------------------
_SUM_KEYS = {"n_pulses", "n_bursts", "substitutions", "n_pairs"}
_MIN_KEYS = {"min_c0_ratio", "min_c0_ratio_unit"}
_MEDIAN_KEYS = {"threshold_N", "threshold_fraction"}
_ANY_KEYS = {"recruited"}
_FIRST_KEYS = {"unit_names", "unit_types", "unit_index", "c0_nominal_gf", "rho_null_975",
               "rho_null_method", "f_max_N", "tau_b_null_975"}


def _reduce(vals: list, how: str):
    xs = [v for v in vals if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if not xs:
        return None
    if how == "sum":
        return sum(xs)
    if how == "min":
        return float(min(xs))
    if how == "median":
        return float(np.median(xs))
    if how == "any":
        return bool(any(xs))
    return float(np.mean(xs))


def _combine(key: str, vals: list):
    first = vals[0]
    if key in _FIRST_KEYS or isinstance(first, str):
        return first
    how = ("sum" if key in _SUM_KEYS else "min" if key in _MIN_KEYS else
           "median" if key in _MEDIAN_KEYS else "any" if key in _ANY_KEYS else "mean")
    if isinstance(first, Mapping):
        return {k: _reduce([v.get(k) if v else None for v in vals], how) for k in first}
    if isinstance(first, list):
        return [_reduce([v[i] for v in vals], how) for i in range(len(first))]
    return _reduce(vals, how)


def aggregate_episodes(per_episode: Sequence[Mapping]) -> dict:
    """One ``{"muscle1", "muscle2"}`` over several episodes' ``recruitment_metrics``.

    Per key, over the episodes (None/undefined values left out; None if none is
    defined): counts (``n_pulses``, ``n_bursts``, ``substitutions``,
    ``n_pairs``) summed; ``min_c0_ratio*`` the minimum; ``threshold_N`` and
    ``threshold_fraction`` the median per unit; ``recruited`` any; the unit
    tables and the null (``rho_null_975``: the unit mix's) as they are;
    everything else (``rho``, ``concordance``, shares, rates, ``switches_per_s``,
    ``force_cv``, ...) the mean.  One episode is returned as it is."""
    if len(per_episode) == 1:
        return {m: per_episode[0][m] for m in ("muscle1", "muscle2")}
    out = {}
    for m in ("muscle1", "muscle2"):
        ms = [ep[m] for ep in per_episode]
        out[m] = {k: _combine(k, [x[k] for x in ms]) for k in ms[0]}
    return out



def mode_from_env() -> str:
    """``"probe"`` (the default), ``"both"``, ``"task"`` or ``"off"`` from :data:`ENV_VAR`
    (``1`` = ``probe``; ``0``, ``off``, ``no``, ``false``, ``none`` = ``off``)."""
    v = os.environ.get(ENV_VAR, "1").strip().lower()
    if v in ("0", "off", "no", "false", "none"):
        return "off"
    if v in ("task", "both"):
        return v
    return "probe"


def traced_episodes(genes: np.ndarray, encoding, task, plant_params, seed: int, generation: int,
                    index: int, episodes=None) -> list[dict]:
    """Normalised episode traces (``episode_trace``) of one genome ``(n_genes,)`` on
    ``task``'s episodes of ``generation`` as global individual ``index``: one
    recorded kernel call (the same arithmetic and kernel as ``neuroevo.evaluate``: the
    lockstep kernel unless ``NEUROEVO_KERNEL`` says otherwise; both record the same bits).
    ``episodes``: those episodes if already made (``task.make_episodes``)."""
    from neuroevo.sim.episode_trace import episode_trace
    from neuroevo.sim.evaluate import encoder_noise, kernel_function, mn_noise_for, task_plant, trace_dict

    run_closed_loop = kernel_function()

    params = task_plant(task, plant_params)
    ep = episodes if episodes is not None else _make_episodes(task, params, seed, generation)
    pa = params.kernel_arrays()
    net = encoding.decode(np.asarray(genes, dtype=np.float64)[None, :])
    noise = encoder_noise(seed, generation, [int(index)], ep.n_episodes, ep.n_steps, net.n_in,
                   float(task.encoder_noise_sigma))
    _s, _k, _d, tr = run_closed_loop(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target,
                                     ep.ext_torque, ep.settle_steps, noise, record=True,
                                     force_ref=ep.force_ref, force_norm=ep.force_norm,
                                     mn_noise=mn_noise_for(encoding, net, params, seed, generation,
                                                           ep.n_episodes))
    td = trace_dict(tr, pa.pmu.shape[1], net.n_sens, net.n_in, ep.dt, int(index))
    return [episode_trace(td, e, params=params, dt_s=ep.dt) for e in range(ep.n_episodes)]


def _make_episodes(task, params, seed: int, generation: int):
    kw = {"plant": params} if hasattr(task, "needs_plant") else {}
    return task.make_episodes(seed, generation, float(params.dt_s), **kw)


def _summary(agg: dict) -> dict:
    return {m: {k: agg[m][k] for k in SUMMARY_KEYS} for m in ("muscle1", "muscle2")}


class GenerationRecruitment:
    """Callable ``(genes (n_genes,), generation, index) -> message`` (module docstring)
    for the run of ``spec`` (a ``neuroevo.backends.EvalSpec``)."""

    #: task and probe parts kept for genomes met again (oldest dropped first)
    CACHE_SIZE = 8

    def __init__(self, spec, mode: str | None = None):
        from neuroevo.backends import built_objects
        from neuroevo.sim.evaluate import task_plant
        from neuroevo.sim.tasks import TASKS

        self.mode = mode_from_env() if mode is None else mode
        self.encoding, self.task, self.plant_params = built_objects(spec)
        self.seed = int(spec.seed)
        self.c0, self.fmax = unit_sizes(task_plant(self.task, self.plant_params))
        self.hold = (float(self.task.settle_s), float(self.task.duration_s))
        self._cache: dict = {}
        self._episode_cache: dict = {}
        self.probe = None
        if self.mode in ("probe", "both") and PROBES["ramp"]["task"]["name"] in TASKS:
            self.probe = resolve_probe("ramp")
            self.probe_c0, self.probe_fmax = unit_sizes(task_plant(self.probe["task"],
                                                                   self.plant_params))

        #: the run's own task is measured too ("task", "both"; or no probe in this version)
        self.with_task = self.mode in ("task", "both") or self.probe is None

    @property
    def enabled(self) -> bool:
        return self.mode != "off"

    def _task_key(self, sha: str, generation: int, index: int) -> tuple:
        """What the task part depends on: the genes, and the generation / index only
        where the episodes (``resample_each_generation``) or the noise do."""
        t = self.task
        return (sha, int(generation) if t.resample_each_generation else 0,
                (int(generation), int(index)) if t.encoder_noise_sigma > 0 else None)

    def _episodes(self, which: str, task, seed: int, generation: int):
        """The task's episodes, made once per generation key (making them can cost
        as much as the traced run: a load task computes the limb's strength)."""
        key = (which, int(generation) if task.resample_each_generation else 0)
        ep = self._episode_cache.get(key)
        if ep is None:
            from neuroevo.sim.evaluate import task_plant
            ep = _make_episodes(task, task_plant(task, self.plant_params), seed, generation)
            if len(self._episode_cache) > 2:
                self._episode_cache.clear()
            self._episode_cache[key] = ep
        return ep

    def _task_part(self, genes, generation, index) -> dict:
        trs = traced_episodes(genes, self.encoding, self.task, self.plant_params, self.seed,
                              generation, index,
                              self._episodes("task", self.task, self.seed, generation))
        per = [recruitment_metrics(t, c0_nominal=self.c0, f_max_N=self.fmax,
                                   hold_window=self.hold) for t in trs]
        return _summary(aggregate_episodes(per))

    def _probe_part(self, genes) -> dict:
        pr = self.probe
        ptr = traced_episodes(genes, self.encoding, pr["task"], self.plant_params, PROBE_SEED, 0, 0,
                              self._episodes("probe", pr["task"], PROBE_SEED, 0))
        w = pr["hold_window_s"], pr["threshold_window_s"]
        pper = [recruitment_metrics(t, c0_nominal=self.probe_c0, f_max_N=self.probe_fmax,
                                    hold_window=None if w[0] is None else tuple(w[0]),
                                    threshold_window=None if w[1] is None else tuple(w[1]))
                for t in ptr]
        return {"name": pr["name"], **_summary(aggregate_episodes(pper))}

    def __call__(self, genes: np.ndarray, generation: int, index: int) -> dict[str, Any]:
        """The message for ``genes`` as individual ``index`` of ``generation``.  A genome
        met before (elitism keeps a generation's best for many generations) reuses
        its parts where they cannot differ (the probe: always; the task: unless its
        episodes or noise depend on the generation / index); ``reused`` says so."""

        t0 = time.perf_counter()
        genes = np.asarray(genes, dtype=np.float64)
        sha = genome_sha256(genes)
        reused = True
        task_part = None
        if self.with_task:
            tk = self._task_key(sha, generation, index)
            task_part = self._cache.get(("task", tk))
            if task_part is None:
                reused = False
                task_part = self._remember(("task", tk), self._task_part(genes, generation, index))
        probe_part = None
        if self.probe is not None:
            probe_part = self._cache.get(("probe", sha))
            if probe_part is None:
                reused = False
                probe_part = self._remember(("probe", sha), self._probe_part(genes))
        return {"generation": int(generation), "index": int(index), "genes_sha256": sha,
                "task": task_part, "probe": probe_part, "reused": reused,
                "elapsed_s": time.perf_counter() - t0}

    def _remember(self, key, value):
        self._cache[key] = value
        while len(self._cache) > self.CACHE_SIZE:
            self._cache.pop(next(iter(self._cache)))
        return value


_RECRUITERS: dict[str, GenerationRecruitment | None] = {}


def recruitment_of_best(spec, genes: np.ndarray, generation: int, index: int) -> dict | None:
    """The run loop's entry point: the message for one generation's best, or None
    when switched off (:data:`ENV_VAR`).  One :class:`GenerationRecruitment` per
    spec and mode.  A failure is reported once on stderr and switches the
    measurement off for the rest of the run (the run itself goes on)."""

    mode = mode_from_env()
    if mode == "off":
        return None
    key = f"{spec.digest()}:{mode}"
    rec = _RECRUITERS.get(key, False)
    if rec is None:
        return None
    try:
        if rec is False:
            rec = _RECRUITERS[key] = GenerationRecruitment(spec, mode)
        return rec(genes, generation, index)
    except Exception as exc:  # noqa: BLE001 - an optional measurement must not stop a run
        print(f"warning: recruitment metrics of generation {generation} failed "
              f"({type(exc).__name__}: {exc}); not logged for the rest of this run",
              file=sys.stderr, flush=True)
        _RECRUITERS[key] = None
        return None
