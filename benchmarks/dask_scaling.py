"""Benchmark: seconds per generation, local against Dask, on this machine.

Population ``--pop`` (default 2000) of the default direct-encoded network on
the hold task with ``--episodes`` (default 4) episodes of ``--duration``
(default 5) seconds of limb time.  Times one generation (after a warm-up that
compiles or loads the numba cache) for:

- ``local_1t_s``: ``LocalBackend(threads=1)``;
- ``local_2t_s``: ``LocalBackend(threads=2)``;
- ``dask_1w_s``: ``DaskBackend`` on a ``LocalCluster`` of 1 single-threaded worker process;
- ``dask_2w_s``: the same with 2 single-threaded worker processes;

and the overhead of Dask against local at the same core count,
``dask_overhead_1 = dask_1w_s / local_1t_s - 1`` and
``dask_overhead_2 = dask_2w_s / local_2t_s - 1`` (target: <= 0.10).
Each figure is the minimum over ``--repeat`` generations (default 2), timed
round-robin over the four configurations (all four stay up), so that load
from elsewhere on a shared machine does not fall on one configuration only;
the start-up and warm-up are timed apart (``*_start_s``).  All
four results are checked to be identical bit for bit (``identical``).

The last line of output is one JSON object with these keys.

    .venv/bin/python benchmarks/dask_scaling.py                 # full size (minutes)
    .venv/bin/python benchmarks/dask_scaling.py --pop 200 --duration 1   # quick
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

# benchmarks/plant.py would shadow the ``plant`` package (here and in the Dask
# worker processes, which inherit sys.path): drop this script's folder.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

import numpy as np  # noqa: E402

from neuroevo.backends import EvalSpec, LocalBackend, built_objects  # noqa: E402
from neuroevo.backends.dask_cluster import DaskBackend  # noqa: E402


def _time_generation(backend, genes: np.ndarray, repeat: int) -> tuple[float, object]:
    """Minimum wall seconds of ``repeat`` evaluations of ``genes`` (generation 1) and the metrics."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = backend.evaluate(genes, 1)
        best = min(best, time.perf_counter() - t0)
    return best, out


def _bits(m) -> bytes:
    d = m.as_dict()
    return b"".join(k.encode() + np.ascontiguousarray(d[k]).tobytes() for k in d)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pop", type=int, default=2000, help="population size (default 2000)")
    ap.add_argument("--episodes", type=int, default=4, help="episodes per individual (default 4)")
    ap.add_argument("--duration", type=float, default=5.0, help="episode length [s] (default 5)")
    ap.add_argument("--repeat", type=int, default=2,
                    help="generations timed per configuration, round-robin (min taken; default 2)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    if a.pop < 1 or a.episodes < 1 or a.duration <= 0 or a.repeat < 1:
        print("dask_scaling: --pop, --episodes, --repeat must be >= 1 and --duration > 0", file=sys.stderr)
        return 2

    settle = min(1.0, a.duration / 2)
    spec = EvalSpec(encoding="direct", encoding_params={},
                    task={"name": "hold", "episodes": a.episodes, "duration_s": a.duration, "settle_s": settle},
                    plant={}, seed=a.seed)
    encoding, _, plant_params = built_objects(spec)
    dt_s = float(plant_params.dt_s)
    genes = encoding.random_genomes(np.random.default_rng(a.seed), a.pop)
    warm = genes[: min(4, a.pop)]
    print(f"population {a.pop}, {a.episodes} episodes of {a.duration:g} s, {encoding.n_genes} genes; "
          f"{os.cpu_count()} cores, {platform.processor() or platform.machine()}", flush=True)

    res: dict[str, float] = {}
    starts: dict[str, float] = {}  # cluster start + warm-up [s]
    bits: dict[str, bytes] = {}
    backends: dict[str, object] = {}
    try:
        for label, threads in (("local_1t_s", 1), ("local_2t_s", 2)):
            be = backends[label] = LocalBackend(spec, threads=threads)
            t0 = time.perf_counter()
            be.evaluate(warm, 1)
            starts[label.replace("_s", "_start_s")] = round(time.perf_counter() - t0, 3)
        for label, workers in (("dask_1w_s", 1), ("dask_2w_s", 2)):
            t0 = time.perf_counter()
            be = backends[label] = DaskBackend(spec, workers=workers, threads_per_worker=1)
            be.warm(genes, 1)
            starts[label.replace("_s", "_start_s")] = round(time.perf_counter() - t0, 3)
        # round-robin over the configurations, so that a burst of load from
        # elsewhere on the machine does not fall on one configuration only
        for r in range(a.repeat):
            for label, be in backends.items():
                t, m = _time_generation(be, genes, 1)
                res[label] = min(res.get(label, float("inf")), t)
                bits.setdefault(label, _bits(m))
                extra = f", {len(be.batches(a.pop))} batches" if isinstance(be, DaskBackend) else ""
                print(f"round {r + 1}  {label:12s} {t:8.3f} s   (start + warm-up "
                      f"{starts[label.replace('_s', '_start_s')]:.2f} s{extra})", flush=True)
    finally:
        for be in reversed(list(backends.values())):  # LIFO: each cluster restores the log level it found
            be.close()

    res["dask_overhead_1"] = res["dask_1w_s"] / res["local_1t_s"] - 1.0
    res["dask_overhead_2"] = res["dask_2w_s"] / res["local_2t_s"] - 1.0
    identical = len(set(bits.values())) == 1
    out = {
        **{k: round(v, 4) for k, v in res.items()},
        "identical": identical,
        **starts,
        "pop": a.pop, "episodes": a.episodes, "duration_s": a.duration, "repeat": a.repeat,
        "ind_steps_per_s_local_2t": round(a.pop * a.episodes * round(a.duration / dt_s) / res["local_2t_s"]),
    }
    print(f"dask overhead: {100 * res['dask_overhead_1']:+.1f} % at 1 worker, "
          f"{100 * res['dask_overhead_2']:+.1f} % at 2 workers (target <= 10 %); "
          f"results identical: {identical}", flush=True)
    print(json.dumps(out))
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
