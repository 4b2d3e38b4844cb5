"""Benchmark: what passing the lockstep kernel's arguments as typed bundles costs (issue 12).

The lockstep kernel (its compiled entry ``lockstep._run_block``) takes six NamedTuples
(``PlantArrays``, ``NetworkArrays``, ``LaneParams``, ``EpisodeArrays``, ``PairState``,
``KernelOutputs``, the motoneuron noise: 60 arrays and scalars), a pair range, a block
size and a step range.  A bundle can cost at two places: numba's dispatch
(typing each argument on every call) and the unpacking inside the kernel (done
once per block, outside the step loop).  This script captures the real bundles
of a ``run_lockstep`` call and times two compiled twins that read one element
of every leaf, side by side:

- ``bundled``: the arguments as the kernel receives them;
- ``flat``: the same leaves as 60 positional arguments (the ~50-array style the
  bundles replaced).

It prints microseconds per call for each, their difference, and that
difference as a share of one demo generation (population 100 x 4 x 5 s, about
0.12 s of kernel on 2 cores; one call per thread-pool task, 8 a generation on 2 threads).  The last line is one JSON object.

Usage: ``.venv/bin/python benchmarks/bundles.py [--calls N]``
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:] = [x for x in sys.path if Path(x or ".").resolve() != HERE]  # benchmarks/plant.py
sys.path.insert(0, str(HERE.parent))

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

DEMO_GENERATION_S = 0.12


def captured_bundles():
    """The arguments of the lockstep kernel for a small real problem (2 individuals)."""
    import genomes
    import neuroevo.sim.lockstep as L
    from neuroevo.sim.tasks import HoldTask
    from plant import PlantParams

    got = {}
    real = L._run_block

    def grab(*args):
        got["args"] = args
        return real(*args)

    L._run_block = grab  # the kernel's compiled entry, called from Python (lockstep._run_blocks)
    try:
        enc = genomes.make_encoding("direct")
        task = HoldTask(episodes=2, duration_s=0.05, settle_s=0.0)
        import neuroevo
        neuroevo.evaluate(enc.random_genomes(np.random.default_rng(0), 2), enc, task, PlantParams(), 0, 0)
    finally:
        L._run_block = real
    return got["args"]


def _leaves(args):
    """``[(access path, value)]`` of every array or scalar inside the bundles."""
    out = []
    for i, a in enumerate(args):
        if hasattr(a, "_fields"):
            out += [(f"a{i}.{f}", getattr(a, f)) for f in a._fields]
        else:
            out.append((f"a{i}", a))
    return out


def _touch(expr, value):
    if isinstance(value, np.ndarray):
        if not value.size:
            return "0.0"
        expr, value = f"{expr}.ravel()[0]", value.ravel()[0]
    if isinstance(value, (bool, np.bool_)):
        return f"(1.0 if {expr} else 0.0)"
    return f"float({expr})"


def twins(args):
    """Two njit functions that read one element of every leaf: bundled and flat."""
    leaves = _leaves(args)
    names = [f"a{i}" for i in range(len(args))]
    body = " + ".join(_touch(p, v) for p, v in leaves)
    src_b = f"def bundled({', '.join(names)}):\n    return {body}\n"
    flat_names = [f"x{k}" for k in range(len(leaves))]
    body_f = " + ".join(_touch(n, v) for n, (_, v) in zip(flat_names, leaves))
    src_f = f"def flat({', '.join(flat_names)}):\n    return {body_f}\n"
    ns: dict = {}
    exec(src_b, ns)  # noqa: S102 - generated from the captured field names only
    exec(src_f, ns)  # noqa: S102
    flat_args = [v for _, v in leaves]
    return njit(ns["bundled"]), njit(ns["flat"]), flat_args, len(leaves)


def _per_call(fn, args, calls):
    fn(*args)
    t0 = time.perf_counter()
    for _ in range(calls):
        fn(*args)
    return (time.perf_counter() - t0) / calls


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    args = captured_bundles()
    bundled, flat, flat_args, n_leaves = twins(args)
    assert bundled(*args) == flat(*flat_args)
    rb, rf = [], []
    for _ in range(a.repeat):  # interleaved rounds
        rb.append(_per_call(bundled, args, a.calls))
        rf.append(_per_call(flat, flat_args, a.calls))
    b, f = float(np.median(rb)), float(np.median(rf))
    print(f"{len(args)} arguments ({n_leaves} leaves): bundled {b * 1e6:.2f} us a call, "
          f"flat {f * 1e6:.2f} us a call (median of {a.repeat} x {a.calls} calls)")
    diff = b - f
    print(f"difference {diff * 1e6:+.2f} us a call = {100 * diff / DEMO_GENERATION_S:+.5f} % "
          f"of a demo generation's kernel ({DEMO_GENERATION_S} s; 8 calls a generation on 2 threads)")
    print(json.dumps({"n_args": len(args), "n_leaves": n_leaves, "bundled_us": b * 1e6,
                      "flat_us": f * 1e6, "difference_us": diff * 1e6,
                      "share_of_demo_generation": diff / DEMO_GENERATION_S}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
