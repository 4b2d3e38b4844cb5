"""A study's analysis of one finished run: its champion and generation 0 on the probe,
rho over generations, and the Dideriksen test's summary (:func:`default_analyzer`)."""

from __future__ import annotations

import json
import pathlib
from typing import Optional

_KEEP_MUSCLE = ("rho", "rho_null_975", "rho_p", "concordance", "n_pairs", "pulse_share",
                "rate_Hz", "duty", "min_c0_ratio", "time_below_0p9_s", "switches_per_s",
                "substitutions_per_s", "force_cv", "force_mean_N", "recruited", "threshold_N",
                "threshold_fraction", "unit_types", "tau_b", "tau_b_null_975",
                "recruitment_range")


def _trim(result: Optional[dict]) -> Optional[dict]:
    """The figures a study needs from an ``analyze_run`` result (JSON-ready)::

        {"muscle1": {...}, "muscle2": {...},   # on the probe (keys _KEEP_MUSCLE);
                                               # without a probe: on the run's task
         "probe_cost": x, "task_cost": x, "task_terms": {...},
         "task": {"muscle1": {...}, "muscle2": {...}}, "genome": {...}}

    (``analyze_run`` puts the probe's figures under ``"probe"`` and the run's own
    task's under ``"task"``; a result without a probe keeps only the task's.)"""
    if result is None:
        return None

    def muscles(part):
        out = {}
        for m in ("muscle1", "muscle2"):
            d = (part or {}).get(m)
            if isinstance(d, dict):
                out[m] = {k: d[k] for k in _KEEP_MUSCLE if k in d}
        return out

    probe, task = result.get("probe"), result.get("task")
    out: dict = dict(muscles(probe if isinstance(probe, dict) else task))
    out["probe_cost"] = probe.get("cost") if isinstance(probe, dict) else None
    out["task_cost"] = task.get("cost") if isinstance(task, dict) else None
    out["task_terms"] = task.get("terms") if isinstance(task, dict) else None
    out["task"] = muscles(task)
    g = result.get("genome") or {}
    out["genome"] = {k: g[k] for k in ("source", "generation", "index", "genes_sha256", "n_genes",
                                       "encoding") if k in g}    # no paths: folders move
    if result.get("permutations"):          # only with the test on: files stay as they were
        out["permutations"] = permutation_summary(result["permutations"])
    return json.loads(json.dumps(out, default=_jsonable))


#: a run's evolved assignment "beats" the random reassignments when its p is at most this
PERMUTATION_ALPHA = 0.05


def permutation_summary(perm: dict) -> dict:
    """The study's figures of Dideriksen et al.'s test (``analyze_genome(...,
    permutations=K)["permutations"]``: costs on the run's task, lower is better)::

        {"k", "seed", "thresholds_from", "original_cost",
         "size_order_cost", "size_order_delta",     # the size-ordered reassignment
         "random_costs": [K], "random_cost_median", "random_delta_median",
         "n_random_at_or_below",                    # random reassignments costing <= the original
         "p",          # (1 + n_random_at_or_below) / (K + 1): one-sided permutation p that the
                       # evolved assignment is better than a random one (1 when none is better)
         "beats"}      # p <= PERMUTATION_ALPHA (possible only with K >= 19)

    ``p`` counts ties as not better (a permutation that leaves the genome as it was, e.g.
    among identical motoneurons, costs the same bits), so it is 1 when every
    reassignment costs the same as the original."""
    orig = float(perm["original_cost"])
    rc = [float(r["cost"]) for r in perm["random"]]
    k = len(rc)
    n_le = sum(1 for c in rc if c <= orig)
    p = (1 + n_le) / (k + 1)
    so = perm["size_order"]
    return {"k": k, "seed": int(perm["seed"]), "thresholds_from": perm["thresholds_from"],
            "original_cost": orig, "size_order_cost": float(so["cost"]),
            "size_order_delta": float(so["delta"]), "random_costs": rc,
            "random_cost_median": float(perm["random_cost_median"]),
            "random_delta_median": float(perm["random_delta_median"]),
            "n_random_at_or_below": n_le, "p": p, "beats": bool(p <= PERMUTATION_ALPHA)}


def _jsonable(x):
    import numpy as np
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def _log_records(run_dir: pathlib.Path) -> tuple[Optional[dict], list]:
    """``(generation 0's /generation/best message, [/generation/recruitment messages])``
    of a finished run's log, decoding only those (the full reader parses every
    generation's genes: 5x slower); falls back to ``runlog.read_generations``."""
    from neuroevo.runs import runlog
    from neuroevo.runs.mcap_json import loads
    path = runlog.runlog_path(run_dir)
    if not path.is_file():
        return None, []
    try:
        from mcap.reader import make_reader
        best0, recs = None, []
        with open(path, "rb") as fh:
            for _s, ch, msg in make_reader(fh).iter_messages(    # file order: no heap;
                    topics=[runlog.TOPIC_BEST, runlog.TOPIC_RECRUITMENT],  # sorted below
                    log_time_order=False):
                if ch.topic == runlog.TOPIC_BEST:
                    if best0 is None:
                        best0 = loads(msg.data)
                else:
                    recs.append(loads(msg.data))
        if best0 is not None and int(best0.get("generation", -1)) != 0:
            raise ValueError("first best is not generation 0")
        recs.sort(key=lambda r: int(r["generation"]))
        return best0, recs
    except Exception:  # noqa: BLE001 - an unfinished or unusual log: the full reader
        gens = runlog.read_generations(run_dir)
        best0 = next((dict(g["best"], generation=0) for g in gens if g["generation"] == 0), None)
        return best0, [dict(g["recruitment"], generation=g["generation"]) for g in gens
                       if isinstance(g.get("recruitment"), dict)]


def _from_record(rec: dict, probe: Optional[str]) -> Optional[dict]:
    """A run-log recruitment record in the trimmed form of :func:`_trim` (the summary keys
    only), or None when it lacks the probe the study measures on.  ``rec`` as read from
    the log or as written (non-finite values as strings: restored here)."""
    from neuroevo.runs.mcap_json import restore_nonfinite
    rec = restore_nonfinite(rec)
    part = rec.get("probe") if probe is not None else rec.get("task")
    if not isinstance(part, dict) or (probe is not None and part.get("name") != probe):
        return None
    out = {m: part[m] for m in ("muscle1", "muscle2") if isinstance(part.get(m), dict)}
    out["task"] = {m: rec["task"][m] for m in ("muscle1", "muscle2")} \
        if isinstance(rec.get("task"), dict) else {}
    out.update(probe_cost=None, task_cost=None, task_terms=None,
               genome={"source": "run log", "generation": int(rec["generation"]),
                       "index": int(rec.get("index", 0)), "genes_sha256": rec.get("genes_sha256")})
    return out


def _series(records: list, probe: Optional[str]) -> Optional[dict]:
    """rho of each generation's best from the run log's recruitment records (on the probe,
    or on the task without one): ``{"generation": [...], "muscle1": [...], "muscle2": [...]}``;
    records as read or as written (a non-finite rho as a string: restored here)."""
    from neuroevo.runs.mcap_json import restore_nonfinite
    gens, rho = [], {"muscle1": [], "muscle2": []}
    for rec in records:
        part = rec.get("probe") if probe is not None else rec.get("task")
        gens.append(int(rec["generation"]))
        for m in rho:
            v = restore_nonfinite(part.get(m, {}).get("rho")) if isinstance(part, dict) else None
            rho[m].append(v if isinstance(v, (int, float)) else None)
    return {"generation": gens, **rho} if gens else None


def _extras(cfg, champ, res: dict) -> dict:
    """The champion's common-drive order genes (``{"order": encoding.order_report}``, when
    the encoding has them) and, on the ``levels`` task, its per-level figures on its
    task episodes (``{"task_levels": neuroevo.analysis.levels.level_metrics}``); ``{}``
    otherwise (the analysis files of other runs stay as they were)."""
    from neuroevo.config import resolve_encoding, resolve_plant
    out: dict = {}
    plant_params = resolve_plant(cfg)
    enc = resolve_encoding(cfg, plant_params)
    if hasattr(enc, "order_report"):
        rep = enc.order_report(champ.genes)
        out["order"] = {k: rep[k] for k in ("encoding", "order", "beta", "theta0_mv") if k in rep}
    traces = (res.get("_traces") or {}).get("task")
    if cfg.task.name == "levels" and traces:
        from neuroevo.analysis.levels import level_metrics
        from neuroevo.sim.evaluate import task_plant
        out["task_levels"] = level_metrics(traces, cfg.task, int(cfg.seed), champ.generation,
                                           task_plant(cfg.task, plant_params))
    return json.loads(json.dumps(out, default=_jsonable))


def default_analyzer(run_dir, probe: Optional[str], permutations: int = 0, *,
                     cfg=None, latest: Optional[tuple] = None,
                     records: Optional[list] = None) -> Optional[dict]:
    """``{"final", "gen0", "series"}`` of a finished run folder.

    ``final``: ``neuroevo.analysis.analyze.analyze_genome`` of the run's champion
    (``neuroevo.runs.champion``: the newest checkpoint's hall-of-fame best, on the task
    episodes of the generation it was scored in, with its index: what
    ``analyze_run(run_dir)`` measures) on
    ``probe`` (None: on the run's own task episodes only), trimmed (:func:`_trim`);
    ``permutations`` K > 0 adds Dideriksen et al.'s test (``analyze_genome(...,
    permutations=K, seed=the run's seed)``: the K reassigned genomes evaluated as one
    population; :func:`permutation_summary`).
    ``gen0``: generation 0's best, from the run log's recruitment record of generation
    0 (the same metrics, computed during the run: ``neuroevo.analysis.genlog``), or
    analysed here when the log has none.  ``series``: rho of every generation's best
    (:func:`_series`).

    ``cfg`` (the run's ``ExperimentConfig``) and ``latest`` (``checkpoint.load_latest(run_dir)``)
    save reading them again when the caller has them (``execute_job``), and so does
    ``records``, the run's ``/generation/recruitment`` messages of every generation as
    it wrote them (``RunResult.recruitment``; when they do not run from generation 0 to
    the checkpoint's, the log is read).  The permuted
    genomes are evaluated on the run's task only (their probe costs are not part of
    the study's figures)."""
    from neuroevo.analysis.analyze import analyze_genome
    import numpy as np
    from neuroevo.runs import checkpoint as ck
    from neuroevo.runs.champion import champion_from_checkpoint
    from neuroevo.runs.run import load_run_config
    run_dir = pathlib.Path(run_dir)
    cfg = load_run_config(run_dir) if cfg is None else cfg
    meta, arrays, path = ck.load_latest(run_dir) if latest is None else latest
    given = bool(records) and ([int(r["generation"]) for r in records]
                               == list(range(int(meta["generation"]) + 1)))
    best0 = None
    if not given:
        best0, records = _log_records(run_dir)
    champ = champion_from_checkpoint(meta, arrays, path, records)   # the one definition
    levels = cfg.task.name == "levels"
    res = analyze_genome(cfg, champ.genes, probe=probe, generation=champ.generation,
                         index=champ.index, permutations=int(permutations), seed=int(cfg.seed),
                         permutation_probe_costs=False, source={"source": "checkpoint"},
                         keep_traces=levels)
    final = _trim(res)
    final.update(_extras(cfg, champ, res))
    rec0 = next((r for r in records if int(r["generation"]) == 0), None)
    gen0 = _from_record(rec0, probe) if rec0 is not None else None
    if gen0 is None and given:              # generation 0's best genes, from the log
        best0, _ = _log_records(run_dir)
    if gen0 is None and best0 is not None and "genes" in best0:
        gen0 = _trim(analyze_genome(cfg, np.asarray(best0["genes"], dtype=np.float64),
                                    probe=probe, generation=0, index=int(best0.get("index", 0)),
                                    source={"source": "generation"}))
    return {"final": final, "gen0": gen0, "series": _series(records, probe)}
