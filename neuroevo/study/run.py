"""Running a study: every (condition, seed) an ordinary run folder, then the report.

A study folder ``DIR``::

    study.resolved.json     the resolved study (every condition's resolved experiment,
                            seeds, probe, baselines) and its hash (``schema.study_hash``)
    study.yaml              a copy of the study file as given
    runs/<condition>/seed_<s>/   ordinary run folders (``neuroevo resume`` continues one)
    analysis/<condition>/seed_<s>.json   the run's final best cost and its recruitment
                            metrics on the probe (final best and generation 0's best)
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
  threaded worker processes; ``dask={"scheduler": ADDR}`` connects to one):
  one task per run, each run local inside its worker with that worker's
  threads; a worker runs one run at a time (a process-wide lock).  A worker
  that dies mid-run: the scheduler sends the task again and it resumes the
  run folder from its newest checkpoint.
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
           "run_folder", "analysis_file", "STUDY_RESOLVED", "StudyResult"]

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
    try:
        from neuroevo.runs.lock import run_lock
    except ImportError:  # pragma: no cover - HOOK: the run-folder lock has not landed
        yield out
        return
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
    return json.loads(json.dumps(out, default=_jsonable))


def _jsonable(x):
    import numpy as np
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def default_analyzer(run_dir, probe: Optional[str]) -> Optional[dict]:
    """``{"final": ..., "gen0": ...}``: ``neuroevo.analysis.analyze.analyze_run`` of the run's
    best genome and of generation 0's best on ``probe`` (None: on the run's own task
    episodes), trimmed (:func:`_trim`); None while that module is absent."""
    try:
        from neuroevo.analysis.analyze import analyze_run
    except ImportError:  # HOOK: analyze has not landed: costs only, no recruitment figures
        return None
    final = analyze_run(run_dir, probe=probe)
    gen0 = analyze_run(run_dir, generation=0, probe=probe)
    return {"final": _trim(final), "gen0": _trim(gen0)}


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
    "condition", "seed", "threads"}``.  Returns ``{"condition", "seed", "status"
    ("ran" | "resumed" | "done"), "run_s", "analysis_s"}``."""
    from neuroevo.config import config_hash, validate_dict
    from neuroevo.runs.run import inspect_run, load_run_config, resume_run, start_run
    analyzer = analyzer or default_analyzer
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
        if not (old and old.get("best_genome_sha256") == info["best_genome_sha256"]
                and old.get("generation") == info["generation"] and old.get("probe") == job["probe"]):
            rec = analyzer(run_dir, job["probe"])
            _atomic_json(afile, {
                "condition": job["condition"], "seed": int(job["seed"]),
                "generation": info["generation"], "best_fitness": info["best_fitness"],
                "best_terms": info["best_terms"], "best_genome_sha256": info["best_genome_sha256"],
                "evaluations": info["evaluations"], "probe": job["probe"],
                "analysis": rec})
        t2 = time.perf_counter()
    return {"condition": job["condition"], "seed": int(job["seed"]), "status": status,
            "run_s": t1 - t0, "analysis_s": t2 - t1}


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
                           r["experiments"], r.get("baselines", {}))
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
    """Refuse when the study file the study was started from now says something else."""
    if rs.path is None or not rs.path.is_file():
        warn(f"warning: the study file {rs.path} is gone; resuming the stored study")
        return
    try:
        now = load_study(rs.path)
    except UserError as exc:
        raise UserError(f"study resume refused: the study file {rs.path} changed and no longer "
                        f"validates ({exc})") from None
    if study_hash(now) != h:
        old, new = rs.to_dict(), now.to_dict()
        changed = [c for c in _study_diff(
            {"study": {k: v for k, v in old["study"].items() if k not in ("name", "description")},
             "experiments": old["experiments"]},
            {"study": {k: v for k, v in new["study"].items() if k not in ("name", "description")},
             "experiments": new["experiments"]})] or ["(hash differs)"]
        raise UserError(f"study resume refused: the study file {rs.path} changed since the study "
                        f"started: " + "; ".join(changed[:3])
                        + (f"; and {len(changed) - 3} more" if len(changed) > 3 else "")
                        + " (start the changed study in a new --out folder)")


def _jobs(out: pathlib.Path, rs: ResolvedStudy, threads: Optional[int]) -> list[dict]:
    jobs = []
    for seed in rs.study.seeds:                 # seed-major: every condition advances together
        for c in rs.conditions:
            d = rs.run_dict(c, seed)
            jobs.append({"run_dir": str(run_folder(out, c, seed).resolve()),
                         "analysis_file": str(analysis_file(out, c, seed).resolve()),
                         "config": d, "probe": rs.study.probe, "condition": c,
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


def _run_local(jobs, bar, analyzer) -> list[dict]:
    res = []
    for job in jobs:
        r = execute_job(job, analyzer)
        res.append(r)
        bar.set_postfix_str(f"{r['condition']} seed {r['seed']}: {r['status']}")
        bar.update(1)
    return res


def _run_dask(jobs, bar, dask: dict, analyzer) -> tuple[list[dict], float]:
    import logging
    from distributed import Client, LocalCluster, as_completed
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
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
        client = Client(cluster, set_as_default=False)
    start_s = time.perf_counter() - t0
    res = []
    try:
        futs = [client.submit(execute_job, job, analyzer, pure=False, retries=1,
                              key=f"study-{job['condition']}-seed{job['seed']}-{uuid.uuid4().hex[:8]}")
                for job in jobs]
        try:
            for fut in as_completed(futs, loop=client.loop):
                r = fut.result()
                res.append(r)
                bar.set_postfix_str(f"{r['condition']} seed {r['seed']}: {r['status']}")
                bar.update(1)
        finally:
            for f in futs:
                f.cancel()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return res, start_s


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
    try:
        if dask:
            results, start_s = _run_dask(jobs, bar, dask, analyzer)
        else:
            results = _run_local(jobs, bar, analyzer)
    finally:
        bar.close()
    t_runs = time.perf_counter() - t0
    t1 = time.perf_counter()
    rep = None
    if report:
        from neuroevo.study.report import analyse_baselines, write_report
        analyse_baselines(out, rs)
        rep = write_report(out)
    t_report = time.perf_counter() - t1
    total = time.perf_counter() - t_start
    run_s = sum(r["run_s"] for r in results)
    ana_s = sum(r["analysis_s"] for r in results)
    workers = (dask.get("workers") or 1) if dask else 1
    # outside the runs: set-up, cluster start, the runs span not spent in a run
    # (idle workers at the tail are not counted: they are the runs' own imbalance),
    # analysis, baselines and report
    outside = t_setup + start_s + ana_s / max(1, workers) + t_report
    timing = {"command": command, "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
              "total_s": total, "setup_s": t_setup, "cluster_start_s": start_s,
              "runs_span_s": t_runs, "runs_sum_s": run_s, "analysis_sum_s": ana_s,
              "report_s": t_report, "workers": workers, "n_runs": len(jobs),
              "already_done": done0, "outside_s": outside,
              "outside_share": outside / total if total > 0 else None,
              "runs": {f"{r['condition']}/seed_{r['seed']}": {
                  "status": r["status"], "run_s": r["run_s"], "analysis_s": r["analysis_s"]}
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
    local run (None: all cores).  ``analyzer(run_dir, probe) -> dict | None``
    replaces :func:`default_analyzer` (tests)."""
    t_start = time.perf_counter()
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
    warn = warn or (lambda m: print(m, file=sys.stderr, flush=True))
    out = pathlib.Path(out)
    rs, h = load_resolved(out)
    _check_unchanged(rs, h, warn)
    with _study_lock(out):
        return _execute(out, rs, "resume", t_start, dask=dask, threads=threads,
                        progress=progress, analyzer=analyzer, report=report)
