"""Running a study: every (condition, seed) an ordinary run folder, then the report.

A study folder ``DIR``::

    study.resolved.json     the resolved study (every condition's resolved experiment,
                            seeds, probe, baselines) and its hash (``schema.study_hash``)
    study.yaml              a copy of the study file as given
    runs/<condition>/seed_<s>/   ordinary run folders (``neuroevo resume`` continues one)
    analysis/<condition>/seed_<s>.json   the run's final best cost and its recruitment
                            metrics on the probe (final best and generation 0's best);
                            with ``permutations: K``, Dideriksen et al.'s test of the
                            final best (:func:`permutation_summary`)
    baselines/<name>.json   the baseline genomes, analysis/baselines/<name>.json their metrics
    timings.json            wall times of each `study run` / `study resume` (not results)
    study.json, study.csv, study.md, plots/   the report (``neuroevo.study.report``)

:func:`run_study` validates the study (every condition, before anything runs),
writes ``study.resolved.json``, then runs what is missing: a run folder
without a config is started, one with a config but not all generations is
resumed from its newest checkpoint (``neuroevo.runs.run.resume_run``), a
finished one is left alone; then each finished run is analysed once.
Everything a run computes is deterministic in its seed, so a study resumed
after a SIGKILL (:func:`resume_study`) gives the same bits as an
uninterrupted one.  ``resume_study`` refuses a folder that is not a study, a
``study.resolved.json`` whose hash does not match its contents, and a study
file that changed since the study started (naming what changed).

Where the runs go:

- locally (default): one after another in this process, each on the local
  backend (``threads``: numba threads, None = all cores);
- on Dask (``dask={"workers": N}`` starts a ``LocalCluster`` of N single-
  threaded worker processes, forked from a forkserver that has imported what a
  worker needs once, ``neuroevo.study.worker_preload``; ``dask={"scheduler":
  ADDR}`` connects to one): one task per run, each run local inside its worker
  with that worker's threads; a worker runs one run at a time (a process-wide
  lock).  The side jobs (baselines, the random sample) are one task of low
  priority, taken by the first worker with no run left to start.  A worker
  that dies mid-run: the scheduler sends the task again and it resumes the
  run folder from its newest checkpoint.

With ``permutations: K`` in the study file every run's analysis also holds
Dideriksen et al.'s test of its final best (:func:`permutation_summary`).
"""
from __future__ import annotations

import contextlib
import json
import os
import pathlib
import sys
import threading
import time
import uuid
from typing import Any, Callable, Optional

from core.errors import UserError
from neuroevo.study.schema import ResolvedStudy, load_study, study_hash

__all__ = ["run_study", "resume_study", "execute_job", "default_analyzer", "load_resolved",
           "run_folder", "analysis_file", "STUDY_RESOLVED", "StudyResult", "permutation_summary",
           "PERMUTATION_ALPHA", "WORKER_PRELOAD"]

STUDY_RESOLVED = "study.resolved.json"
STUDY_COPY = "study.yaml"
TIMINGS = "timings.json"
FORMAT = "neuroevo-study"
VERSION = 1

#: one run at a time per (worker) process
_RUN_LOCK = threading.Lock()


def run_folder(out, condition: str, seed: int) -> pathlib.Path:
    return pathlib.Path(out) / "runs" / condition / f"seed_{int(seed)}"


def analysis_file(out, condition: str, seed: int) -> pathlib.Path:
    return pathlib.Path(out) / "analysis" / condition / f"seed_{int(seed)}.json"


def _atomic_json(path: pathlib.Path, obj: Any) -> None:
    from neuroevo.runs.checkpoint import atomic_write_bytes
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, (json.dumps(obj, indent=1, allow_nan=False) + "\n").encode())


@contextlib.contextmanager
def _study_lock(out: pathlib.Path):
    """One writer per study folder (``neuroevo.runs.lock``; each run folder is locked
    by ``start_run``/``resume_run`` themselves where they take the run lock)."""
    from neuroevo.runs.lock import run_lock
    with run_lock(out):
        yield out


# ---------------------------------------------------------------------------
# analysis of one run (the hook to neuroevo.analysis.analyze)
# ---------------------------------------------------------------------------
_KEEP_MUSCLE = ("rho", "rho_null_975", "rho_p", "concordance", "n_pairs", "pulse_share",
                "rate_Hz", "duty", "min_c0_ratio", "time_below_0p9_s", "switches_per_s",
                "substitutions_per_s", "force_cv", "force_mean_N", "recruited", "threshold_N",
                "threshold_fraction", "unit_types")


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
    from neuroevo.runs.mcap_json import restore_nonfinite
    path = runlog.runlog_path(run_dir)
    if not path.is_file():
        return None, []
    try:
        from mcap.reader import make_reader
        best0, recs = None, []
        with open(path, "rb") as fh:
            for _s, ch, msg in make_reader(fh).iter_messages(    # file order: no heap;
                    topics=[runlog.TOPIC_BEST, "/generation/recruitment"],  # sorted below
                    log_time_order=False):
                if ch.topic == runlog.TOPIC_BEST:
                    if best0 is None:
                        best0 = restore_nonfinite(json.loads(msg.data))
                else:
                    recs.append(restore_nonfinite(json.loads(msg.data)))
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
    only), or None when it lacks the probe the study measures on."""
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
    or on the task without one): ``{"generation": [...], "muscle1": [...], "muscle2": [...]}``."""
    gens, rho = [], {"muscle1": [], "muscle2": []}
    for rec in records:
        part = rec.get("probe") if probe is not None else rec.get("task")
        gens.append(int(rec["generation"]))
        for m in rho:
            v = part.get(m, {}).get("rho") if isinstance(part, dict) else None
            rho[m].append(v if isinstance(v, (int, float)) else None)
    return {"generation": gens, **rho} if gens else None


def default_analyzer(run_dir, probe: Optional[str], permutations: int = 0) -> Optional[dict]:
    """``{"final", "gen0", "series"}`` of a finished run folder.

    ``final``: ``neuroevo.analysis.analyze.analyze_genome`` of the run's best genome
    (the newest checkpoint's hall-of-fame best, on the task episodes of the generation
    that first logged it, with its index: what ``analyze_run(run_dir)`` measures) on
    ``probe`` (None: on the run's own task episodes only), trimmed (:func:`_trim`);
    ``permutations`` K > 0 adds Dideriksen et al.'s test (``analyze_genome(...,
    permutations=K, seed=the run's seed)``: the K reassigned genomes evaluated as one
    population; :func:`permutation_summary`).
    ``gen0``: generation 0's best, from the run log's recruitment record of generation
    0 (the same metrics, computed during the run: ``neuroevo.analysis.genlog``), or
    analysed here when the log has none.  ``series``: rho of every generation's best
    (:func:`_series`)."""
    from neuroevo.analysis.analyze import analyze_genome
    import numpy as np
    from neuroevo.runs import checkpoint as ck
    from neuroevo.runs import runlog
    from neuroevo.runs.run import load_run_config
    run_dir = pathlib.Path(run_dir)
    cfg = load_run_config(run_dir)
    meta, arrays, _ = ck.load_latest(run_dir)
    best = np.asarray(arrays["hof_genes"][0], dtype=np.float64)
    sha = runlog.genes_sha256(best)
    best0, records = _log_records(run_dir)
    gen, index = int(meta["generation"]), 0
    for r in records:                       # where the run log first logged the best
        if r.get("genes_sha256") == sha:
            gen, index = int(r["generation"]), int(r.get("index", 0))
            break
    final = _trim(analyze_genome(cfg, best, probe=probe, generation=gen, index=index,
                                 permutations=int(permutations), seed=int(cfg.seed),
                                 source={"source": "checkpoint"}))
    rec0 = next((r for r in records if int(r["generation"]) == 0), None)
    gen0 = _from_record(rec0, probe) if rec0 is not None else None
    if gen0 is None and best0 is not None and "genes" in best0:
        gen0 = _trim(analyze_genome(cfg, np.asarray(best0["genes"], dtype=np.float64),
                                    probe=probe, generation=0, index=int(best0.get("index", 0)),
                                    source={"source": "generation"}))
    return {"final": final, "gen0": gen0, "series": _series(records, probe)}


# ---------------------------------------------------------------------------
# baselines and the random-genome sample (small jobs beside the runs)
# ---------------------------------------------------------------------------
#: random genomes measured on the probe for the generation-0 check, and their seed
RANDOM_SAMPLE = 40
RANDOM_SEED = 20261215


def baseline_job(run_dict: dict, name: str, genes: Optional[list], probe: Optional[str]) -> dict:
    """``{"genes", "analysis"}`` of baseline ``name`` (``neuroevo.analysis.baselines``; or
    the given ``genes`` of a genome file) in the experiment ``run_dict``, on ``probe``."""
    import numpy as np
    from neuroevo.analysis.analyze import analyze_genome
    from neuroevo.config import validate_dict
    cfg = validate_dict(dict(run_dict, backend={"name": "local", "threads": _worker_threads()}),
                        f"baseline {name}")
    if genes is None:
        from neuroevo.analysis.baselines import make_baseline
        g = np.asarray(make_baseline(name, cfg), dtype=np.float64)
    else:
        g = np.asarray(genes, dtype=np.float64)
    with _RUN_LOCK:
        a = analyze_genome(cfg, g, probe=probe, source={"source": "baseline", "name": name})
    return {"genes": g.tolist(), "analysis": _trim(a)}


def random_job(run_dict: dict, probe: Optional[str], k: int = RANDOM_SAMPLE,
               seed: int = RANDOM_SEED) -> dict:
    """``k`` genomes drawn as generation 0 draws them (``encoding.random_genomes``, uniform
    within the gene bounds; numpy Generator seeded with ``seed``), unselected, measured
    on ``probe`` (None: the experiment's own task, generation 0's episodes): their rho
    is the encoding's own and should centre on 0.

    One traced evaluation of all ``k`` (``neuroevo.evaluate(..., trace_individuals=all)``),
    then ``recruitment_metrics`` per genome with the probe's windows, episodes
    aggregated by ``aggregate_episodes``: what ``analyze_genome`` computes for each."""
    import numpy as np
    import neuroevo
    from neuroevo.analysis.analyze import aggregate_episodes, resolve_probe
    from neuroevo.analysis.recruitment import recruitment_metrics, unit_sizes
    from neuroevo.config import resolve_encoding, resolve_plant, validate_dict
    from neuroevo.sim.episode_trace import episode_trace
    from neuroevo.sim.evaluate import task_plant
    threads = _worker_threads()
    cfg = validate_dict(dict(run_dict, backend={"name": "local", "threads": threads}),
                        "random sample")
    plant_params = resolve_plant(cfg)
    enc = resolve_encoding(cfg, plant_params)
    genes = enc.random_genomes(np.random.default_rng(int(seed)), int(k))
    pr = resolve_probe(probe) if probe is not None else None
    if pr is not None:
        task = pr["task"]
        win = [None if w is None else (float(w[0]), float(w[1]))
               for w in (pr["hold_window_s"], pr["threshold_window_s"])]
    else:
        task = cfg.task
        win = [(float(task.settle_s), float(task.duration_s)), None]
    with _RUN_LOCK:
        m = neuroevo.evaluate(genes, enc, task, plant_params, cfg.seed, 0,
                              trace_individuals=list(range(int(k))))
    params = task_plant(task, plant_params)
    c0, fmax = unit_sizes(params)
    recs = []
    for r in range(int(k)):
        tr = m.trace[r]
        per = [recruitment_metrics(episode_trace(tr, e, params=params, dt_s=tr["dt_s"]),
                                   c0_nominal=c0, f_max_N=fmax, hold_window=win[0],
                                   threshold_window=win[1]) for e in range(m.n_episodes)]
        agg = aggregate_episodes(per)
        recs.append(json.loads(json.dumps(
            {mm: {kk: agg[mm][kk] for kk in _KEEP_MUSCLE if kk in agg[mm]}
             for mm in ("muscle1", "muscle2")}, default=_jsonable)))
    return {"k": int(k), "seed": int(seed), "probe": probe, "genomes": recs}


def _timed(fn, *args):
    """``(result, seconds)`` of ``fn(*args)`` (a side job, in this process or a worker)."""
    t0 = time.perf_counter()
    r = fn(*args)
    return r, time.perf_counter() - t0


def _timed_all(calls: list) -> list:
    """``[(result, seconds)]`` of every ``(fn, args)`` of ``calls``, one after another: all
    the side jobs of a study as one task (one worker, one scheduling round trip)."""
    return [_timed(fn, *args) for fn, args in calls]


def run_side_jobs(out, rs: ResolvedStudy) -> float:
    """Run the missing side jobs here, one after another; returns their seconds."""
    total = 0.0
    for fn, args, write in side_jobs(pathlib.Path(out), rs):
        r, dt = _timed(fn, *args)
        write(r)
        total += dt
    return total


def side_jobs(out: pathlib.Path, rs: ResolvedStudy) -> list[tuple]:
    """The small jobs a study still needs: ``[(fn, args, writer)]``; ``writer(result)``
    stores a result in the study folder.  Baselines and the random sample, each once."""
    ref = rs.run_dict(rs.study.reference, rs.study.seeds[0])
    jobs = []
    for name, b in rs.baselines.items():
        target = out / "analysis" / "baselines" / f"{name}.json"
        if target.is_file():
            continue
        genes = None
        if b["kind"] == "file":
            from genomes import io as gio
            genes = [float(x) for x in gio.load_genome(b["ref"]).genes]

        def write(res, name=name, target=target):
            from genomes import io as gio
            from neuroevo.config import resolve_encoding, resolve_plant, validate_dict
            cfg = validate_dict(ref, "baseline")
            gfile = out / "baselines" / f"{name}.json"
            gfile.parent.mkdir(parents=True, exist_ok=True)
            import numpy as np
            gio.save_genome(gfile, resolve_encoding(cfg, resolve_plant(cfg)),
                            np.asarray(res["genes"], dtype=np.float64),
                            metadata={"baseline": name})
            a = res["analysis"]
            _atomic_json(target, {"name": name, "genome": str(gfile.relative_to(out)),
                                  "analysis": a, "cost": a.get("task_cost") if a else None})
        jobs.append((baseline_job, (ref, name, genes, rs.study.probe), write))
    target = out / "analysis" / "random_sample.json"
    if not target.is_file():
        jobs.append((random_job, (ref, rs.study.probe), lambda res, t=target: _atomic_json(t, res)))
    return jobs


# ---------------------------------------------------------------------------
# one run (runs in this process or in a Dask worker)
# ---------------------------------------------------------------------------
def _run_state(run_dir: pathlib.Path, generations: int) -> str:
    from neuroevo.runs import checkpoint as ck
    from neuroevo.runs.run import BEST_GENOME, CONFIG_YAML
    cks = ck.list_checkpoints(run_dir)
    if not cks and not (run_dir / CONFIG_YAML).exists():
        return "absent"
    if cks and cks[-1][0] + 1 >= generations and (run_dir / BEST_GENOME).is_file():
        return "done"
    return "partial"


def _worker_threads() -> Optional[int]:
    try:
        from distributed import get_worker
        return max(1, int(get_worker().state.nthreads))
    except Exception:  # noqa: BLE001 - not in a worker
        return None


def execute_job(job: dict, analyzer: Optional[Callable] = None) -> dict:
    """Run (or resume, or leave alone) one run folder of a study, then analyse it once.

    ``job``: ``{"run_dir", "analysis_file", "config" (resolved experiment dict), "probe",
    "permutations" (optional, 0: off), "condition", "seed", "threads"}``.  Returns
    ``{"condition", "seed", "status" ("ran" | "resumed" | "done"), "run_s", "analysis_s",
    "wall" ([begin, end] epoch seconds of the whole task), "pid"}``."""
    from neuroevo.config import config_hash, validate_dict
    from neuroevo.runs.run import inspect_run, load_run_config, resume_run, start_run
    analyzer = analyzer or default_analyzer
    wall0 = time.time()
    run_dir = pathlib.Path(job["run_dir"])
    threads = job.get("threads")
    if threads is None:
        threads = _worker_threads()
    backend = {"name": "local", "threads": threads}
    d = dict(job["config"], backend=backend, output=None)
    label = f"conditions.{job['condition']}, seed {job['seed']}"
    cfg = validate_dict(d, label)
    with _RUN_LOCK:
        t0 = time.perf_counter()
        state = _run_state(run_dir, cfg.generations)
        if state != "absent" and (run_dir / "config.resolved.yaml").exists():
            there = load_run_config(run_dir)
            if config_hash(there) != config_hash(cfg) or there.generations != cfg.generations:
                raise UserError(f"{run_dir}: holds another experiment than the study's "
                                f"{label} (start the study in a new folder)")
        if state == "absent":
            start_run(cfg, run_dir, progress=False)
            status = "ran"
        elif state == "partial":
            resume_run(run_dir, backend=backend, progress=False)
            status = "resumed"
        else:
            status = "done"
        t1 = time.perf_counter()
        afile = pathlib.Path(job["analysis_file"])
        info = inspect_run(run_dir)
        old = None
        if afile.is_file():
            try:
                old = json.loads(afile.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError):
                old = None
        perms = int(job.get("permutations") or 0)
        if not (old and old.get("best_genome_sha256") == info["best_genome_sha256"]
                and old.get("generation") == info["generation"] and old.get("probe") == job["probe"]
                and int(old.get("permutations") or 0) == perms):
            rec = analyzer(run_dir, job["probe"], **({"permutations": perms} if perms else {}))
            _atomic_json(afile, {
                "condition": job["condition"], "seed": int(job["seed"]),
                "generation": info["generation"], "best_fitness": info["best_fitness"],
                "best_terms": info["best_terms"], "best_genome_sha256": info["best_genome_sha256"],
                "evaluations": info["evaluations"], "probe": job["probe"],
                **({"permutations": perms} if perms else {}),
                "analysis": rec})
        t2 = time.perf_counter()
    return {"condition": job["condition"], "seed": int(job["seed"]), "status": status,
            "run_s": t1 - t0, "analysis_s": t2 - t1, "wall": [wall0, time.time()],
            "pid": os.getpid()}


# ---------------------------------------------------------------------------
# the study folder
# ---------------------------------------------------------------------------
def _write_resolved(out: pathlib.Path, rs: ResolvedStudy, text: Optional[str]) -> str:
    h = study_hash(rs)
    _atomic_json(out / STUDY_RESOLVED, {"format": FORMAT, "version": VERSION, "hash": h,
                                        "resolved": rs.to_dict()})
    if text is not None:
        from neuroevo.runs.checkpoint import atomic_write_bytes
        atomic_write_bytes(out / STUDY_COPY, text.encode("utf-8"))
    return h


def load_resolved(out) -> tuple[ResolvedStudy, str]:
    """The study stored in a study folder, its hash checked; raises UserError."""
    from neuroevo.study.schema import StudyConfig
    out = pathlib.Path(out)
    if not out.is_dir():
        raise UserError(f"{out}: no such study folder")
    p = out / STUDY_RESOLVED
    if not p.is_file():
        raise UserError(f"{out}: not a study folder (no {STUDY_RESOLVED}; start a study with "
                        "`neuroevo study run STUDY.yaml --out DIR`)")
    try:
        meta = json.loads(p.read_text(encoding="utf-8"))
        if meta.get("format") != FORMAT:
            raise ValueError(f"format {meta.get('format')!r}")
        r = meta["resolved"]
        rs = ResolvedStudy(StudyConfig.model_validate(r["study"]),
                           pathlib.Path(r["study_file"]) if r.get("study_file") else None,
                           pathlib.Path(r["base_file"]) if r.get("base_file") else None,
                           r["experiments"], r.get("baselines", {}), r.get("base_data"))
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
        raise UserError(f"{p}: not a readable study record ({exc})") from None
    if study_hash(rs) != meta.get("hash"):
        raise UserError(f"{p}: its contents do not match its recorded hash (edited by hand?); "
                        "refusing to resume")
    return rs, meta["hash"]


def _study_diff(a: dict, b: dict, prefix: str = "") -> list[str]:
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a:
                out.append(f"{prefix}{k}: (absent) -> {json.dumps(b[k])}")
            elif k not in b:
                out.append(f"{prefix}{k}: {json.dumps(a[k])} -> (absent)")
            else:
                out.extend(_study_diff(a[k], b[k], f"{prefix}{k}."))
    elif a != b:
        out.append(f"{prefix[:-1]}: {json.dumps(a)} -> {json.dumps(b)}")
    return out


def _check_unchanged(rs: ResolvedStudy, h: str, warn: Callable[[str], None]) -> None:
    """Refuse when the study file the study was started from, or its base experiment file,
    now says something else (naming what).  When both files are as they were but the
    resolved experiments differ (the code's defaults changed, e.g. a new key), warn and
    go on with the stored experiments: each run folder checks its own checkpoint."""
    if rs.path is None or not rs.path.is_file():
        warn(f"warning: the study file {rs.path} is gone; resuming the stored study")
        return
    try:
        now = load_study(rs.path)
    except UserError as exc:
        raise UserError(f"study resume refused: the study file {rs.path} changed and no longer "
                        f"validates ({exc})") from None
    if study_hash(now) == h:
        return
    old, new = rs.to_dict(), now.to_dict()
    skip = ("name", "description")
    mine = _study_diff({k: v for k, v in old["study"].items() if k not in skip},
                       {k: v for k, v in new["study"].items() if k not in skip})
    if old.get("base_data") is not None:
        mine += [f"base {c}" for c in _study_diff(old["base_data"], new["base_data"] or {})]
    mine += [f"baselines.{n}: the genome file changed" for n in old["baselines"]
             if n in new["baselines"] and old["baselines"][n].get("sha256")
             != new["baselines"][n].get("sha256")]
    if mine:
        raise UserError(f"study resume refused: the study file {rs.path} changed since the study "
                        f"started: " + "; ".join(mine[:3])
                        + (f"; and {len(mine) - 3} more" if len(mine) > 3 else "")
                        + " (start the changed study in a new --out folder)")
    changed = _study_diff(old["experiments"], new["experiments"]) or ["(hash differs)"]
    warn(f"warning: the study file is unchanged but its experiments now resolve differently "
         f"(new code defaults?): {'; '.join(changed[:2])}"
         + (f"; and {len(changed) - 2} more" if len(changed) > 2 else "")
         + "; resuming the stored experiments")


def _jobs(out: pathlib.Path, rs: ResolvedStudy, threads: Optional[int]) -> list[dict]:
    jobs = []
    for seed in rs.study.seeds:                 # seed-major: every condition advances together
        for c in rs.conditions:
            d = rs.run_dict(c, seed)
            jobs.append({"run_dir": str(run_folder(out, c, seed).resolve()),
                         "analysis_file": str(analysis_file(out, c, seed).resolve()),
                         "config": d, "probe": rs.study.probe,
                         "permutations": int(rs.study.permutations), "condition": c,
                         "seed": int(seed), "threads": threads})
    return jobs


class StudyResult:
    """What :func:`run_study` / :func:`resume_study` leave: the folder, report and timings."""

    def __init__(self, out: pathlib.Path, report: Optional[dict], timings: dict):
        self.out, self.report, self.timings = out, report, timings


def _progress(total: int, initial: int, enabled: Optional[bool]):
    from tqdm import tqdm
    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, initial=initial, disable=not enabled, unit="run",
                dynamic_ncols=True, file=sys.stderr, desc="study")


def _run_local(jobs, bar, analyzer, side, out, rs) -> tuple[list[dict], float]:
    res = []
    for job in jobs:
        r = execute_job(job, analyzer)
        res.append(r)
        bar.set_postfix_str(f"{r['condition']} seed {r['seed']}: {r['status']}")
        bar.update(1)
    side_s = run_side_jobs(out, rs) if side else 0.0
    return res, side_s


#: the forkserver's preload: the modules every study worker needs, imported once there
#: (``neuroevo.study.worker_preload``) instead of in each worker on its first task
WORKER_PRELOAD = ("neuroevo.study.worker_preload",)


def _start_forkserver() -> None:
    """Start the forkserver of :func:`_local_cluster` now, if it is not running: it imports
    :data:`WORKER_PRELOAD` in its own process (about 1.5 s) while this one validates the
    study, instead of after.  Idempotent; the server ends with this process."""
    import multiprocessing
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return                                  # (not on Windows: spawned workers there)
    from multiprocessing import forkserver
    multiprocessing.get_context("forkserver").set_forkserver_preload(list(WORKER_PRELOAD))
    forkserver.ensure_running()


def _local_cluster(n: int):
    """A ``LocalCluster`` of ``n`` single-threaded worker processes, forked from a
    forkserver that has imported :data:`WORKER_PRELOAD` once (a spawned worker imports
    everything itself, about 2 s each on its first task).  The forkserver process is clean
    (it runs no thread and no kernel), so forking from it is safe; it serves every
    cluster this process starts.  Results do not depend on it (each run is
    deterministic in its seed)."""
    import logging
    import multiprocessing
    import dask
    from distributed import LocalCluster
    from distributed import utils as dutils
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=logging.CRITICAL)
    ctx = multiprocessing.get_context("forkserver")
    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        dutils.get_mp_context()                 # distributed's own preload list, set once ...
        ctx.set_forkserver_preload(list(WORKER_PRELOAD))    # ... replaced by ours
        _start_forkserver()                     # (a no-op when run_study started it)
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=logging.CRITICAL)


def _report_on(client, out: pathlib.Path) -> dict:
    """The report written by two tasks at once on the cluster's (idle, warm) workers: the
    statistics and files (``write_report(out, plots=False)``) and the plots
    (``neuroevo.study.report.write_plots``); the same files as ``write_report(out)``."""
    from neuroevo.study.report import write_plots, write_report
    files = client.submit(write_report, str(out), False, pure=False,
                          key=f"study-report-{uuid.uuid4().hex[:8]}")
    plots = client.submit(write_plots, str(out), pure=False,
                          key=f"study-plots-{uuid.uuid4().hex[:8]}")
    rep = files.result()
    plots.result()
    return rep


def _run_dask(jobs, bar, dask: dict, analyzer, side, out, rs
              ) -> tuple[list[dict], float, float, Optional[tuple[dict, float]]]:
    """``(results, cluster start s, side jobs s, (report, report s) or None)``: with
    ``side`` and a cluster of its own, the report is written on its workers."""
    from distributed import Client, as_completed
    t0 = time.perf_counter()
    cluster = None
    sched = dask.get("scheduler")
    if sched:
        try:
            client = Client(sched, timeout=dask.get("connect_timeout", 5.0), set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise UserError(f"--scheduler: cannot reach the Dask scheduler at {sched} "
                            f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
                            ) from None
    else:
        n = int(dask.get("workers") or max(1, os.cpu_count() or 1))
        if n < 1:
            raise UserError(f"--workers: expected an integer >= 1, got {n}")
        cluster = _local_cluster(n)
        client = Client(cluster, set_as_default=False)
    start_s = time.perf_counter() - t0
    res = []
    side_s = 0.0
    try:
        futs = [client.submit(execute_job, job, analyzer, pure=False, retries=1,
                              key=f"study-{job['condition']}-seed{job['seed']}-{uuid.uuid4().hex[:8]}")
                for job in jobs]
        # the side jobs (baselines, random sample) as one task, submitted after the runs
        # and of lower priority: a worker takes it when no run is left to start, i.e. in
        # the tail of the study, while the other workers finish their last runs (with one
        # worker: after the runs)
        sj = side_jobs(out, rs) if side else []
        sfut = (client.submit(_timed_all, [(fn, args) for fn, args, _w in sj], pure=False,
                              retries=1, priority=-1, key=f"study-side-{uuid.uuid4().hex[:8]}")
                if sj else None)
        try:
            for fut in as_completed(([sfut] if sfut is not None else []) + futs,
                                    loop=client.loop):
                if fut is sfut:
                    for (r, dt), (_fn, _a, write) in zip(fut.result(), sj):
                        write(r)
                        side_s += dt
                    continue
                r = fut.result()
                res.append(r)
                bar.set_postfix_str(f"{r['condition']} seed {r['seed']}: {r['status']}")
                bar.update(1)
        finally:
            for f in ([sfut] if sfut is not None else []) + futs:
                f.cancel()
        report = None
        if side and cluster is not None:    # workers on this machine, the folder theirs too
            t1 = time.perf_counter()
            rep = _report_on(client, out)
            report = (rep, time.perf_counter() - t1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return res, start_s, side_s, report


def _execute(out: pathlib.Path, rs: ResolvedStudy, command: str, t_start: float, *,
             dask: Optional[dict], threads: Optional[int], progress: Optional[bool],
             analyzer: Optional[Callable], report: bool) -> StudyResult:
    jobs = _jobs(out, rs, None if dask else threads)
    from neuroevo.runs.run import BEST_GENOME
    done0 = sum(1 for j in jobs if pathlib.Path(j["analysis_file"]).is_file()
                and (pathlib.Path(j["run_dir"]) / BEST_GENOME).is_file())
    bar = _progress(len(jobs), 0, progress)
    t_setup = time.perf_counter() - t_start
    t0 = time.perf_counter()
    start_s = 0.0
    done_report = None
    try:
        if dask:
            results, start_s, side_s, done_report = _run_dask(jobs, bar, dask, analyzer, report,
                                                              out, rs)
        else:
            results, side_s = _run_local(jobs, bar, analyzer, report, out, rs)
    finally:
        bar.close()
    t_runs = time.perf_counter() - t0
    rep = None
    t_report = 0.0
    if done_report is not None:             # written on the Dask workers (_report_on)
        rep, t_report = done_report
        t_runs -= t_report
    elif report:
        t1 = time.perf_counter()
        from neuroevo.study.report import write_report
        rep = write_report(out)
        t_report = time.perf_counter() - t1
    total = time.perf_counter() - t_start
    run_s = sum(r["run_s"] for r in results)
    ana_s = sum(r["analysis_s"] for r in results)
    workers = (dask.get("workers") or 1) if dask else 1
    # outside the runs: set-up, cluster start, the analysis of each run, the side jobs
    # (baselines, random sample; work on the workers counted per worker) and the report
    outside = t_setup + start_s + (ana_s + side_s) / max(1, workers) + t_report
    wall_start = time.time() - total
    started = time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(wall_start))
    timing = {"command": command, "started": started,
              "total_s": total, "setup_s": t_setup, "cluster_start_s": start_s,
              "runs_span_s": t_runs, "runs_sum_s": run_s, "analysis_sum_s": ana_s,
              "side_jobs_s": side_s, "report_s": t_report, "workers": workers, "n_runs": len(jobs),
              "already_done": done0, "outside_s": outside,
              "outside_share": outside / total if total > 0 else None,
              "runs": {f"{r['condition']}/seed_{r['seed']}": {
                  "status": r["status"], "run_s": r["run_s"], "analysis_s": r["analysis_s"],
                  # when the task began and ended, from the study's start, and where
                  "span_s": [w[0] - wall_start, w[1] - wall_start] if (w := r.get("wall")) else None,
                  "process": r.get("pid")}
                  for r in results}}
    tpath = out / TIMINGS
    hist = []
    if tpath.is_file():
        try:
            hist = json.loads(tpath.read_text(encoding="utf-8")).get("invocations", [])
        except (OSError, json.JSONDecodeError, AttributeError):
            hist = []
    _atomic_json(tpath, {"invocations": hist + [timing]})
    return StudyResult(out, rep, timing)


def run_study(study_path, out, *, dask: Optional[dict] = None, threads: Optional[int] = None,
              progress: Optional[bool] = None, analyzer: Optional[Callable] = None,
              report: bool = True) -> StudyResult:
    """Validate ``study_path``, then run every (condition, seed) into ``out`` (module docstring).

    ``dask``: None (local, one run after another), ``{"workers": N}`` or
    ``{"scheduler": "tcp://HOST:PORT"}``.  ``threads``: numba threads of each
    local run (None: all cores).  ``analyzer(run_dir, probe[, permutations=K]) -> dict | None``
    replaces :func:`default_analyzer` (tests)."""
    t_start = time.perf_counter()
    if dask and not dask.get("scheduler"):
        _start_forkserver()                 # the workers' imports, beside the validation
    rs = load_study(study_path)             # every condition validated here, before any run
    for c in rs.conditions:                 # and every (condition, seed) config
        for s in rs.study.seeds[:1]:
            rs.run_config(c, s)
    out = pathlib.Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a folder")
    if (out / STUDY_RESOLVED).exists():
        raise UserError(f"{out}: already holds a study (continue it with `neuroevo study resume "
                        f"{out}`, or choose another --out)")
    if out.is_dir() and any(p.name != ".neuroevo.lock" for p in out.iterdir()):
        raise UserError(f"{out}: exists and is not empty (choose a new --out folder)")
    out.mkdir(parents=True, exist_ok=True)
    with _study_lock(out):
        _write_resolved(out, rs, pathlib.Path(study_path).read_text(encoding="utf-8"))
        return _execute(out, rs, "run", t_start, dask=dask, threads=threads, progress=progress,
                        analyzer=analyzer, report=report)


def resume_study(out, *, dask: Optional[dict] = None, threads: Optional[int] = None,
                 progress: Optional[bool] = None, analyzer: Optional[Callable] = None,
                 report: bool = True, warn: Optional[Callable[[str], None]] = None) -> StudyResult:
    """Finish what is missing in the study folder ``out`` (same bits as an uninterrupted study)."""
    t_start = time.perf_counter()
    if dask and not dask.get("scheduler"):
        _start_forkserver()
    warn = warn or (lambda m: print(m, file=sys.stderr, flush=True))
    out = pathlib.Path(out)
    rs, h = load_resolved(out)
    _check_unchanged(rs, h, warn)
    with _study_lock(out):
        return _execute(out, rs, "resume", t_start, dask=dask, threads=threads,
                        progress=progress, analyzer=analyzer, report=report)
