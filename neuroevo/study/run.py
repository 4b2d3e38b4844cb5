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
    study.json, study.csv, study.md, plots/   the report (``neuroevo.study.report``;
                            with a ``predictions`` block, its verdicts)
    champions/<condition>-s<seed>.json, conditions/<condition>.yaml   each run's champion
                            and each condition's config (``neuroevo.study.results``):
                            ``neuroevo study replay`` needs nothing else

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
import time
import uuid
from typing import Callable, Optional

from neuroevo.errors import UserError
from neuroevo.study.common import (  # noqa: F401 (WORKER_PRELOAD re-exported)
    _RUN_LOCK, WORKER_PRELOAD, _atomic_json, _worker_threads,
    start_forkserver as _start_forkserver,
)
from neuroevo.study.analysis import (  # noqa: F401 (re-exported: the per-run analysis)
    PERMUTATION_ALPHA, _trim, default_analyzer, permutation_summary,
)
from neuroevo.study.folder import (  # noqa: F401 (re-exported: the study folder's layout)
    FORMAT, STUDY_RESOLVED, VERSION, analysis_file, load_resolved, run_folder,
)
from neuroevo.study.schema import ResolvedStudy, load_study, study_hash
from neuroevo.study.side_jobs import (  # noqa: F401 (re-exported: baselines, random sample)
    RANDOM_SAMPLE, RANDOM_SEED, _timed, _timed_all, baseline_job, random_job, run_side_jobs,
    side_jobs,
)

__all__ = ["run_study", "resume_study", "execute_job", "default_analyzer", "load_resolved",
           "run_folder", "analysis_file", "STUDY_RESOLVED", "StudyResult", "permutation_summary",
           "PERMUTATION_ALPHA", "WORKER_PRELOAD"]

STUDY_COPY = "study.yaml"
TIMINGS = "timings.json"



@contextlib.contextmanager
def _study_lock(out: pathlib.Path):
    """One writer per study folder (``neuroevo.runs.lock``; each run folder is locked
    by ``start_run``/``resume_run`` themselves where they take the run lock)."""
    from neuroevo.runs.lock import run_lock
    with run_lock(out):
        yield out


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


def analyse_job(job: dict, cfg, analyzer: Optional[Callable] = None,
                records: Optional[list] = None) -> None:
    """Write ``job["analysis_file"]`` for the finished run ``job["run_dir"]`` (``cfg``: its
    validated ``ExperimentConfig``), unless the file already holds the analysis of the
    run's current best on the job's probe and permutations.  The newest checkpoint is
    loaded once, for the summary and for :func:`default_analyzer`; ``records``: the
    run's recruitment messages as it logged them (``RunResult.recruitment`` of a run
    made in this task), given to :func:`default_analyzer` in place of the run log's."""
    from neuroevo.runs.checkpoint import load_latest
    from neuroevo.runs.run import inspect_run
    analyzer = analyzer or default_analyzer
    run_dir = pathlib.Path(job["run_dir"])
    afile = pathlib.Path(job["analysis_file"])
    latest = load_latest(run_dir)
    info = inspect_run(run_dir, latest=latest)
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
        kw = {"permutations": perms} if perms else {}
        if analyzer is default_analyzer:    # what this task has loaded already
            kw.update(cfg=cfg, latest=latest, records=records)
        rec = analyzer(run_dir, job["probe"], **kw)
        _atomic_json(afile, {
            "condition": job["condition"], "seed": int(job["seed"]),
            "generation": info["generation"], "best_fitness": info["best_fitness"],
            "best_terms": info["best_terms"], "best_genome_sha256": info["best_genome_sha256"],
            "evaluations": info["evaluations"], "probe": job["probe"],
            **({"permutations": perms} if perms else {}),
            "analysis": rec})


def execute_job(job: dict, analyzer: Optional[Callable] = None) -> dict:
    """Run (or resume, or leave alone) one run folder of a study, then analyse it once.

    ``job``: ``{"run_dir", "analysis_file", "config" (resolved experiment dict), "probe",
    "permutations" (optional, 0: off), "condition", "seed", "threads"}``.  Returns
    ``{"condition", "seed", "status" ("ran" | "resumed" | "done"), "run_s", "analysis_s",
    "wall" ([begin, end] epoch seconds of the whole task), "pid"}``."""
    from neuroevo.config import config_hash, validate_dict
    from neuroevo.runs.run import load_run_config, resume_run, start_run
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
        records = None
        if state == "absent":
            records = start_run(cfg, run_dir, progress=False, keep_recruitment=True).recruitment
            status = "ran"
        elif state == "partial":
            resume_run(run_dir, backend=backend, progress=False)
            status = "resumed"
        else:
            status = "done"
        t1 = time.perf_counter()
        analyse_job(job, cfg, analyzer, records)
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


def _check_unchanged(rs: ResolvedStudy, h: str, warn: Callable[[str], None]) -> None:
    """Refuse when the study file the study was started from, or its base experiment file,
    now says something else (naming what).  When both files are as they were but the
    resolved experiments differ (the code's defaults changed, e.g. a new key), warn and
    go on with the stored experiments: each run folder checks its own checkpoint."""
    from neuroevo.runs.compat import json_diff
    if rs.path is None or not rs.path.is_file():
        warn(f"warning: the study file {rs.path} is gone; resuming the stored study")
        return
    try:
        now = load_study(rs.path)
    except UserError as exc:
        raise UserError(f"study resume refused: the study file {rs.path} changed and no longer "
                        f"validates ({exc})") from None
    if now.study.predictions != rs.study.predictions:
        warn("warning: the study file's predictions block differs from the one the study "
             "started with; the report keeps the registered (stored) block")
    if study_hash(now) == h:
        return
    old, new = rs.to_dict(), now.to_dict()
    skip = ("name", "description", "predictions")     # predictions: warned above
    mine = json_diff({k: v for k, v in old["study"].items() if k not in skip},
                     {k: v for k, v in new["study"].items() if k not in skip})
    if old.get("base_data") is not None:
        mine += [f"base {c}" for c in json_diff(old["base_data"], new["base_data"] or {})]
    mine += [f"baselines.{n}: the genome file changed" for n in old["baselines"]
             if n in new["baselines"] and old["baselines"][n].get("sha256")
             != new["baselines"][n].get("sha256")]
    if mine:
        raise UserError(f"study resume refused: the study file {rs.path} changed since the study "
                        f"started: " + "; ".join(mine[:3])
                        + (f"; and {len(mine) - 3} more" if len(mine) > 3 else "")
                        + " (start the changed study in a new --out folder)")
    changed = json_diff(old["experiments"], new["experiments"]) or ["(hash differs)"]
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
    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        dutils.get_mp_context()                 # distributed's own preload list, set once ...
        _start_forkserver()                     # ... replaced by ours (and the server started,
                                                # unless the CLI or run_study did already)
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=logging.CRITICAL)


def _report_on(client, out: pathlib.Path) -> dict:
    """The report written by two tasks at once on the cluster's idle workers: the
    statistics and files (``write_report(out, plots=False)``, importing scipy.stats) and
    the plots (``neuroevo.study.plots.write_plots``, importing matplotlib); the same files
    as ``write_report(out)``."""
    from neuroevo.study.plots import write_plots
    from neuroevo.study.report import write_report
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
            raise UserError(f"scheduler: cannot reach the Dask scheduler at {sched} "
                            f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
                            ) from None
    else:
        n = int(dask.get("workers") or max(1, os.cpu_count() or 1))
        if n < 1:
            raise UserError(f"workers: expected an integer >= 1, got {n}")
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
              report: bool = True, before_s: float = 0.0) -> StudyResult:
    """Validate ``study_path``, then run every (condition, seed) into ``out`` (module docstring).

    ``dask``: None (local, one run after another), ``{"workers": N}`` or
    ``{"scheduler": "tcp://HOST:PORT"}``.  ``threads``: numba threads of each
    local run (None: all cores).  ``analyzer(run_dir, probe[, permutations=K]) -> dict | None``
    replaces :func:`default_analyzer` (tests).  ``before_s``: seconds this process spent
    on the study before the call (the CLI: since the process started), counted in the
    study's time and its set-up."""
    t_start = time.perf_counter() - before_s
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
                 report: bool = True, warn: Optional[Callable[[str], None]] = None,
                 before_s: float = 0.0) -> StudyResult:
    """Finish what is missing in the study folder ``out`` (same bits as an uninterrupted
    study); ``before_s`` as for :func:`run_study`."""
    t_start = time.perf_counter() - before_s
    if dask and not dask.get("scheduler"):
        _start_forkserver()
    warn = warn or (lambda m: print(m, file=sys.stderr, flush=True))
    out = pathlib.Path(out)
    rs, h = load_resolved(out)
    _check_unchanged(rs, h, warn)
    with _study_lock(out):
        return _execute(out, rs, "resume", t_start, dask=dask, threads=threads,
                        progress=progress, analyzer=analyzer, report=report)
