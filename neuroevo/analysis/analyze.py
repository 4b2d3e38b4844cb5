"""``neuroevo analyze``: the recruitment of one genome, on its run's task and on a fixed probe.

``analyze_genome(cfg, genes, *, probe="ramp", permutations=0, seed=0) -> dict``
evaluates ``genes`` ``(n_genes,)`` of the experiment ``cfg`` with a trace
(``neuroevo.evaluate(..., trace_individuals=[0])``), on

- the run's own task episodes (those of ``generation``, with the global
  individual index ``index``, so that a run's best reproduces its logged cost),
- a fixed **probe** (:data:`PROBES`, e.g. ``"ramp"``): a task with fixed
  parameters, the same for every run, so that runs can be compared,

measures both with :func:`neuroevo.metrics.recruitment.recruitment_metrics`
and returns one JSON-ready dict (keys in ``docs/recruitment.md``, "The JSON of
analyze").  ``analyze_run(run_dir, ...)`` does the same for a run folder's
best genome (newest checkpoint), a given generation's best (run log) or a
genome file.

``permutations=K > 0`` adds Dideriksen et al.'s (2013) functional-advantage
test: the genome re-evaluated with its motoneuron-to-unit assignment permuted
within each muscle, once in size order
(:func:`~neuroevo.metrics.recruitment.size_order_assignment` of the
thresholds measured on the probe, else on the task) and ``K`` times at random
(:func:`~neuroevo.metrics.recruitment.random_assignment`, numpy Generator
seeded with ``seed``); each cost and its difference from the original.

How the assignment is permuted (:func:`motoneuron_gene_index`): in the direct
encoding a motoneuron has no outgoing synapse (it only drives its own motor
unit, ``mn{m} -> unit m``), and every motoneuron has the same template of
incoming connections.  So moving all of a motoneuron's genes (its incoming
weights, bias, membrane time constant, and its masks and delays when those are
evolved) to another motoneuron's slots gives exactly the network whose
motoneuron that drove unit ``i`` now drives unit ``assign[i]``; the network's
other neurons see nothing of it (same weights, same summation order), so the
identity gives the same bits and a permuted genome is a plain genome of the
same encoding.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from neuroevo.errors import UserError
from neuroevo.evolution.loop import genome_sha256
from neuroevo.metrics.recruitment import (TYPE_NAMES, random_assignment, recruitment_metrics,
                                           size_order_assignment, unit_sizes)
from neuroevo.runs.recruitment_log import SUMMARY_KEYS, aggregate_episodes
from neuroevo.sim.probes import PROBE_SEED, PROBES, resolve_probe

__all__ = ["PROBES", "FORMAT", "VERSION", "SUMMARY_KEYS", "analyze_genome", "analyze_run",
           "resolve_probe", "motoneuron_gene_index", "permute_motoneurons", "aggregate_episodes",
           "summary_text", "genome_for_run", "traced_population", "episode_metrics", "as_window",
           "fitness_scores"]

FORMAT = "neuroevo-analysis"
VERSION = 1

#: Tag word of the shuffle test's stream, ``SeedSequence([cfg.seed, SHUFFLE_STREAM, seed])``
#: (apart from the task streams ``[seed, generation, TASK_STREAM, episode]``).
SHUFFLE_STREAM = 0x5A0F_F1E5


def shuffle_rng(exp_seed: int, seed: int = 0) -> np.random.Generator:
    """The generator of ``analyze --shuffle``: keyed ``[exp_seed, SHUFFLE_STREAM, seed]``."""
    return np.random.default_rng(np.random.SeedSequence([int(exp_seed), SHUFFLE_STREAM, int(seed)]))

# ---------------------------------------------------------------------------
# motoneuron reassignment
# ---------------------------------------------------------------------------
def motoneuron_gene_index(encoding: Any, assign: Sequence[int]) -> np.ndarray:
    """``(n_genes,)`` int64 ``idx`` with ``new_genes = old_genes[idx]``: the genome
    whose motoneuron that drove unit ``i`` drives unit ``assign[i]``.

    ``assign``: (n_mu,) a permutation of 0..n_mu-1 (the convention of
    :func:`~neuroevo.metrics.recruitment.size_order_assignment`).  Only the
    per-motoneuron genes move (module docstring); encodings other than the
    direct one may provide ``encoding.motoneuron_gene_index(assign)``."""
    own = getattr(encoding, "motoneuron_gene_index", None)
    if callable(own):
        return np.asarray(own(assign), dtype=np.int64)
    unit_genes = getattr(encoding, "unit_gene_index", None)
    if not callable(unit_genes):
        raise UserError(f"permutations: encoding {getattr(encoding, 'name', encoding)!r} does not "
                        f"say how its motoneurons map to motor units (no unit_gene_index)")
    U = np.asarray(unit_genes(), dtype=np.int64)          # (n_mu, k): unit u's motoneuron genes
    a = np.asarray(assign, dtype=np.int64)
    n_mu = U.shape[0]
    if a.shape != (n_mu,) or not np.array_equal(np.sort(a), np.arange(n_mu)):
        raise ValueError(f"assign must be a permutation of 0..{n_mu - 1}, got {a.tolist()}")
    inv = np.argsort(a)                       # new motoneuron j takes old motoneuron inv[j]
    idx = np.arange(encoding.n_genes, dtype=np.int64)
    idx[U] = U[inv]
    return idx


def permute_motoneurons(encoding: Any, genes: np.ndarray, assign: Sequence[int]) -> np.ndarray:
    """``genes`` ``(n_genes,)`` or ``(n, n_genes)`` with the motoneurons reassigned (``assign``)."""
    g = np.asarray(genes, dtype=np.float64)
    return np.ascontiguousarray(g[..., motoneuron_gene_index(encoding, assign)])


# ---------------------------------------------------------------------------
# evaluation
# ---------------------------------------------------------------------------
def _objects(cfg):
    from neuroevo.config import resolve_encoding, resolve_plant

    plant_params = resolve_plant(cfg)
    encoding = resolve_encoding(cfg, plant_params)
    return encoding, plant_params


def _check_genes(encoding, genes) -> np.ndarray:
    g = np.asarray(genes, dtype=np.float64)
    if g.ndim != 1 or g.shape[0] != encoding.n_genes:
        raise UserError(f"genome: {g.shape[-1] if g.ndim else 0} genes, the experiment's encoding "
                        f"{encoding.name!r} has {encoding.n_genes}")
    if not np.all(np.isfinite(g)):
        raise UserError("genome: NaN or infinite genes")
    return g


def as_window(w, duration_s=None):
    """A probe's window ``(t0_s, t1_s)`` as floats, or None (the whole episode)."""
    return None if w is None else (float(w[0]), float(w[1]))


def traced_population(genes2d, encoding, task, plant_params, seed, generation, index_offset, rows):
    """``(metrics, {row: [episode trace, ...]})``: ``genes2d`` ``(n, n_genes)`` evaluated
    on ``task``'s episodes of ``generation`` (global indices from ``index_offset``),
    the rows ``rows`` traced (normalised episode traces, ``episode_trace``)."""
    from neuroevo.sim.episode_trace import episode_trace
    from neuroevo.sim.evaluate import evaluate, task_plant

    m = evaluate(genes2d, encoding, task, plant_params, seed, generation,
                          index_offset=index_offset, trace_individuals=list(rows))
    params = task_plant(task, plant_params)
    out = {}
    for r in rows:
        tr = m.trace[r]
        out[r] = [episode_trace(tr, e, params=params, dt_s=tr["dt_s"]) for e in range(m.n_episodes)]
    return m, out


def fitness_scores(metrics, fitness, n):
    """``(score, fit, terms, diverged)`` of ``n`` individuals' ``metrics`` under the
    experiment's ``fitness`` config: lists of the weighted cost (or the objective vector),
    each individual's fitness terms ``{term: value}`` and 0/1 divergence flags."""
    from neuroevo.config import FITNESS_TERMS
    from neuroevo.evolution.fitness import score_metrics

    s = score_metrics(metrics, fitness, n)
    fit = [float(s.score[i]) if fitness.mode == "weighted" else s.fit[i].tolist() for i in range(n)]
    terms = [{t: float(s.terms[i, k]) for k, t in enumerate(FITNESS_TERMS)} for i in range(n)]
    return s.score.astype(float).tolist(), fit, terms, s.diverged.astype(int).tolist()


def episode_metrics(traces, c0, fmax, hold_w, thr_w):
    """``recruitment_metrics`` of each episode trace (``c0`` (n_mu,) nominal C0 [gf], ``fmax``
    the muscles' maximal force [N], the hold and threshold windows)."""
    return [recruitment_metrics(t, c0_nominal=c0, f_max_N=fmax, hold_window=hold_w,
                                threshold_window=thr_w) for t in traces]


def _evaluate_costs(genes2d, encoding, task, plant_params, seed, generation, index, fitness):
    """Weighted costs ``(n,)`` of several genomes on ``task``'s episodes, each as
    individual ``index`` (the same encoder noise as the original)."""
    from neuroevo.sim.evaluate import evaluate

    if task.encoder_noise_sigma == 0.0:
        m = evaluate(genes2d, encoding, task, plant_params, seed, generation,
                              index_offset=index)
        return fitness_scores(m, fitness, genes2d.shape[0])[0]
    out = []
    for g in genes2d:
        m = evaluate(g[None, :], encoding, task, plant_params, seed, generation,
                              index_offset=index)
        out.append(fitness_scores(m, fitness, 1)[0][0])
    return out


def analyze_genome(cfg, genes, *, probe: Any = "ramp", permutations: int = 0, seed: int = 0,
                   permutation_probe_costs: bool = True, shuffle: int = 0,
                   generation: int = 0, index: int = 0, logged_fitness: Any = None,
                   source: Mapping | None = None, keep_traces: bool = False) -> dict:
    """The recruitment analysis of one genome (module docstring; keys in docs/recruitment.md).

    cfg: an ``ExperimentConfig``; genes: ``(n_genes,)`` of its encoding.
    probe: a :data:`PROBES` name, a probe dict, or None (no probe).
    permutations: K >= 0 random reassignments (0: no permutation test).
    shuffle: K >= 0 shuffles of the motoneurons' gene sets across each muscle's units
    (:func:`shuffle_rng` of ``cfg.seed`` and ``seed``), each re-evaluated on the task,
    reported as fitness losses beside the size-ordered assignment (0: off).
    seed: seed of the random reassignments (``numpy.random.default_rng(seed)``).
    permutation_probe_costs: also evaluate the reassigned genomes on the probe (their
    ``"probe_cost"`` / ``"probe_delta"``; False: left out, the task costs alone).
    generation, index: the task episodes (``task.make_episodes(cfg.seed,
    generation)``) and the global individual index (encoder noise) to evaluate with.
    logged_fitness: the fitness a run log recorded for it (then ``task.matches``
    says whether the re-evaluation reproduces it bit for bit).
    source: where the genome came from (copied into ``genome``).
    keep_traces: also return the episode traces under ``"_traces"`` (not JSON;
    for plots), ``{"task": [...], "probe": [...]}``.
    """
    from neuroevo.sim.evaluate import task_plant

    t_start = time.perf_counter()
    if isinstance(permutations, bool) or not isinstance(permutations, (int, np.integer)) \
            or permutations < 0:
        raise UserError(f"permutations: expected an integer >= 0, got {permutations!r}")
    if isinstance(shuffle, bool) or not isinstance(shuffle, (int, np.integer)) or shuffle < 0:
        raise UserError(f"shuffle: expected an integer >= 0, got {shuffle!r}")
    encoding, plant_params = _objects(cfg)
    g = _check_genes(encoding, genes)
    pr = resolve_probe(probe)
    task = cfg.task
    c0, _ = unit_sizes(task_plant(task, plant_params))
    out: dict[str, Any] = {
        "format": FORMAT, "version": VERSION,
        "genome": {**dict(source or {}), "generation": int(generation), "index": int(index),
                   "genes_sha256": genome_sha256(g), "n_genes": int(g.size),
                   "encoding": encoding.name},
        "experiment": {"name": cfg.name, "seed": int(cfg.seed)},
    }
    traces_kept: dict[str, list] = {}

    # (a) the run's own task
    m, tr = traced_population(g[None, :], encoding, task, plant_params, cfg.seed, generation, index, [0])
    c0, fmax = unit_sizes(task_plant(task, plant_params))
    cost, fit, terms, div = fitness_scores(m, cfg.fitness, 1)
    hold_w = (float(task.settle_s), float(task.duration_s))
    per_ep = episode_metrics(tr[0], c0, fmax, hold_w, None)
    matches = None
    if logged_fitness is not None:
        a = np.asarray(fit[0], dtype=np.float64)
        b = np.asarray(logged_fitness, dtype=np.float64)
        matches = bool(a.shape == b.shape and a.tobytes() == b.tobytes())
    out["plant"] = {"c0_nominal_gf": c0.tolist(), "f_max_N": fmax.tolist(),
                    "unit_names": list(tr[0][0]["unit_names"]),
                    "unit_types": list(tr[0][0]["unit_types"]),
                    "unit_muscle": [int(x) for x in tr[0][0]["unit_muscle"]],
                    "unit_index": list(range(int(c0.size))),
                    "unit_size": (c0 / c0.min()).tolist(),
                    "pool": plant_params.pool}
    out["task"] = {"name": task.name, "task": task.model_dump(mode="json"),
                   "n_episodes": m.n_episodes, "cost": cost[0], "fitness": fit[0],
                   "terms": terms[0], "diverged": div[0], "logged_fitness": logged_fitness,
                   "matches": matches, "hold_window_s": list(hold_w), "threshold_window_s": None,
                   **aggregate_episodes(per_ep), "episodes": per_ep}
    if keep_traces:
        traces_kept["task"] = tr[0]

    # (b) the probe
    out["probe"] = None
    if pr is not None:
        pt = pr["task"]
        pm_, ptr = traced_population(g[None, :], encoding, pt, plant_params, PROBE_SEED, 0, 0, [0])
        pc0, pfmax = unit_sizes(task_plant(pt, plant_params))
        pcost, pfit, pterms, pdiv = fitness_scores(pm_, cfg.fitness, 1)
        pw_hold = as_window(pr["hold_window_s"], pt.duration_s)
        pw_thr = as_window(pr["threshold_window_s"], pt.duration_s)
        pep = episode_metrics(ptr[0], pc0, pfmax, pw_hold, pw_thr)
        out["probe"] = {"name": pr["name"], "description": pr["description"],
                        "task": pr["task_dict"], "n_episodes": pm_.n_episodes,
                        "cost": pcost[0], "fitness": pfit[0], "terms": pterms[0],
                        "diverged": pdiv[0],
                        "hold_window_s": None if pw_hold is None else list(pw_hold),
                        "threshold_window_s": None if pw_thr is None else list(pw_thr),
                        **aggregate_episodes(pep), "settings": pep[0]["settings"]}
        if keep_traces:
            traces_kept["probe"] = ptr[0]

    # (c) Dideriksen et al.'s test
    out["permutations"] = None
    if permutations > 0:
        ref = out["probe"] if out["probe"] is not None else out["task"]
        mus = np.asarray(out["plant"]["unit_muscle"], dtype=np.int64)
        so = size_order_assignment({"muscle1": ref["muscle1"], "muscle2": ref["muscle2"]}, c0, mus)
        rng = np.random.default_rng(int(seed))
        assigns = [so] + [random_assignment(mus, rng) for _ in range(int(permutations))]
        genes_p = np.stack([permute_motoneurons(encoding, g, a) for a in assigns])
        costs = _evaluate_costs(genes_p, encoding, task, plant_params, cfg.seed, generation,
                                index, cfg.fitness)
        pcosts = None
        if out["probe"] is not None and permutation_probe_costs:
            pcosts = _evaluate_costs(genes_p, encoding, pr["task"], plant_params, PROBE_SEED, 0, 0,
                                     cfg.fitness)

        def row(i):
            r = {"assignment": [int(x) for x in assigns[i]], "cost": float(costs[i]),
                 "delta": float(costs[i] - cost[0])}
            if pcosts is not None:
                r["probe_cost"] = float(pcosts[i])
                r["probe_delta"] = float(pcosts[i] - out["probe"]["cost"])
            return r

        rand = [row(i) for i in range(1, len(assigns))]
        rc = np.array([r["cost"] for r in rand])
        out["permutations"] = {
            "k": int(permutations), "seed": int(seed),
            "thresholds_from": "probe" if out["probe"] is not None else "task",
            "original_cost": cost[0],
            "original_probe_cost": None if out["probe"] is None else out["probe"]["cost"],
            "size_order": row(0), "random": rand,
            "random_cost_median": float(np.median(rc)),
            "random_delta_median": float(np.median(rc) - cost[0]),
            "share_random_below_original": float(np.mean(rc < cost[0])),
            "share_random_below_size_order": float(np.mean(rc < costs[0])),
        }
    out["shuffle"] = None
    if shuffle > 0:
        out["shuffle"] = _shuffle_test(out, g, int(shuffle), int(seed), cost[0], c0, encoding,
                                       cfg, task, plant_params, generation, index)
    out["elapsed_s"] = time.perf_counter() - t_start
    if keep_traces:
        out["_traces"] = traces_kept
    return out


def _shuffle_test(out, g, k, seed, cost0, c0, encoding, cfg, task, plant_params, generation,
                  index) -> dict:
    """The generalised Dideriksen test (``docs/recruitment.md``): the size-ordered assignment
    (thresholds of the probe, else the task, as ``permutations``) and ``k`` uniform shuffles
    of the motoneurons within each muscle (:func:`shuffle_rng`), each genome's task cost
    minus the original's (``delta``, the fitness loss: > 0 worse)."""
    ref = out["probe"] if out["probe"] is not None else out["task"]
    mus = np.asarray(out["plant"]["unit_muscle"], dtype=np.int64)
    so = size_order_assignment({"muscle1": ref["muscle1"], "muscle2": ref["muscle2"]}, c0, mus)
    rng = shuffle_rng(cfg.seed, seed)
    assigns = [so] + [random_assignment(mus, rng) for _ in range(k)]
    genes_p = np.stack([permute_motoneurons(encoding, g, a) for a in assigns])
    costs = np.asarray(_evaluate_costs(genes_p, encoding, task, plant_params, cfg.seed,
                                       generation, index, cfg.fitness), dtype=np.float64)
    delta = costs[1:] - cost0
    so_delta = float(costs[0] - cost0)
    return {
        "k": k, "seed": seed, "stream": [int(cfg.seed), SHUFFLE_STREAM, seed],
        "thresholds_from": "probe" if out["probe"] is not None else "task",
        "original_cost": float(cost0),
        "size_order_cost": float(costs[0]), "size_order_delta": so_delta,
        "size_order_assignment": [int(x) for x in so],
        "costs": costs[1:].tolist(), "delta": delta.tolist(),
        "assignments": [[int(x) for x in a] for a in assigns[1:]],
        "delta_median": float(np.median(delta)),
        "share_better": float(np.mean(delta < 0.0)),
        "share_better_than_size_order": float(np.mean(costs[1:] < costs[0])),
    }


# ---------------------------------------------------------------------------
# run folders
# ---------------------------------------------------------------------------
def genome_for_run(run_dir, *, generation: int | None = None, genome_file=None):
    """``(cfg, genes (n_genes,), info)`` of a run folder: its champion
    (:func:`neuroevo.runs.champion.find_champion`: the newest checkpoint's
    hall-of-fame best, in the generation where it was scored; needs a checkpoint),
    the best of ``generation`` (run log), or the genome of ``genome_file`` (another
    encoding or length refused).  ``info``: ``{"source", "run_dir", "path",
    "generation", "index", "logged_fitness"}`` (and ``checkpoint_generation`` for
    the champion).  Bad input raises :class:`UserError`."""
    from neuroevo.runs.champion import find_champion, generation_record, read_records
    from neuroevo.runs.replay import genome_from_file
    from neuroevo.runs.run import load_run_config

    run_dir = Path(run_dir)
    cfg = load_run_config(run_dir)
    info: dict[str, Any] = {"run_dir": str(run_dir), "path": None, "logged_fitness": None}
    if genome_file is not None:
        encoding, _ = _objects(cfg)
        genes = genome_from_file(genome_file, encoding)
        info.update(source="file", path=str(genome_file),
                    generation=int(generation) if generation is not None else 0, index=0)
        return cfg, genes, info
    records = read_records(run_dir)
    if generation is not None:
        rec = generation_record(run_dir, records, generation)
        genes = np.asarray(rec["best"]["genes"], dtype=np.float64)
        info.update(source="generation", generation=int(rec["generation"]),
                    index=int(rec["best"].get("index", 0)), logged_fitness=rec["best"]["fitness"])
        return cfg, genes, info
    champ = find_champion(run_dir, records)                # UserError without a checkpoint
    info.update(source="checkpoint", generation=champ.generation, index=champ.index,
                logged_fitness=champ.logged_fitness,
                checkpoint_generation=champ.checkpoint_generation)
    return cfg, champ.genes, info


def analyze_run(run_dir, *, generation: int | None = None, genome_file=None,
                probe: Any = "ramp", permutations: int = 0, seed: int = 0,
                keep_traces: bool = False, shuffle: int = 0) -> dict:
    """:func:`analyze_genome` of a run folder's genome (:func:`genome_for_run`):
    on the run's task episodes of the genome's generation with its index, so a
    logged best reproduces its logged cost (``task.matches``)."""
    if isinstance(permutations, bool) or not isinstance(permutations, (int, np.integer)) \
            or permutations < 0:
        raise UserError(f"permutations: expected an integer >= 0, got {permutations!r}")
    if isinstance(shuffle, bool) or not isinstance(shuffle, (int, np.integer)) or shuffle < 0:
        raise UserError(f"shuffle: expected an integer >= 0, got {shuffle!r}")
    resolve_probe(probe)                                     # bad names before any work
    cfg, genes, info = genome_for_run(run_dir, generation=generation, genome_file=genome_file)
    src = {k: info[k] for k in ("source", "run_dir", "path")}
    if "checkpoint_generation" in info:
        src["checkpoint_generation"] = info["checkpoint_generation"]
    return analyze_genome(cfg, genes, probe=probe, permutations=permutations, seed=seed,
                          shuffle=shuffle, generation=info["generation"], index=info["index"],
                          logged_fitness=info["logged_fitness"], source=src,
                          keep_traces=keep_traces)


# ---------------------------------------------------------------------------
# text
# ---------------------------------------------------------------------------
def _fmt(x, nd=3):
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}f}" if abs(x) >= 10 ** -nd or x == 0 else f"{x:.2e}"
    return str(x)


def _types(d):
    return " ".join(f"{t} {_fmt(d.get(t))}" for t in TYPE_NAMES if d.get(t) is not None)


def _block(title: str, part: Mapping) -> list[str]:
    lines = [f"{title}: cost {_fmt(part['cost'], 6)}"
             + (f" (diverged episodes: {part['diverged']})" if part.get("diverged") else "")]
    for m in ("muscle1", "muscle2"):
        d = part[m]
        thr = " ".join("-" if x is None else f"{x:.2f}" for x in d["threshold_fraction"])
        lines += [f"  {m}: rho {_fmt(d['rho'])} (null 97.5 % {_fmt(d['rho_null_975'])}), "
                  f"concordance {_fmt(d['concordance'])}, tau_b {_fmt(d.get('tau_b'))} (null 97.5 % "
                  f"{_fmt(d.get('tau_b_null_975'))}), range {_fmt(d.get('recruitment_range'))}, "
                  f"switches/s {_fmt(d['switches_per_s'])}, "
                  f"force CV {_fmt(d['force_cv'])}",
                  f"    pulse share {_types(d['pulse_share'])}; min C0 ratio {_types(d['min_c0_ratio'])}",
                  f"    thresholds [fraction of max force] {thr}"]
    return lines


def summary_text(res: Mapping) -> str:
    """A few lines for the command line (the JSON has everything)."""
    gi = res["genome"]
    src = gi.get("source", "genome")
    where = gi.get("path") or gi.get("run_dir") or ""
    lines = [f"analyze: {where} ({src}), generation {gi['generation']}, individual {gi['index']}, "
             f"genes sha256 {gi['genes_sha256'][:16]}..."]
    t = res["task"]
    head = f"task {t['name']} ({t['n_episodes']} episodes)"
    if t.get("matches") is not None:
        head += f" [logged {_fmt(t['logged_fitness'], 6)}: " \
                f"{'equal bit for bit' if t['matches'] else 'DIFFERENT'}]"
    lines += _block(head, t)
    if res.get("probe"):
        p = res["probe"]
        lines += _block(f"probe {p['name']}", p)
    pm = res.get("permutations")
    if pm:
        so = pm["size_order"]
        lines.append(f"permutations (thresholds from the {pm['thresholds_from']}): original cost "
                     f"{_fmt(pm['original_cost'], 6)}; size order {_fmt(so['cost'], 6)} "
                     f"(delta {so['delta']:+.3g}); {pm['k']} random: median "
                     f"{_fmt(pm['random_cost_median'], 6)} (delta {pm['random_delta_median']:+.3g}),"
                     f" {100 * pm['share_random_below_original']:.0f} % below the original")
    sh = res.get("shuffle")
    if sh:
        lines.append(f"shuffle ({sh['k']}, thresholds from the {sh['thresholds_from']}): size order "
                     f"delta {sh['size_order_delta']:+.3g}; shuffles: median delta "
                     f"{sh['delta_median']:+.3g}, {100 * sh['share_better']:.0f} % better than the "
                     f"original")
    lines.append(f"({res['elapsed_s']:.1f} s)")
    return "\n".join(lines)
