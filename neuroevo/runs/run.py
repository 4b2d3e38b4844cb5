"""Run folders: start a run, resume it exactly, inspect it.

A run folder (every path in it relative, so a copied folder resumes anywhere)::

    config.resolved.yaml   the resolved experiment (read back by ``resume``)
    config.resolved.json   the same as JSON
    checkpoints/           gen_NNNNNN.json + .npz (``neuroevo.runs.checkpoint``)
    runlog.mcap            per-generation statistics and best genome (``neuroevo.runs.runlog``)
    best_genome.json       the hall of fame's best genome (``genomes.io``), at the end

:func:`start_run` and :func:`resume_run` drive an :class:`neuroevo.evolution.loop.Evolution`
generation by generation: after each generation the run log gets its record;
every ``checkpoint.interval`` generations (and after the last) a checkpoint is
written.  ``resume`` refuses a config whose result-affecting keys differ from
the checkpoint's (``config.RESULT_NEUTRAL_KEYS`` may differ: generations,
backend, checkpoint, output, name, description) or a different code version, naming what changed, unless
``force``.
"""
from __future__ import annotations

import copy
import json
import pathlib
import sys
import time
from typing import Callable, Optional

import numpy as np
import yaml

from neuroevo.runs import checkpoint as ck
from neuroevo.config import (ExperimentConfig, FITNESS_TERMS,
                             config_hash, parse_experiment, resolve_encoding, resolve_plant,
                             resolved_dict, validate_dict)
import genomes
from neuroevo.errors import UserError
from neuroevo.evolution.loop import Evolution, GenerationResult, genome_sha256
from neuroevo.runs.inspect import inspect_run, pareto_front  # noqa: F401  (re-exported)
from neuroevo.runs.compat import check_compatible
from neuroevo.runs.lock import run_lock
from neuroevo.runs.signals import RunInterrupted, _Signals, _Stop, _signame

__all__ = ["start_run", "resume_run", "inspect_run", "RunResult", "RunInterrupted", "CONFIG_YAML",
           "CONFIG_JSON", "BEST_GENOME", "load_run_config", "clean_leftovers"]

CONFIG_YAML = "config.resolved.yaml"
CONFIG_JSON = "config.resolved.json"
BEST_GENOME = "best_genome.json"


class RunResult:
    """What a finished (or stopped) run leaves: the evolution and its timings.
    ``recruitment``: with ``start_run(..., keep_recruitment=True)``, the run log's
    ``/generation/recruitment`` messages of every generation, as written
    (``runlog.RunLogWriter.kept_recruitment``); else None."""

    def __init__(self, run_dir: pathlib.Path, evo: Evolution, timings: list[dict],
                 recruitment: Optional[list[dict]] = None):
        self.run_dir = run_dir
        self.evo = evo
        self.timings = timings
        self.recruitment = recruitment


def _write_error(exc: OSError, path) -> UserError:
    """The one-line ``UserError`` of a failed write (``exc.filename`` if set, else ``path``)."""
    where = exc.filename or path
    return UserError(f"{where}: cannot write ({exc.strerror or exc})")


#: Temp and orphan files a killed or failed writer can leave (globs, relative to the run folder).
LEFTOVER_GLOBS = (".config.resolved.yaml.tmp*", ".config.resolved.json.tmp*",
                  ".best_genome.json.*.tmp", "runlog.mcap.*.tmp", "replay.mcap.tmp",
                  "checkpoints/.gen_*.tmp*")


def clean_leftovers(run_dir) -> list[pathlib.Path]:
    """Remove temp files of killed or failed writes and orphan ``gen_*.npz`` (no JSON).

    Only call it holding the run lock (a live writer's temp files look the same).
    Returns the removed paths.
    """
    run_dir = pathlib.Path(run_dir)
    gone = []
    for pattern in LEFTOVER_GLOBS:
        for p in run_dir.glob(pattern):
            try:
                p.unlink()
                gone.append(p)
            except OSError:
                pass
    folder = run_dir / ck.CKPT_DIR
    if folder.is_dir():
        for npz in folder.glob("gen_*.npz"):
            if not npz.with_suffix(".json").exists():
                try:
                    npz.unlink()
                    gone.append(npz)
                except OSError:
                    pass
    return gone


# ---------------------------------------------------------------------------
# building the pieces
# ---------------------------------------------------------------------------
def _build(cfg: ExperimentConfig, encoding=None, evaluator=None):
    """``(encoding, backend)`` of a config; ``encoding``/``evaluator`` may be injected (tests)."""
    import neuroevo.backends as backends
    encoding, spec = _prepare(cfg, encoding)
    return encoding, backends.make_backend(cfg.backend, spec, evaluator=evaluator)


def _prepare(cfg: ExperimentConfig, encoding=None):
    """``(encoding, EvalSpec)`` of a config, before any backend is started."""
    import neuroevo.backends as backends
    if encoding is None:
        plant_params = resolve_plant(cfg)
        encoding = resolve_encoding(cfg, plant_params)
        if encoding is None:
            raise UserError("genomes: no encodings available (the genomes package is incomplete)")
        spec = backends.build_spec(encoding, cfg.task, plant_params, cfg.seed)
    else:
        spec = backends.spec_from_config(cfg)
    return encoding, spec


def _save_config(run_dir: pathlib.Path, cfg: ExperimentConfig) -> None:
    d = resolved_dict(cfg)
    d["output"] = None      # the run folder holds no paths of its own location
    header = ("# Resolved experiment of this run (defaults filled in). `neuroevo resume`\n"
              "# reads this file; only generations, backend, checkpoint, output, name and\n"
              "# description may change between a run and its resume.\n")
    ck.atomic_write_bytes(run_dir / CONFIG_YAML,
                          (header + yaml.safe_dump(d, sort_keys=False)).encode())
    ck.atomic_write_bytes(run_dir / CONFIG_JSON,
                          (json.dumps(d, indent=2, sort_keys=False) + "\n").encode())


def load_run_config(run_dir) -> ExperimentConfig:
    """The config of a run folder (``config.resolved.yaml``), validated."""
    run_dir = pathlib.Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(f"{run_dir}: no such run folder")
    p = run_dir / CONFIG_YAML
    if not p.is_file():
        raise UserError(f"{run_dir}: not a run folder (no {CONFIG_YAML})")
    return parse_experiment(p.read_text(encoding="utf-8"), str(p))


def _metric_dict(metrics) -> dict:
    if hasattr(metrics, "as_dict"):
        return dict(metrics.as_dict())
    if isinstance(metrics, dict):
        return dict(metrics)
    if hasattr(metrics, "_asdict"):
        return dict(metrics._asdict())
    return {k: v for k, v in vars(metrics).items() if isinstance(v, np.ndarray)}


def _log_messages(cfg: ExperimentConfig, res: GenerationResult) -> tuple[dict, dict]:
    rec = res.record
    stats = {
        "terms": {t: rec[t] for t in FITNESS_TERMS},
        "fitness": rec["fitness"],
        "diversity": rec["diversity"],
        "eval_time_s": float(res.timing["eval_s"]),
        "evaluations": rec["evaluations"],
        "nevals": rec["nevals"],
        "diverged": rec["diverged"],
        "best_fitness": rec["best_fitness"],
        "best_sha256": rec["best_sha256"],
    }
    b = res.best
    md = _metric_dict(res.metrics)
    metrics = {k: np.asarray(v)[b].tolist() for k, v in md.items()
               if isinstance(v, np.ndarray) and v.shape[:1] == (res.genes.shape[0],)}
    fit = res.scores.fit[b]
    best = {
        "fitness": float(res.scores.score[b]) if cfg.fitness.mode == "weighted" else fit.tolist(),
        "score": float(res.scores.score[b]),
        "terms": {t: float(res.scores.terms[b, i]) for i, t in enumerate(FITNESS_TERMS)},
        "metrics": metrics,
        "genes": res.genes[b],
        "index": int(b),
    }
    return stats, best


def _recruitment(backend, res: GenerationResult) -> Optional[dict]:
    """The run log's ``/generation/recruitment`` message of the generation's best
    (``neuroevo.runs.recruitment_log``), or None: switched off, or a stand-in evaluator."""
    from neuroevo.backends import default_evaluator
    if getattr(backend, "evaluator", None) is not default_evaluator:
        return None
    from neuroevo.runs.recruitment_log import recruitment_of_best
    return recruitment_of_best(backend.spec, res.genes[res.best], res.generation, res.best)


def _progress(total: int, initial: int, enabled: Optional[bool]):
    from tqdm import tqdm
    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, initial=initial, disable=not enabled, unit="gen",
                dynamic_ncols=True, file=sys.stderr)


def _snapshot(evo: Evolution) -> tuple[int, dict, dict]:
    """``(generation, state, arrays)``: a copy of the evolution's state, safe from later steps."""
    state, arrays = evo.get_state()
    state = dict(state)
    logbook, timings = state.pop("logbook"), state.pop("timings")
    state = copy.deepcopy(state)
    state["logbook"], state["timings"] = list(logbook), list(timings)   # records are not mutated
    return evo.generation, state, {k: np.array(v, copy=True) for k, v in arrays.items()}


def _loop(run_dir: pathlib.Path, cfg: ExperimentConfig, evo: Evolution, backend, writer,
          progress: Optional[bool], on_generation: Optional[Callable] = None,
          sig: Optional[_Signals] = None) -> list[dict]:
    """Generations until ``cfg.generations``; log each, checkpoint every ``interval`` and the last.

    On the first SIGINT/SIGTERM (``sig``) the last complete generation is
    checkpointed (from a snapshot taken when it ended, since the generation
    under way may have changed the state half-way) and :class:`RunInterrupted`
    is raised.  A failed write raises ``UserError`` naming the file and the cause.
    """
    sig = sig if sig is not None else _Signals()
    timings = []
    snap = None           # the last complete generation, when it has no checkpoint yet
    bar = _progress(cfg.generations, evo.generation + 1, progress)
    try:
        while evo.generation + 1 < cfg.generations:
            res = evo.step()
            g = res.generation
            tr0 = time.perf_counter()
            recruit = _recruitment(backend, res) if writer is not None else None
            tr1 = time.perf_counter()
            with sig.protect():
                t0 = time.perf_counter()
                if writer is not None:
                    stats, best = _log_messages(cfg, res)
                    try:
                        writer.write_generation(g, stats, best, recruitment=recruit)
                    except OSError as exc:
                        raise _write_error(exc, writer.path) from None
                t1 = time.perf_counter()
                last = g + 1 == cfg.generations
                if (g + 1) % cfg.checkpoint.interval == 0 or last:
                    write_state(run_dir, cfg, evo)
                    snap = None
                else:
                    snap = _snapshot(evo)
                t2 = time.perf_counter()
            timing = dict(res.timing, log_s=t1 - t0, ckpt_s=t2 - t1, recruit_s=tr1 - tr0)
            timings.append(timing)
            rec = res.record
            bar.set_postfix(best=f"{rec['best_fitness']:.4g}", mean=f"{rec['fitness']['mean']:.4g}",
                            s_per_gen=f"{sum(v for k, v in timing.items() if k != 'gen'):.2f}")
            bar.update(1)
            if on_generation is not None:
                on_generation(res, timing)
    except _Stop as stop:
        bar.close()
        with sig.protect():
            if snap is not None:
                gen, state, arrays = snap
                write_state(run_dir, cfg, None, (gen, state, arrays))
            else:
                done = ck.list_checkpoints(run_dir)
                gen = done[-1][0] if done else -1
        name = _signame(stop.signum)
        if gen < 0:
            msg = f"interrupted by {name} before generation 0 completed: nothing checkpointed"
        else:
            msg = (f"interrupted by {name}: checkpoint of generation {gen} in "
                   f"{run_dir / ck.CKPT_DIR}; continue with `neuroevo resume {run_dir}`")
        raise RunInterrupted(stop.signum, msg, gen) from None
    finally:
        bar.close()
    return timings


def write_state(run_dir: pathlib.Path, cfg: ExperimentConfig, evo: Optional[Evolution],
                snap: Optional[tuple] = None) -> pathlib.Path:
    """Checkpoint the evolution's current state (or ``snap`` of :func:`_snapshot`).

    A failed write raises ``UserError`` naming the file and the cause; the
    checkpoints written before stay intact and no temp file is left.
    """
    gen, state, arrays = snap if snap is not None else (evo.generation, *evo.get_state())
    meta = {"state": state, "config_hash": config_hash(cfg), "config": resolved_dict(cfg),
            "code_version": ck.code_version(), "best_sha256": genome_sha256(arrays["hof_genes"][0]),
            "best_fitness": float(arrays["hof_score"][0])}
    meta["config"]["output"] = None
    try:
        return ck.write_checkpoint(run_dir, gen, meta, arrays, cfg.checkpoint.keep)
    except OSError as exc:
        raise _write_error(exc, run_dir / ck.CKPT_DIR) from None


def _write_best(run_dir: pathlib.Path, encoding, evo: Evolution) -> None:
    """``best_genome.json``: the hall of fame's best, a ``genomes.io`` single-genome file."""
    from genomes import io as gio
    try:
        gio.save_genome(run_dir / BEST_GENOME, encoding, evo.best_genes,
                        fitness=[evo.best_fitness],
                        metadata={"generation": evo.generation,
                                  "sha256": genome_sha256(evo.best_genes),
                                  "fitness": "weighted cost (lower is better)"})
    except OSError as exc:
        raise _write_error(exc, run_dir / BEST_GENOME) from None


def _initial_genomes(cfg: ExperimentConfig, encoding):
    """Genomes of ``cfg.initial_genomes`` ``(k, n_genes)``, or None; refuses another encoding."""
    if not cfg.initial_genomes:
        return None
    from genomes import io as gio
    path = cfg.initial_genomes
    try:
        rec = gio.load_genome(path)
        genes = rec.genes[None, :]
    except gio.GenomeFileError as exc:
        if "holds kind 'population'" not in str(exc):
            raise UserError(f"initial_genomes: {exc}") from None
        rec = gio.load_population(path)
        genes = rec.genes
    if rec.encoding != encoding:
        raise UserError(f"initial_genomes: {path}: genomes of encoding {rec.encoding!r}, "
                        f"but the experiment uses {encoding!r}")
    return np.ascontiguousarray(genes, dtype=np.float64)


def _finish(run_dir, cfg, encoding, evo, backend, writer, progress, on_generation,
            sig=None) -> "RunResult":
    """Run the generation loop to the end, always closing the log (footer) and the backend."""
    try:
        timings = _loop(run_dir, cfg, evo, backend, writer, progress, on_generation, sig)
    except BaseException:
        try:
            if writer is not None:
                writer.close()
        except OSError:
            pass            # e.g. the disk is still full: the first error is the one to report
        finally:
            backend.close()
        raise
    try:
        if writer is not None:
            writer.close()
    except OSError as exc:
        raise _write_error(exc, writer.path) from None
    finally:
        backend.close()
    _write_best(run_dir, encoding, evo)
    return RunResult(run_dir, evo, timings,
                     recruitment=None if writer is None else writer.kept_recruitment)


def _writer(run_dir: pathlib.Path, cfg: ExperimentConfig, resume: bool, keep_up_to=None,
            rebuild=None):
    from neuroevo.runs import runlog
    d = resolved_dict(cfg)
    d["output"] = None
    path = runlog.runlog_path(run_dir)
    try:
        return runlog.RunLogWriter(path, d, resume=resume, keep_up_to=keep_up_to, rebuild=rebuild)
    except OSError as exc:
        raise _write_error(exc, path) from None


def _rebuild_from(meta: dict, cfg: ExperimentConfig, arrays: dict) -> Callable:
    """``rebuild(g) -> (stats, best)`` of generation ``g`` from a checkpoint's logbook.

    The stats message equals the one the run wrote (the logbook record and the
    generation's ``eval_s`` timing are both in the checkpoint).  The generation's
    own best individual is not in a checkpoint, so the best message is marked
    ``"rebuilt": true`` and holds the hall of fame's best as of that generation
    (``fitness``: its weighted cost), with its genes only if the checkpoint's hall
    of fame still has them (else ``genes`` is empty): ``replay`` refuses such a record.
    """
    state = meta["state"]
    records = {int(r["gen"]): r for r in state["logbook"]}
    timings = {int(t["gen"]): t for t in state.get("timings", []) if "gen" in t}
    hof = {genome_sha256(row): row for row in np.asarray(arrays["hof_genes"], dtype=np.float64)}

    def rebuild(g: int):
        rec = records.get(int(g))
        if rec is None:
            return None
        stats = {
            "terms": {t: rec[t] for t in FITNESS_TERMS},
            "fitness": rec["fitness"],
            "diversity": rec["diversity"],
            "eval_time_s": float(timings.get(int(g), {}).get("eval_s", float("nan"))),
            "evaluations": rec["evaluations"],
            "nevals": rec["nevals"],
            "diverged": rec["diverged"],
            "best_fitness": rec["best_fitness"],
            "best_sha256": rec["best_sha256"],
        }
        genes = hof.get(rec["best_sha256"], np.zeros(0))
        best = {"fitness": rec["best_fitness"], "score": rec["best_fitness"], "genes": genes,
                "metrics": {}, "rebuilt": True, "hall_of_fame_sha256": rec["best_sha256"],
                "note": "rebuilt from a checkpoint after the run log lost this generation: "
                        "the hall of fame's best as of this generation, not the generation's own best"}
        return stats, best
    return rebuild


def _warn(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _bounds(encoding):
    return (np.asarray(encoding.lower, dtype=np.float64),
            np.asarray(encoding.upper, dtype=np.float64))


# ---------------------------------------------------------------------------
# public entry points
# ---------------------------------------------------------------------------
def start_run(cfg: ExperimentConfig, run_dir=None, *, progress: Optional[bool] = None,
              encoding=None, evaluator=None, log: bool = True,
              on_generation: Optional[Callable] = None,
              keep_recruitment: bool = False) -> RunResult:
    """Start a new run of ``cfg`` in ``run_dir`` (default ``cfg.run_dir``).

    Holds the run folder's lock (:func:`neuroevo.runs.lock.run_lock`) throughout;
    SIGINT/SIGTERM checkpoint the last complete generation and raise
    :class:`RunInterrupted`.  ``keep_recruitment``: the result also holds the
    recruitment messages the run logged (``RunResult.recruitment``; a study's analysis
    reads them from there instead of from the log).
    """
    run_dir = pathlib.Path(run_dir if run_dir is not None else cfg.run_dir)
    _refuse_existing(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise UserError(f"{run_dir}: exists and is not a folder")
    encoding, spec = _prepare(cfg, encoding)
    initial = _initial_genomes(cfg, encoding)
    with run_lock(run_dir), _Signals() as sig:
        _refuse_existing(run_dir)          # again, now that no other writer can be under way
        clean_leftovers(run_dir)
        return _fresh_in(run_dir, cfg, progress, encoding, spec, initial, evaluator, log,
                         on_generation, sig, keep_recruitment=keep_recruitment)


def _refuse_existing(run_dir: pathlib.Path) -> None:
    if ck.list_checkpoints(run_dir) or (run_dir / CONFIG_YAML).exists():
        raise UserError(f"{run_dir}: already holds a run (continue it with `neuroevo resume "
                        f"{run_dir}`, or choose another --out)")


def _fresh_in(run_dir, cfg, progress, encoding, spec, initial, evaluator, log, on_generation,
              sig, keep_recruitment: bool = False) -> RunResult:
    """Run ``cfg`` from generation 0 in ``run_dir`` (locked; a log already there is replaced)."""
    import neuroevo.backends as backends
    backend = backends.make_backend(cfg.backend, spec, evaluator=evaluator)
    try:
        try:
            _save_config(run_dir, cfg)
        except OSError as exc:
            raise _write_error(exc, run_dir / CONFIG_YAML) from None
        lower, upper = _bounds(encoding)
        evo = Evolution.from_config(cfg, lower, upper, encoding.random_genomes,
                                    backend.evaluate, initial_genes=initial)
        writer = _writer(run_dir, cfg, resume=False) if log else None
        if writer is not None and keep_recruitment:
            writer.kept_recruitment = []
    except BaseException:
        backend.close()
        raise
    return _finish(run_dir, cfg, encoding, evo, backend, writer, progress, on_generation, sig)


def resume_run(run_dir, *, generations: Optional[int] = None, force: bool = False,
               backend: Optional[dict] = None,
               progress: Optional[bool] = None, encoding=None, evaluator=None, log: bool = True,
               warn: Optional[Callable[[str], None]] = None,
               on_generation: Optional[Callable] = None) -> RunResult:
    """Continue the run in ``run_dir`` from its newest valid checkpoint to ``generations``.

    ``backend``: a ``backend`` section (dict) replacing the run's (results do not
    depend on it), e.g. ``{"name": "dask", "workers": 2}``.  Holds the run lock
    throughout and removes the temp files a killed run left.  Generations the run
    log lost (truncated, 0-byte or corrupt ``runlog.mcap``) are written again from
    the checkpoint's logbook, with a warning (see :func:`_rebuild_from`).
    """
    run_dir = pathlib.Path(run_dir)
    warn = warn or _warn
    cfg = load_run_config(run_dir)
    if generations is not None:
        if generations < 1:
            raise UserError(f"generations: expected an integer >= 1, got {generations}")
        cfg = cfg.model_copy(update={"generations": int(generations)})
    if backend is not None:
        d = resolved_dict(cfg)
        d["backend"] = backend
        cfg = validate_dict(d, "backend")
    with run_lock(run_dir), _Signals() as sig:
        clean_leftovers(run_dir)
        if not ck.list_checkpoints(run_dir):
            # stopped before its first checkpoint: everything is deterministic, so starting
            # again from generation 0 is the exact continuation
            warn(f"warning: {run_dir} has no checkpoint yet; running it from generation 0")
            enc, spec = _prepare(cfg, encoding)
            initial = _initial_genomes(cfg, enc)
            return _fresh_in(run_dir, cfg, progress, enc, spec, initial, evaluator, log,
                             on_generation, sig)
        meta, arrays, path = ck.load_latest(run_dir, warn=warn)
        problems = check_compatible(meta, cfg, force)
        for p in problems:
            warn(f"warning: {p} (resuming anyway: --force)")
        done = int(meta["generation"]) + 1
        if done > cfg.generations:
            raise UserError(f"{run_dir}: the checkpoint already holds {done} generations, "
                            f"more than --generations {cfg.generations}")
        encoding, backend = _build(cfg, encoding, evaluator)
        try:
            lower, upper = _bounds(encoding)
            evo = Evolution.from_config(cfg, lower, upper, encoding.random_genomes,
                                        backend.evaluate)
            try:
                evo.set_state(meta["state"], arrays)
            except (KeyError, ValueError, TypeError) as exc:
                raise UserError(f"{path}: checkpoint does not fit this run ({exc})") from None
            if evo.hof_genes.shape[1:] != lower.shape:
                raise UserError(f"{path}: checkpoint genomes have {evo.hof_genes.shape[1]} "
                                f"genes, the encoding has {lower.shape[0]}")
            try:
                _save_config(run_dir, cfg)
            except OSError as exc:
                raise _write_error(exc, run_dir / CONFIG_YAML) from None
            writer = None
            if log:
                writer = _writer(run_dir, cfg, resume=True, keep_up_to=evo.generation,
                                 rebuild=_rebuild_from(meta, cfg, arrays))
                if writer.problem:
                    warn(f"warning: {writer.path}: {writer.problem}; rebuilding it from "
                         f"{ck.CKPT_DIR}/{path.name}")
                if writer.rebuilt:
                    r = writer.rebuilt
                    span = f"{r[0]}-{r[-1]}" if len(r) > 1 else f"{r[0]}"
                    warn(f"warning: {writer.path}: generation{'s' if len(r) > 1 else ''} {span} "
                         f"missing from the run log; written again from {ck.CKPT_DIR}/"
                         f"{path.name} (statistics exact, best genome: the hall of fame's)")
        except BaseException:
            backend.close()
            raise
        return _finish(run_dir, cfg, encoding, evo, backend, writer, progress, on_generation, sig)
