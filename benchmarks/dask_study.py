"""Benchmark: a 4-run study on 1 Dask worker against 2 (one thread per worker).

A study of ``--conditions`` (default 2) conditions x ``--seeds`` (default 2)
seeds of a hold run under a load (``--pop`` individuals, ``--gens``
generations, ``--episodes`` episodes of ``--duration`` s), each run measured
on the ``ramp`` probe as a real study does, is run with
``neuroevo.study.run.run_study(..., dask={"workers": N})`` for N = 1 and
N = 2, each worker a single-threaded process running one run at a time.
The two are timed side by side, alternating (``--repeat`` rounds, the minimum
kept), so that load from elsewhere on a shared machine falls on both.  The
results of the two studies are checked to be the same bits (``identical``).

Figures: ``t_1w_s``, ``t_2w_s`` (wall seconds of the whole ``study run``:
cluster start, runs, analysis, report), ``ratio = t_2w_s / t_1w_s`` (target
<= 0.6), and each study's ``outside_share`` (the share of its wall time spent
outside the runs: set-up, cluster start, analysis, report; target <= 0.02 for
a real study, whose runs are much longer than these).  The last line of output
is one JSON object.

    .venv/bin/python benchmarks/dask_study.py                       # about 3-4 minutes
    .venv/bin/python benchmarks/dask_study.py --gens 10 --repeat 1  # quick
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

BASE = """\
name: bench
seed: 1
population: {pop}
generations: {gens}
task: {{name: hold, target_deg: 90.0, theta0_deg: 90.0, theta0_jitter_deg: 10.0,
        episodes: {episodes}, duration_s: {duration}, settle_s: 1.0, load_fraction: 0.4}}
fitness: {{mode: weighted, weights: {{error: 1.0, desens: 0.5, effort: 0.0, pain: 0.0}}}}
algorithm: {{name: ga, elitism: 2, engine: numpy}}
checkpoint: {{interval: 10, keep: 2}}
"""


def _identical(a: pathlib.Path, b: pathlib.Path) -> bool:
    """The two study folders hold the same result bits (differing files are printed)."""
    files = [a / "study.json"] + sorted((a / "analysis").rglob("*.json")) \
        + sorted((a / "runs").rglob("best_genome.json"))
    diff = [str(p.relative_to(a)) for p in files
            if p.read_bytes() != (b / p.relative_to(a)).read_bytes()]
    if diff:
        print(f"  differ between {a.name} and {b.name}: {', '.join(diff[:8])}", flush=True)
    return not diff


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pop", type=int, default=40)
    ap.add_argument("--gens", type=int, default=60)
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--conditions", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1, help="alternating rounds (min kept)")
    ap.add_argument("--keep", metavar="DIR", help="keep the study folders in DIR")
    a = ap.parse_args(argv)
    from neuroevo.study.run import run_study

    tmp = pathlib.Path(a.keep or tempfile.mkdtemp(prefix="dask_study_"))
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "base.yaml").write_text(BASE.format(pop=a.pop, gens=a.gens, episodes=a.episodes,
                                               duration=a.duration))
    conds = "\n".join(f"  c{i}: {{fitness.weights.desens: {0.5 * i}}}" for i in range(a.conditions))
    seeds = list(range(1, a.seeds + 1))
    (tmp / "study.yaml").write_text(f"name: bench\nbase: base.yaml\nconditions:\n{conds}\n"
                                    f"seeds: {seeds}\nreference: c0\nprobe: ramp\n")
    n_runs = a.conditions * a.seeds
    print(f"dask_study: {n_runs} runs of {a.pop} x {a.gens} generations x {a.episodes} x "
          f"{a.duration} s; {os.cpu_count()} cores; load {os.getloadavg()[0]:.2f}", flush=True)
    best = {1: float("inf"), 2: float("inf")}
    share = {1: None, 2: None}
    last = {}
    for r in range(a.repeat):
        for w in (1, 2):
            out = tmp / f"w{w}_r{r}"
            shutil.rmtree(out, ignore_errors=True)
            t0 = time.perf_counter()
            res = run_study(tmp / "study.yaml", out, dask={"workers": w}, progress=False)
            t = time.perf_counter() - t0
            print(f"  round {r}: {w} worker(s): {t:.1f} s (runs span {res.timings['runs_span_s']:.1f} s, "
                  f"sum of runs {res.timings['runs_sum_s']:.1f} s, outside the runs "
                  f"{100 * res.timings['outside_share']:.1f} %); load {os.getloadavg()[0]:.2f}",
                  flush=True)
            if t < best[w]:
                best[w], share[w] = t, res.timings["outside_share"]
            last[w] = out
    out = {"n_runs": n_runs, "pop": a.pop, "gens": a.gens, "episodes": a.episodes,
           "duration_s": a.duration, "t_1w_s": best[1], "t_2w_s": best[2],
           "ratio": best[2] / best[1], "outside_share_1w": share[1], "outside_share_2w": share[2],
           "identical": _identical(last[1], last[2]), "cores": os.cpu_count()}
    print(json.dumps(out))
    if not a.keep:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
