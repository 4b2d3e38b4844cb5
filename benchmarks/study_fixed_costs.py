"""Benchmark: the work a study does outside its runs, measured on a finished study.

Nothing is evolved: the parts of ``neuroevo study run STUDY --backend dask
--workers N`` that are not the runs are done as the study does them, on the
runs of a finished study folder (``--done``, read only; its runs must be
those of ``STUDY``), and timed:

- ``setup_s``: validating the study file (every condition) and making the
  jobs, with the forkserver of the workers started first (as ``run_study``);
- ``cluster_start_s``: the ``LocalCluster`` of N single-threaded workers;
- ``analysis_sum_s``: each run's analysis (``neuroevo.study.run.analyse_job``, into
  a temporary folder), one task per run on the workers.  It reads each run's
  recruitment records from its log (about 50 ms a 500-generation run), which a
  study does not: there the run made in the same task hands them over
  (``RunResult.recruitment``), so this part is an upper bound;
- ``side_jobs_s``: the baselines and the random-genome sample, one task;
- ``report_s``: the report, written on the workers
  (``neuroevo.study.run._report_on``) into a copy of the folder's analysis.

``outside_s = setup + cluster start + (analysis + side jobs) / N + report``,
the definition of ``neuroevo.study.run._execute``; divided by a study's wall
time it is the share the issue bounds (<= 2 %).  The last line is one JSON
object.

    .venv/bin/python benchmarks/study_fixed_costs.py experiments/studies/recruitment.yaml \\
        --done /work/study_out
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import sys
import tempfile
import time

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]


def _analyse(job: dict) -> float:
    """Seconds of ``neuroevo.study.run.analyse_job`` on one finished run (what a study's
    task does after its run: the config is validated before, as there)."""
    import time as _t
    from neuroevo.config import validate_dict
    from neuroevo.study.run import analyse_job
    cfg = validate_dict(dict(job["config"], backend={"name": "local", "threads": 1}, output=None),
                        job["condition"])
    t = _t.perf_counter()
    analyse_job(job, cfg)
    return _t.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", help="the study file")
    ap.add_argument("--done", required=True, metavar="DIR", help="a finished folder of that study")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    from neuroevo.study import run as R
    R._start_forkserver()
    from neuroevo.study.schema import load_study
    rs = load_study(a.study)
    for c in rs.conditions:
        rs.run_config(c, rs.study.seeds[0])
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="study_fixed_"))
    jobs = R._jobs(tmp, rs, None)
    setup = time.perf_counter() - t0
    done = pathlib.Path(a.done)
    for j in jobs:
        if not (R.run_folder(done, j["condition"], j["seed"]) / "best_genome.json").is_file():
            raise SystemExit(f"{done}: run {j['condition']}/seed_{j['seed']} is not finished")
    print(f"study_fixed_costs: {len(jobs)} runs of {a.study} in {done}; {a.workers} workers; "
          f"{os.cpu_count()} cores; load {os.getloadavg()[0]:.2f}", flush=True)
    from distributed import Client
    t1 = time.perf_counter()
    cluster = R._local_cluster(a.workers)
    client = Client(cluster, set_as_default=False)
    start = time.perf_counter() - t1
    try:
        futs = [client.submit(_analyse, dict(j, run_dir=str(R.run_folder(done, j["condition"],
                                                                          j["seed"]))),
                              pure=False) for j in jobs]
        sj = R.side_jobs(tmp, rs)
        sf = client.submit(R._timed_all, [(fn, args) for fn, args, _w in sj], pure=False,
                           priority=-1)
        anas = [f.result() for f in futs]
        side = [dt for _r, dt in sf.result()]
        rep_dir = tmp / "report"
        rep_dir.mkdir()
        for name in ("study.resolved.json", "study.yaml", "analysis"):
            src = done / name
            if src.is_dir():
                shutil.copytree(src, rep_dir / name)
            elif src.is_file():
                shutil.copy2(src, rep_dir / name)
        t3 = time.perf_counter()
        R._report_on(client, rep_dir)
        report = time.perf_counter() - t3
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(tmp, ignore_errors=True)
    out = {"n_runs": len(jobs), "workers": a.workers, "setup_s": setup, "cluster_start_s": start,
           "analysis_sum_s": sum(anas), "analysis_max_s": max(anas), "side_jobs_s": sum(side),
           "report_s": report, "load": os.getloadavg()[0]}
    out["outside_s"] = setup + start + (sum(anas) + sum(side)) / a.workers + report
    print(f"  setup {setup:.2f} s, cluster start {start:.2f} s, analysis {sum(anas):.2f} s "
          f"(max {max(anas):.2f}), side jobs {sum(side):.2f} s, report {report:.2f} s: "
          f"outside the runs {out['outside_s']:.2f} s", flush=True)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
