"""``neuroevo bench``: start-up and per-generation cost of the workbench.

For ``experiments/demo.yaml`` as written (``engine: numpy``), for the same
experiment at a population of 1000, and at 1000 with ``algorithm.engine: deap``
(DEAP's per-gene Python operators; warm cache only), each in a fresh subprocess (so the numba cache is what
is measured, not this process's compiled code):

- ``cold``: ``NUMBA_CACHE_DIR`` points to a new empty folder: time from
  process spawn to the end of generation 0 (interpreter start, imports,
  compilation of every kernel, the generation itself);
- ``warm``: the same again with that folder now filled: time to first
  generation from a warm cache (with ``--skip-cold``: from this checkout's own
  numba cache, the one ``make demo`` fills, after one untimed generation that
  fills it if it is empty);
- for the demo (not with ``--quick``): the whole run as ``make demo`` starts it,
  all its generations (200), warm: seconds from spawn to the end of the last
  generation (``demo_full_run_s``; issue 12's target: at most 30 s);
- seconds per generation (mean over the generations after the first of the
  warm run) and the share of each generation spent outside the kernel
  evaluation: DEAP selection and variation, scoring, statistics, the MCAP run
  log and the checkpoint, over the generation's wall time.

Each run writes a real run folder in a temporary directory, with demo.yaml's
checkpoint interval and the MCAP run log; the numba thread count is numba's
default (all cores).  The last line printed is one JSON object.

Measured on this 2-core machine (2026-12-15, `neuroevo bench --skip-cold`, the
lockstep kernel; benchmarks/README.md): demo warm first generation 1.1 s, 0.160 s
per generation, 7.3 % outside the kernel, all 200 generations 28.4 s from spawn to
end; population 1000: warm 2.6 s, 1.49 s per generation, 4.5 % outside the kernel;
population 1000 with engine deap: 28.5 % outside the kernel (0.54 s of DEAP's
per-gene Python loops on 1184-gene genomes).
Targets (issue 4): <= 5 % outside the kernel at population 1000; warm start < 5 s.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

__all__ = ["main"]

BIG_POP = 1000


def _demo_path() -> pathlib.Path | None:
    for base in (pathlib.Path.cwd(), pathlib.Path(__file__).resolve().parents[1]):
        p = base / "experiments" / "demo.yaml"
        if p.is_file():
            return p
    return None


def _child(spec: dict) -> None:
    """Run in the subprocess: one short run, timings as JSON on stdout."""
    from neuroevo.config import load_experiment, apply_overrides, resolved_dict, validate_dict
    from neuroevo.config import ExperimentConfig
    from neuroevo.runs.run import start_run
    ov = dict(spec["overrides"])
    if spec["experiment"]:
        cfg = load_experiment(spec["experiment"], ov)
    else:
        cfg = validate_dict(apply_overrides(resolved_dict(ExperimentConfig(name="demo")), ov))
    first = {}

    def on_gen(res, timing):
        if "t" not in first:
            first["t"] = time.time() - spec["t_spawn"]

    res = start_run(cfg, spec["run_dir"], progress=False, on_generation=on_gen)
    out = {"first_generation_s": first["t"], "timings": res.timings,
           "population": cfg.population, "generations": cfg.generations,
           "n_episodes": getattr(cfg.task, "episodes", None),
           "duration_s": getattr(cfg.task, "duration_s", None)}
    print("BENCH " + json.dumps(out), flush=True)


def _spawn(experiment, overrides, cache_dir, run_dir, kernel=None) -> dict:
    """Run one case in a fresh subprocess; ``cache_dir`` None: the numba cache every run
    of this checkout uses (``plant.jit``'s folder, or the user's ``NUMBA_CACHE_DIR``)."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    if kernel:
        env["NEUROEVO_KERNEL"] = kernel  # neuroevo.sim.evaluate's default kernel (same bits)
    spec = {"experiment": str(experiment) if experiment else None, "overrides": overrides,
            "run_dir": str(run_dir), "t_spawn": time.time()}
    proc = subprocess.run([sys.executable, "-m", "neuroevo.bench", "--child", json.dumps(spec)],
                          env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.stderr.write(proc.stderr)
        raise RuntimeError(f"bench child failed (exit {proc.returncode})")
    for line in proc.stdout.splitlines():
        if line.startswith("BENCH "):
            return json.loads(line[6:])
    raise RuntimeError("bench child printed no result")


def _generation_s(t: dict) -> float:
    """Seconds of one generation's timing record (every part but its number)."""
    return sum(v for k, v in t.items() if k != "gen")


def _summarise(r: dict) -> dict:
    ts = r["timings"][1:] or r["timings"]
    tot = [_generation_s(t) for t in ts]
    outside = [t["vary_s"] + t["select_s"] + t["log_s"] + t["ckpt_s"] for t in ts]
    s_gen = sum(tot) / len(tot)
    return {"s_per_generation": s_gen,
            "kernel_s_per_generation": sum(t["eval_s"] for t in ts) / len(ts),
            "outside_kernel_share": sum(outside) / sum(tot) if sum(tot) > 0 else 0.0,
            "outside_breakdown_s": {k: sum(t[k] for t in ts) / len(ts)
                                    for k in ("vary_s", "select_s", "log_s", "ckpt_s")}}


def main(quick: bool = False, skip_cold: bool = False, kernel: str | None = None) -> int:
    """Run the benchmark; prints a table and, last, one JSON line. Returns 0.

    ``kernel``: ``"lockstep"`` or ``"pair"`` (the closed-loop kernel every evaluation of the
    runs uses, via ``NEUROEVO_KERNEL``), or ``"both"``: the demo case for each, warm, side
    by side (``demo_lockstep``, ``demo_pair``), then the other cases with the default.
    """
    if kernel == "both":
        return _both_kernels(quick, skip_cold)
    demo = _demo_path()
    gens = 2 if quick else 4
    # 10 generations, 9 timed: one checkpoint among them (generation 9: the interval of
    # demo.yaml, 10, and the last), as in a long run; with 3 (2 timed) the final
    # checkpoint fell on every other timed generation
    big = {"generations": 2 if quick else 10, "population": BIG_POP}
    cases = [("demo", {"generations": gens}, True),
             (f"pop{BIG_POP}", big, True),
             (f"pop{BIG_POP}_deap", {**big, "algorithm.engine": "deap"}, False)]
    result = {"experiment": str(demo) if demo else "<embedded defaults>",
              "python": sys.version.split()[0]}
    with tempfile.TemporaryDirectory(prefix="neuroevo-bench-") as tmp:
        tmp = pathlib.Path(tmp)
        filled = False
        for name, ov, cold_too in cases:
            cache = tmp / f"cache-{name}"
            cache.mkdir()
            row = {}
            if not cold_too:       # warm from the previous case's cache
                cache = tmp / f"cache-pop{BIG_POP}"
            if skip_cold:          # warm from this checkout's own cache, filled if need be
                cache = None
                if not filled:
                    _spawn(demo, {"generations": 1}, None, tmp / "fill", kernel)
                    filled = True
            if cold_too and not skip_cold:
                cold = _spawn(demo, {**ov, "generations": 1}, cache, tmp / f"{name}-cold", kernel)
                row["cold_first_generation_s"] = cold["first_generation_s"]
            warm = _spawn(demo, ov, cache, tmp / f"{name}-warm", kernel)
            row["warm_first_generation_s"] = warm["first_generation_s"]
            row.update(_summarise(warm))
            row.update(population=warm["population"], episodes=warm["n_episodes"],
                       duration_s=warm["duration_s"], generations_timed=len(warm["timings"]) - 1)
            if name == "demo":
                row["demo_200_generations_s_estimate"] = (row["warm_first_generation_s"]
                                                          + 199 * row["s_per_generation"])
            if name == "demo" and not quick:
                # the demo as `make demo` runs it, all its generations, warm: spawn to the end
                t0 = time.perf_counter()
                full = _spawn(demo, {}, cache, tmp / "demo-full", kernel)
                row["demo_full_run_s"] = time.perf_counter() - t0
                row["demo_full_generations"] = len(full["timings"])
                row["demo_full_generation_s_sum"] = sum(map(_generation_s, full["timings"]))
                print(f"demo, all {row['demo_full_generations']} generations warm: "
                      f"{row['demo_full_run_s']:.1f} s from spawn to the end "
                      f"({row['demo_full_generation_s_sum']:.1f} s in the generations)", flush=True)
            result[name] = row
            print(f"{name:14s} pop {row['population']:5d}  "
                  + (f"cold first gen {row['cold_first_generation_s']:7.2f} s  "
                     if "cold_first_generation_s" in row else "")
                  + f"warm first gen {row['warm_first_generation_s']:6.2f} s  "
                  f"{row['s_per_generation']:7.3f} s/gen  "
                  f"outside kernel {100 * row['outside_kernel_share']:5.2f} %", flush=True)
    result["kernel"] = kernel or os.environ.get("NEUROEVO_KERNEL", "lockstep")
    result["targets"] = {
        "outside_kernel_share_pop1000_le_5pct": result[f"pop{BIG_POP}"]["outside_kernel_share"]
        <= 0.05,
        "outside_kernel_share_pop1000_deap_engine_le_5pct":
            result[f"pop{BIG_POP}_deap"]["outside_kernel_share"] <= 0.05,
        "warm_start_lt_5s": result["demo"]["warm_first_generation_s"] < 5.0,
    }
    if "demo_full_run_s" in result["demo"]:
        result["targets"]["demo_all_generations_le_30s"] = result["demo"]["demo_full_run_s"] <= 30.0
    print(json.dumps(result, sort_keys=True))
    return 0


def _both_kernels(quick: bool, skip_cold: bool, rounds: int = 3) -> int:
    """The demo (warm) with each kernel, ``rounds`` interleaved rounds; medians and the ratio."""

    demo = _demo_path()
    gens = 2 if quick else 4
    rows: dict[str, list[dict]] = {"lockstep": [], "pair": []}
    with tempfile.TemporaryDirectory(prefix="neuroevo-bench-") as tmp:
        tmp = pathlib.Path(tmp)
        cache = tmp / "cache"
        cache.mkdir()
        for kern in rows:  # fill the cache (compile both kernels once)
            _spawn(demo, {"generations": 1}, cache, tmp / f"fill-{kern}", kern)
        for r in range(rounds):
            for kern in rows:
                warm = _spawn(demo, {"generations": gens}, cache, tmp / f"{kern}-{r}", kern)
                rows[kern].append(_summarise(warm))
                print(f"round {r + 1} {kern:8s} {rows[kern][-1]['s_per_generation']:.3f} s/gen", flush=True)
    result = {"experiment": str(demo) if demo else "<embedded defaults>", "rounds": rounds}
    for kern, rr in rows.items():
        s = [x["s_per_generation"] for x in rr]
        result[f"demo_{kern}"] = {"s_per_generation_median": statistics.median(s),
                                  "s_per_generation_range": [min(s), max(s)],
                                  "demo_200_generations_s_estimate": 200 * statistics.median(s)}
    ratio = [p["s_per_generation"] / lk["s_per_generation"] for p, lk in zip(rows["pair"], rows["lockstep"])]
    result["speedup_lockstep_vs_pair_median"] = statistics.median(ratio)
    result["speedup_lockstep_vs_pair_range"] = [min(ratio), max(ratio)]
    for kern in rows:
        print(f"demo {kern:8s} {result[f'demo_{kern}']['s_per_generation_median']:.3f} s/gen (median), "
              f"200 generations ~ {result[f'demo_{kern}']['demo_200_generations_s_estimate']:.1f} s")
    print(f"lockstep / pair: {result['speedup_lockstep_vs_pair_median']:.2f}x")
    print(json.dumps(result, sort_keys=True))
    return 0


if __name__ == "__main__":
    ap = argparse.ArgumentParser(prog="python -m neuroevo.bench")
    ap.add_argument("--child")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--skip-cold", action="store_true")
    ap.add_argument("--kernel", choices=["lockstep", "pair", "both"], default=None,
                    help="closed-loop kernel of the runs (default: lockstep); both: the demo with each")
    a = ap.parse_args()
    if a.child:
        _child(json.loads(a.child))
    else:
        sys.exit(main(quick=a.quick, skip_cold=a.skip_cold, kernel=a.kernel))
