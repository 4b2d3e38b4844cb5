"""``neuroevo study replay``: one champion of a study replayed from its results folder alone.

:func:`replay_champion` reads ``conditions/<C>.yaml`` (the condition's resolved
experiment, with ``seed: S``) and ``champions/<C>-s<S>.json`` (the run's champion and the
generation and individual index it was scored with), simulates it with the per-step
record on (``neuroevo.analysis.analyze.traced_population``: the kernel ``neuroevo
analyze`` measures with) on the run's task episodes of that generation, or on the named
probe (``neuroevo.sim.probes.PROBES``: the probe's seed, generation 0, individual 0, as
``analyze`` does), and writes the replay log of ``neuroevo replay``
(``neuroevo.runs.replay_log.write_replay_mcap``: the same topics and metadata).

:func:`read_replay_traces` reads such a log back into normalised episode traces (the
keys ``recruitment_metrics`` reads), and :func:`replay_columns` measures them as the
study measured the run: the ``study.csv`` columns of that part (``task_...`` or
``probe_...``; on the ``levels`` task the per-level columns too).
"""
from __future__ import annotations

import json
import pathlib
from typing import Optional

import numpy as np

from neuroevo.errors import UserError

__all__ = ["replay_champion", "read_replay_traces", "replay_columns"]


def _setup(results, condition: str, seed: int, probe: Optional[str]):
    from genomes import io as gio
    from neuroevo.analysis.analyze import resolve_probe
    from neuroevo.config import resolve_encoding, resolve_plant
    from neuroevo.runs.replay import genome_from_file
    from neuroevo.sim.probes import PROBE_SEED
    from neuroevo.study.results import champion_path, condition_config

    cfg = condition_config(results, condition, seed)
    gpath = champion_path(results, condition, seed)
    plant_params = resolve_plant(cfg)
    encoding = resolve_encoding(cfg, plant_params)
    genes = genome_from_file(gpath, encoding)
    meta = gio.load_genome(gpath).metadata or {}
    if probe is not None:
        pr = resolve_probe(probe)        # UserError "probe: ..." on an unknown name
        where = {"task": pr["task"], "seed": PROBE_SEED, "generation": 0, "index": 0,
                 "hold_window_s": pr["hold_window_s"], "threshold_window_s": pr["threshold_window_s"],
                 "probe": pr}
    else:
        t = cfg.task
        where = {"task": t, "seed": int(cfg.seed), "generation": int(meta.get("generation", 0)),
                 "index": int(meta.get("index", 0)),
                 "hold_window_s": (float(t.settle_s), float(t.duration_s)),
                 "threshold_window_s": None, "probe": None}
    return cfg, encoding, plant_params, genes, meta, where


def replay_champion(results, condition: str, seed: int, *, out, probe: Optional[str] = None) -> dict:
    """Replay the champion of (``condition``, ``seed``) from the results folder ``results``
    into the MCAP file ``out`` (module docstring).  Returns ``{"path", "condition",
    "seed", "episodes", "steps", "generation", "index", "cost", "score", "matches"
    (the replayed weighted cost equals the champion's to the bit; None on a probe),
    "counts"}``.  Bad input (no such folder, condition, seed, probe) raises UserError."""
    from neuroevo.analysis.analyze import fitness_scores, traced_population
    from neuroevo.runs.champion import same_bits
    from neuroevo.runs.replay_log import write_replay_mcap
    from neuroevo.sim.evaluate import task_plant
    from neuroevo.view import foxglove as fx

    cfg, encoding, plant_params, genes, meta, w = _setup(results, condition, seed, probe)
    task = w["task"]
    m, tr = traced_population(genes[None, :], encoding, task, plant_params, w["seed"],
                              w["generation"], w["index"], [0])
    cost = fitness_scores(m, cfg.fitness, 1)[0][0]
    traces = tr[0]
    params = task_plant(task, plant_params)
    score = meta.get("score")
    matches = (bool(same_bits(cost, score)) if probe is None and score is not None else None)
    md = {"results": str(results), "condition": condition, "seed": int(seed),
          "generation": w["generation"], "index": w["index"], "fitness": repr(cost),
          "logged_fitness": repr(score if probe is None else None), "matches": matches,
          "genes_sha256": meta.get("genes_sha256"), "task": task.name,
          "probe": probe, "episodes": len(traces), "dt_s": repr(float(traces[0]["dt_s"]))}
    out = pathlib.Path(out)
    try:
        counts = write_replay_mcap(out, traces, fx.LimbGeometry.from_params(params), md)
    except OSError as exc:
        raise UserError(f"out: {out}: cannot write the replay log ({exc.strerror})") from None
    return {"path": out, "condition": condition, "seed": int(seed), "episodes": len(traces),
            "steps": int(len(traces[0]["theta"])), "generation": w["generation"],
            "index": w["index"], "cost": cost, "score": score, "matches": matches,
            "counts": counts, "probe": probe}


def read_replay_traces(path) -> list[dict]:
    """The episodes of a replay log (``write_replay_mcap``) as normalised traces with the
    keys ``recruitment_metrics`` reads: ``dt_s``, ``time_s`` (n,), ``theta``, ``target``
    (n,) [rad], ``force`` (n, 2) [N], ``c0`` (n, n_mu) [gf], ``pulses`` (n, n_mu) uint8,
    ``unit_names``, ``unit_types``, ``unit_muscle`` (n_mu,), ``unit_c0_nominal_gf``.
    Floats come back with the bits they were written with."""
    from neuroevo.runs.mcap_json import read_json_mcap
    from neuroevo.runs.replay_log import TOPIC_JOINT, TOPIC_MUSCLE, TOPIC_UNITS

    c = read_json_mcap(path)
    md = dict(c.metadata)
    units = {k: json.loads(v) for k, v in md["units"].items()}
    dt = float(md["replay"]["dt_s"])
    eps: dict[int, dict] = {}

    def num(v):
        return np.nan if v is None else float(v)

    for msg in c.by_topic(TOPIC_JOINT):
        d = msg.data
        e = eps.setdefault(int(d["episode"]), {"t": [], "theta": [], "target": [],
                                               "f": ([], []), "c0": [], "p": []})
        e["t"].append(float(d["t_s"]))
        e["theta"].append(num(d["theta_rad"]))
        e["target"].append(num(d["target_rad"]))
    for m, topic in enumerate(TOPIC_MUSCLE):
        for msg in c.by_topic(topic):
            eps[int(msg.data["episode"])]["f"][m].append(num(msg.data["force_N"]))
    for msg in c.by_topic(TOPIC_UNITS):
        d = msg.data
        eps[int(d["episode"])]["c0"].append([num(x) for x in d["c0_gf"]])
        eps[int(d["episode"])]["p"].append(d["pulse"])
    out = []
    for k in sorted(eps):
        e = eps[k]
        out.append({"dt_s": dt, "time_s": np.asarray(e["t"]), "theta": np.asarray(e["theta"]),
                    "target": np.asarray(e["target"]),
                    "force": np.stack([np.asarray(e["f"][0]), np.asarray(e["f"][1])], axis=1),
                    "c0": np.asarray(e["c0"], dtype=np.float64),
                    "pulses": np.asarray(e["p"], dtype=np.uint8),
                    "unit_names": list(units["names"]), "unit_types": list(units["types"]),
                    "unit_muscle": np.asarray(units["muscle"], dtype=np.int64),
                    "unit_c0_nominal_gf": units.get("c0_nominal_gf")})
    return out


def replay_columns(path, results, condition: str, seed: int, probe: Optional[str] = None) -> dict:
    """The ``study.csv`` figures of the replayed part (``probe_<muscle>_...`` with a probe,
    else ``task_<muscle>_...`` and, on the ``levels`` task, ``task_level<L>_...``)
    measured from the replay log ``path`` alone, with the windows the study used
    (``recruitment_metrics`` per episode, ``aggregate_episodes`` over them)."""
    from neuroevo.analysis.analyze import aggregate_episodes, as_window, episode_metrics
    from neuroevo.analysis.recruitment import unit_sizes
    from neuroevo.sim.evaluate import task_plant
    from neuroevo.study.columns import run_values

    cfg, _enc, plant_params, _g, meta, w = _setup(results, condition, seed, probe)
    traces = read_replay_traces(path)
    params = task_plant(w["task"], plant_params)
    c0, fmax = unit_sizes(params)
    agg = aggregate_episodes(episode_metrics(traces, c0, fmax, as_window(w["hold_window_s"]),
                                             as_window(w["threshold_window_s"])))
    part = "probe" if probe is not None else "task"
    final = dict(agg) if part == "probe" else {"task": dict(agg)}
    if part == "task" and w["task"].name == "levels":
        from neuroevo.analysis.levels import level_metrics
        final["task_levels"] = level_metrics(traces, w["task"], int(cfg.seed), w["generation"],
                                             params)
    vals = run_values({"condition": condition, "seed": int(seed), "generation": None,
                       "cost": None, "terms": {}, "final": final, "gen0": None})
    return {k: v for k, v in vals.items()
            if k.startswith(f"{part}_") and v is not None}
