"""Benchmark: ``recruitment_metrics`` on one traced episode (the run log calls it per generation).

Traces: ``neuroevo.sim.episode_trace.synthetic_trace`` (16 units, 5 S + 2 FR +
1 FF per muscle, 10 ms steps), normalised by ``episode_trace``, of 500 steps
(5 s) and 6000 steps (60 s); hold window from 1 s to the end. Reported: the
first call in the process (it enumerates rho's exact permutation null, 8! =
40320 permutations, once per unit mix and caches it) and the median / min of
``--repeats`` warm calls [ms].

Run: ``.venv/bin/python benchmarks/recruitment_metrics.py [--repeats 200]``.
Last line: one JSON object with ``cold_ms``, and per trace length
``warm_median_ms_<n>`` and ``warm_min_ms_<n>``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# run as a script, benchmarks/ is sys.path[0] and benchmarks/plant.py would shadow the plant package
sys.path[:] = [x for x in sys.path if Path(x or ".").resolve() != HERE]
sys.path.insert(0, str(HERE.parent))

from neuroevo.analysis.recruitment import recruitment_metrics, unit_sizes  # noqa: E402
from neuroevo.sim.episode_trace import episode_trace, synthetic_trace  # noqa: E402
from plant.params import PlantParams  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args()
    c0, f_max = unit_sizes(PlantParams())
    out: dict[str, float] = {}
    for i, n in enumerate((500, 6000)):
        tr = episode_trace(synthetic_trace(n))
        kw = dict(c0_nominal=c0, f_max_N=f_max, hold_window=(1.0, n * tr["dt_s"]))
        t = time.perf_counter()
        recruitment_metrics(tr, **kw)
        first = (time.perf_counter() - t) * 1e3
        if i == 0:
            out["cold_ms"] = round(first, 3)
            print(f"first call (null enumeration, cached afterwards): {first:8.2f} ms")
        ts = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            recruitment_metrics(tr, **kw)
            ts.append(time.perf_counter() - t)
        med, lo = float(np.median(ts)) * 1e3, float(np.min(ts)) * 1e3
        print(f"{n:5d} steps ({n * tr['dt_s']:4.0f} s), 16 units: median {med:6.2f} ms, "
              f"min {lo:6.2f} ms over {args.repeats} warm calls")
        out[f"warm_median_ms_{n}"] = round(med, 3)
        out[f"warm_min_ms_{n}"] = round(lo, 3)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
