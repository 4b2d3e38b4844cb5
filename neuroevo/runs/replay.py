"""Replay: re-simulate a run's best genome and write ``replay.mcap`` for Foxglove.

The log's format (topics, schemas, metadata) and its writers are in
:mod:`neuroevo.runs.replay_log`.

``replay_run(run_dir, generation=None, out=None, plots_dir=None) -> ReplayResult``
does the whole replay of a run folder (see its docstring); the result holds the
replayed episodes (``ReplayResult.episodes``, ``neuroevo.runs.episode.Episode``).
With ``chunk_s`` it streams the log instead (bounded memory, the same bytes, no
episodes kept); ``neuroevo replay`` without ``--plots`` streams with
:data:`STREAM_CHUNK_S`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from neuroevo.view import foxglove as fx
from neuroevo.errors import UserError
from neuroevo.evolution.loop import genome_sha256
from neuroevo.runs.champion import same_bits
from neuroevo.runs.replay_log import ReplayLogWriter, write_replay_mcap

REPLAY_FILENAME = "replay.mcap"
#: seconds of episode per range when ``neuroevo replay`` streams its log (``replay_run``'s
#: ``chunk_s``): 1000 plant steps of 10 ms, a trace of about 1 MB per episode
STREAM_CHUNK_S = 10.0

# ---------------------------------------------------------------------------
# Replaying a run folder
# ---------------------------------------------------------------------------
@dataclass
class ReplayResult:
    """What ``replay_run`` did.

    ``path``: the replay MCAP (None when none was written); ``generation``: the generation whose best was
    replayed; ``index``: its index in that generation's population (the global
    individual index its random streams are keyed by); ``fitness``: replayed
    fitness (float, or list for multi-objective runs), computed by
    ``neuroevo.evolution.fitness.score_metrics`` from the replayed metrics exactly as the
    generation loop does; ``logged_fitness``: the run log's; ``matches``: the two
    are equal bit for bit; ``genes_sha256``; ``n_episodes``, ``n_steps`` (per
    episode); ``counts``: messages per topic; ``plots``: PNGs written."""

    path: Path
    generation: int
    index: int
    fitness: Any
    logged_fitness: Any
    matches: bool | None
    genes_sha256: str
    n_episodes: int
    n_steps: int
    counts: dict = field(default_factory=dict)
    plots: list = field(default_factory=list)
    #: the replayed episodes (``neuroevo.runs.episode.Episode``), one per episode
    episodes: list = field(default_factory=list)
    #: one line when the replay could not be checked against the run log (or is not
    #: the checkpoint's best), else None
    note: str | None = None

    def summary(self) -> str:
        """A few lines for the command line."""
        same = ("equal bit for bit" if self.matches else "no logged fitness (a genome file)"
                if self.matches is None else "DIFFERENT (not reproduced)")
        lines = [f"replay: {self.path}",
                 f"  generation {self.generation}, individual {self.index}, genes sha256 "
                 f"{self.genes_sha256[:16]}...",
                 f"  {self.n_episodes} episodes x {self.n_steps} steps, "
                 f"{sum(self.counts.values())} messages on {len(self.counts)} topics",
                 f"  fitness {self.fitness!r} (logged {self.logged_fitness!r}): {same}"]
        if self.note and self.logged_fitness is None:      # the run's best, not in the log
            same = ("not checked against the run log" if self.matches is None else
                    "equal bit for bit to the checkpoint's score (the run log lacks its record)")
            lines[-1] = f"  fitness {self.fitness!r}: {same}"
        if self.plots:
            lines.append(f"  plots: {len(self.plots)} PNGs in {Path(self.plots[0]).parent}")
        return "\n".join(lines)


def default_traced_evaluator(spec, genes: np.ndarray, generation: int, index_offset: int):
    """``(metrics, trace)`` of ``genes`` ``(1, n_genes)`` by ``neuroevo.sim.evaluate`` with
    the trace of individual 0 requested; the same encoding/task/plant objects as the
    generation loop's backend (``backends.built_objects``)."""
    from neuroevo.backends import built_objects
    from neuroevo.sim.evaluate import evaluate

    encoding, task, plant_params = built_objects(spec)
    m = evaluate(genes, encoding, task, plant_params, spec.seed, generation,
                 index_offset=index_offset, trace_individuals=[0])
    return m, getattr(m, "trace", None)


def _individual_trace(trace: Any) -> Any:
    """The trace of the one traced individual, whatever container holds it."""
    if isinstance(trace, Mapping) and "theta" not in trace:
        if 0 in trace:
            return trace[0]
        if len(trace) == 1:
            return next(iter(trace.values()))
    if isinstance(trace, (list, tuple)):
        return trace[0]
    return trace


def select_record(run_dir: Path, records: list[dict], generation: int | None) -> dict:
    """The run-log record to replay: generation ``generation``'s best, or the run's champion.

    The champion is :func:`neuroevo.runs.champion.find_champion`'s (the newest valid
    checkpoint's hall-of-fame best, in the generation where it was scored): its
    record is the run log's, or, if the log lacks it, one made from the checkpoint
    (its genes; ``fitness`` None; ``"note"`` saying why the replay cannot be
    checked against the log; ``"checkpoint_score"``, the weighted cost the
    checkpoint holds).  Without a valid checkpoint there is no champion: the logged
    best of lowest cost is taken, with a note saying so.
    """
    from neuroevo.runs.champion import find_champion, generation_record

    if generation is not None:
        return generation_record(run_dir, records, generation)
    try:
        champ = find_champion(run_dir, records, warn=lambda _m: None)
    except UserError:
        champ = None
    logged = [r for r in records if not r["best"].get("rebuilt")]
    if champ is None:
        if not logged:
            raise UserError(f"{run_dir}: no valid checkpoint and no logged best genome to replay")
        scalar = [r for r in logged if np.ndim(r["best"].get("score", r["best"]["fitness"])) == 0]
        pick = min(scalar, key=lambda r: (r["best"].get("score", r["best"]["fitness"]),
                                          r["generation"])) if scalar else logged[-1]
        return dict(pick, note=f"{run_dir} has no valid checkpoint: replayed the run log's "
                               f"lowest-cost best (generation {pick['generation']}), which may not "
                               f"be the run's best")
    if champ.note is None:
        return next(r for r in logged if r["generation"] == champ.generation)
    return {"generation": champ.generation, "checkpoint_score": champ.score,
            "best": {"genes": champ.genes.tolist(), "genes_sha256": champ.genes_sha256,
                     "fitness": None, "index": champ.index},
            "note": champ.note}


def genome_from_file(path: str | os.PathLike, encoding: Any) -> np.ndarray:
    """``(n_genes,)`` genes of a single-genome file (``genomes.io``) for ``encoding``;
    a file of another encoding (or parameters, or length) raises ``UserError``."""
    from genomes import io as gio

    rec = gio.load_genome(path)           # GenomeFileError (a UserError) on a bad file
    if rec.encoding != encoding:
        a, b = rec.encoding.to_dict(), encoding.to_dict()
        diff = ", ".join(f"{k} {a.get(k)!r} (run: {b.get(k)!r})"
                         for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k))
        raise UserError(f"{path}: a genome of encoding {rec.encoding.name!r} with "
                        f"{rec.encoding.n_genes} genes, the run's has {encoding.n_genes}"
                        + (f"; differs in {diff}" if diff else f" ({encoding.name!r})"))
    return np.ascontiguousarray(rec.genes, dtype=np.float64)


def replay_run(run_dir: str | os.PathLike, generation: int | None = None,
               out: str | os.PathLike | None = None, plots_dir: str | os.PathLike | None = None,
               *, traced_evaluator=None, genome_file: str | os.PathLike | None = None,
               genes: np.ndarray | None = None, write_log: bool = True,
               chunk_s: float | None = None) -> ReplayResult:
    """Re-simulate a run's best genome, write its replay log (and plots), return what it replayed.

    ``generation`` None replays the run's champion (``neuroevo.runs.champion``: the
    newest checkpoint's hall-of-fame best, in the generation where it was scored;
    without a checkpoint, the logged best with the lowest cost); an int replays the
    best of that generation. The genome is evaluated on the episodes of that
    generation (``task.make_episodes(seed, generation)``, the same as during the
    run) with the global individual index it had then, so the replayed fitness
    equals the logged one bit for bit (``ReplayResult.matches``).

    ``out``: the MCAP file (default ``RUN_DIR/replay.mcap``); ``write_log`` False
    writes none (``ReplayResult.path`` None); ``plots_dir``: if given,
    ``neuroevo.view.plots.make_plots`` of the episodes and the run log.
    ``traced_evaluator(spec, genes (1, n), generation, index_offset) -> (metrics,
    trace)`` replaces ``neuroevo.sim.evaluate`` (tests). ``genome_file`` (a genome
    file of the run's encoding, else ``UserError``) or ``genes`` ``(n_genes,)``:
    replay that genome instead, on the episodes of ``generation`` (default 0) as
    individual 0; no logged fitness to compare (``matches`` None). Bad input (not a
    run folder, no run log, unknown generation) raises ``UserError``.
    ``ReplayResult.episodes``: the replayed episodes (:class:`neuroevo.runs.episode.Episode`).

    ``chunk_s`` (seconds of episode, > 0; None, the default: off): stream the log
    instead of holding the whole trace: the genome is scored by ``evaluate`` without a
    trace, then re-simulated ``chunk_s`` seconds at a time
    (:func:`neuroevo.sim.trace_stream.trace_stream`, the same bits), each range's messages
    written (:class:`ReplayLogWriter`) before the next is computed, so memory does not
    grow with the episode; the file is byte-identical to the one-shot replay's (tested).
    It needs the log and no plots (else the one-shot replay runs), and keeps no episodes
    (``ReplayResult.episodes`` empty).
    """
    from neuroevo.metrics.recruitment import unit_sizes
    from neuroevo.backends import built_objects, spec_from_config
    from neuroevo.config import FITNESS_TERMS
    from neuroevo.evolution.fitness import score_metrics
    from neuroevo.runs.episode import Episode
    from neuroevo.runs.run import load_run_config
    from neuroevo.runs.runlog import read_generations, runlog_path
    from neuroevo.sim.episode_trace import episode_trace
    from neuroevo.sim.evaluate import task_plant
    from neuroevo.sim.tasks import make_task
    from plant import PlantParams

    run_dir = Path(run_dir)
    cfg = load_run_config(run_dir)
    log_path = runlog_path(run_dir)
    if not log_path.is_file():
        raise UserError(f"{run_dir}: no run log ({log_path.name}) to replay from")
    try:
        records = read_generations(log_path)
    except ValueError as exc:
        raise UserError(f"{log_path}: unreadable run log ({exc})") from None
    spec = spec_from_config(cfg)
    given = genome_file is not None or genes is not None
    if genome_file is not None and genes is not None:
        raise UserError("genome_file and genes: give one of them, not both")
    if given:
        encoding = built_objects(spec)[0]
        if genome_file is not None:
            g = genome_from_file(genome_file, encoding)
        else:
            g = np.ascontiguousarray(genes, dtype=np.float64)
            if g.shape != (encoding.n_genes,) or not np.all(np.isfinite(g)):
                raise UserError(f"genes: expected {encoding.n_genes} finite genes (the run's "
                                f"encoding {encoding.name!r}), got shape {g.shape}")
        genes2d = g[None, :]
        gen, index, best = int(generation or 0), 0, {"fitness": None}
        sha = genome_sha256(genes2d[0])
    else:
        rec = select_record(run_dir, records, generation)
        best = rec["best"]
        gen = int(rec["generation"])
        index = int(best.get("index", 0))
        genes2d = np.asarray(best["genes"], dtype=np.float64)[None, :]
        sha = genome_sha256(genes2d[0])
        if sha != best["genes_sha256"]:
            raise UserError(f"{log_path}: generation {gen}: the logged genes do not match their sha256")

    if chunk_s is not None and not (isinstance(chunk_s, (int, float)) and math.isfinite(chunk_s)
                                    and chunk_s > 0):
        raise UserError(f"chunk_s: expected a number of seconds > 0, got {chunk_s!r}")
    stream = chunk_s is not None and traced_evaluator is None and write_log and plots_dir is None
    if stream:
        from neuroevo.backends import built_objects
        from neuroevo.sim.evaluate import evaluate

        s_encoding, s_task, s_plant = built_objects(spec)
        metrics = evaluate(genes2d, s_encoding, s_task, s_plant, spec.seed, gen, index_offset=index)
        trace = None
    else:
        evaluate_fn = traced_evaluator or default_traced_evaluator
        metrics, trace = evaluate_fn(spec, genes2d, gen, index)
        if trace is None:
            raise RuntimeError("the evaluator returned no trace for the replayed individual")
    scores = score_metrics(metrics, cfg.fitness, 1)
    replayed = float(scores.score[0]) if cfg.fitness.mode == "weighted" else scores.fit[0].tolist()
    logged = best["fitness"]
    matches = None if given else same_bits(replayed, logged)
    note = None if given else rec.get("note")
    if not given and logged is None:         # the run's best, missing from the log
        matches = True if same_bits(float(scores.score[0]), rec["checkpoint_score"]) else None
        if matches:
            note = note.split("; replayed it")[0] + ("; its replayed weighted cost equals the "
                                                     "checkpoint's bit for bit")

    task = make_task(dict(spec.task))
    plant_params = PlantParams.from_dict(dict(spec.plant))
    episodes = task.make_episodes(spec.seed, gen, float(plant_params.dt_s),
                                  plant=task_plant(task, plant_params))  # loads need the plant
    if episodes.plant_overrides:
        plant_params = type(plant_params).from_dict({**plant_params.to_dict(),
                                                     **episodes.plant_overrides})
    traces: list = []
    eps: list = []
    if not stream:
        ind = _individual_trace(trace)
        traces = [episode_trace(ind, e, params=plant_params, dt_s=episodes.dt,
                                target=None if _has(ind, "target") else episodes.target[e])
                  for e in range(episodes.n_episodes)]
        size, fmax = unit_sizes(plant_params)
        terms = {t: float(scores.terms[0, k]) for k, t in enumerate(FITNESS_TERMS)}
        hold = (float(task.settle_s), float(task.duration_s)) if hasattr(task, "settle_s") else None
        eps = [Episode.from_trace(tr, unit_size_c0_gf=size, muscle_f_max_N=fmax,
                                  fitness_terms=terms, fitness=replayed, hold_window_s=hold,
                                  episode=e, generation=gen, index=index)
               for e, tr in enumerate(traces)]
    out_path, counts = None, {}
    if write_log:
        out_path = Path(out) if out is not None else run_dir / REPLAY_FILENAME
        meta = {"run_dir": str(run_dir), "generation": gen, "index": index,
                "fitness": repr(replayed), "logged_fitness": repr(logged), "matches": matches,
                "genes_sha256": sha, "seed": spec.seed, "task": task.name,
                "episodes": episodes.n_episodes, "dt_s": repr(episodes.dt)}
        geometry = fx.LimbGeometry.from_params(plant_params)
        try:
            if stream:
                counts = _stream_replay(out_path, geometry, meta, metrics, genes2d, s_encoding,
                                        s_task, s_plant, spec.seed, gen, index, float(chunk_s),
                                        plant_params, episodes.dt)
            else:
                counts = write_replay_mcap(out_path, traces, geometry, meta)
        except OSError as exc:
            raise UserError(f"{out_path}: cannot write the replay log ({exc.strerror})") from None
    plots: list = []
    if plots_dir is not None:
        from neuroevo.view.plots import make_plots
        try:
            plots = make_plots(traces, records, plots_dir)
        except OSError as exc:
            raise UserError(f"{plots_dir}: cannot write the plots ({exc.strerror or exc})") from None
    return ReplayResult(path=out_path, generation=gen, index=index, fitness=replayed,
                        logged_fitness=logged, matches=matches, genes_sha256=sha,
                        n_episodes=episodes.n_episodes, n_steps=episodes.n_steps,
                        counts=counts, plots=plots, note=note, episodes=eps)


def _stream_replay(out_path, geometry, meta, metrics, genes2d, encoding, task, plant, seed, gen,
                   index, chunk_s, plant_params, dt) -> dict:
    """Write the replay log of ``genes2d`` ``chunk_s`` seconds of episode at a time
    (``replay_run``'s ``chunk_s``); check that the chunked run scores as ``metrics``."""
    from neuroevo.sim.episode_trace import episode_trace
    from neuroevo.sim.trace_stream import trace_stream

    chunk_steps = max(1, int(round(chunk_s / float(dt))))
    ts = trace_stream(genes2d, encoding, task, plant, seed, gen, index_offset=index,
                      chunk_steps=chunk_steps)
    with ReplayLogWriter(out_path, geometry, meta) as w:
        current = 0
        for e, k0, tr in ts:
            while current < e:
                w.end_episode()
                current += 1
            w.write_steps(episode_trace(tr, 0, params=plant_params, dt_s=dt), k0)
        if not ts.metrics().equal(metrics):  # pragma: no cover - would be a kernel bug
            raise RuntimeError("the chunked traced run differs from the evaluation")
    return w.counts


def _has(src: Any, key: str) -> bool:
    if isinstance(src, Mapping):
        return src.get(key) is not None
    return getattr(src, key, None) is not None
