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

import json
import pathlib
import sys
import time
from typing import Callable, Optional

import numpy as np
import yaml

from neuroevo.runs import checkpoint as ck
from neuroevo.config import (ExperimentConfig, RESULT_NEUTRAL_KEYS, FITNESS_TERMS,
                             config_hash, parse_experiment, resolve_encoding, resolve_plant,
                             resolved_dict, validate_dict)
from core.errors import UserError
from neuroevo.evolution.loop import Evolution, GenerationResult, genome_sha256

__all__ = ["start_run", "resume_run", "inspect_run", "RunResult", "CONFIG_YAML",
           "CONFIG_JSON", "BEST_GENOME", "load_run_config"]

CONFIG_YAML = "config.resolved.yaml"
CONFIG_JSON = "config.resolved.json"
BEST_GENOME = "best_genome.json"


class RunResult:
    """What a finished (or stopped) run leaves: the evolution and its timings."""

    def __init__(self, run_dir: pathlib.Path, evo: Evolution, timings: list[dict]):
        self.run_dir = run_dir
        self.evo = evo
        self.timings = timings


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


def _progress(total: int, initial: int, enabled: Optional[bool]):
    from tqdm import tqdm
    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, initial=initial, disable=not enabled, unit="gen",
                dynamic_ncols=True, file=sys.stderr)


def _loop(run_dir: pathlib.Path, cfg: ExperimentConfig, evo: Evolution, backend, writer,
          progress: Optional[bool], on_generation: Optional[Callable] = None) -> list[dict]:
    timings = []
    bar = _progress(cfg.generations, evo.generation + 1, progress)
    try:
        while evo.generation + 1 < cfg.generations:
            res = evo.step()
            g = res.generation
            t0 = time.perf_counter()
            if writer is not None:
                stats, best = _log_messages(cfg, res)
                writer.write_generation(g, stats, best)
            t1 = time.perf_counter()
            last = g + 1 == cfg.generations
            if (g + 1) % cfg.checkpoint.interval == 0 or last:
                write_state(run_dir, cfg, evo)
            t2 = time.perf_counter()
            timing = dict(res.timing, log_s=t1 - t0, ckpt_s=t2 - t1)
            timings.append(timing)
            rec = res.record
            bar.set_postfix(best=f"{rec['best_fitness']:.4g}", mean=f"{rec['fitness']['mean']:.4g}",
                            s_per_gen=f"{sum(v for k, v in timing.items() if k != 'gen'):.2f}")
            bar.update(1)
            if on_generation is not None:
                on_generation(res, timing)
    finally:
        bar.close()
    return timings


def write_state(run_dir: pathlib.Path, cfg: ExperimentConfig, evo: Evolution) -> pathlib.Path:
    """Checkpoint the evolution's current state into ``run_dir/checkpoints``."""
    state, arrays = evo.get_state()
    meta = {"state": state, "config_hash": config_hash(cfg), "config": resolved_dict(cfg),
            "code_version": ck.code_version(), "best_sha256": genome_sha256(evo.best_genes),
            "best_fitness": evo.best_fitness}
    meta["config"]["output"] = None
    return ck.write_checkpoint(run_dir, evo.generation, meta, arrays, cfg.checkpoint.keep)


def _write_best(run_dir: pathlib.Path, encoding, evo: Evolution) -> None:
    """``best_genome.json``: the hall of fame's best, a ``genomes.io`` single-genome file."""
    from genomes import io as gio
    gio.save_genome(run_dir / BEST_GENOME, encoding, evo.best_genes,
                    fitness=[evo.best_fitness],
                    metadata={"generation": evo.generation, "sha256": genome_sha256(evo.best_genes),
                              "fitness": "weighted cost (lower is better)"})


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


def _finish(run_dir, cfg, encoding, evo, backend, writer, progress, on_generation) -> "RunResult":
    """Run the generation loop to the end, always closing the log and the backend."""
    try:
        timings = _loop(run_dir, cfg, evo, backend, writer, progress, on_generation)
    finally:
        if writer is not None:
            writer.close()
        backend.close()
    _write_best(run_dir, encoding, evo)
    return RunResult(run_dir, evo, timings)


def _writer(run_dir: pathlib.Path, cfg: ExperimentConfig, resume: bool, keep_up_to=None):
    from neuroevo.runs import runlog
    d = resolved_dict(cfg)
    d["output"] = None
    return runlog.RunLogWriter(runlog.runlog_path(run_dir), d, resume=resume,
                               keep_up_to=keep_up_to)


def _bounds(encoding):
    return (np.asarray(encoding.lower, dtype=np.float64),
            np.asarray(encoding.upper, dtype=np.float64))


# ---------------------------------------------------------------------------
# public entry points
# ---------------------------------------------------------------------------
def start_run(cfg: ExperimentConfig, run_dir=None, *, progress: Optional[bool] = None,
              encoding=None, evaluator=None, log: bool = True,
              on_generation: Optional[Callable] = None) -> RunResult:
    """Start a new run of ``cfg`` in ``run_dir`` (default ``cfg.run_dir``)."""
    run_dir = pathlib.Path(run_dir if run_dir is not None else cfg.run_dir)
    if ck.list_checkpoints(run_dir) or (run_dir / CONFIG_YAML).exists():
        raise UserError(f"{run_dir}: already holds a run (continue it with `neuroevo resume "
                        f"{run_dir}`, or choose another --out)")
    if run_dir.exists() and not run_dir.is_dir():
        raise UserError(f"{run_dir}: exists and is not a folder")
    return _fresh_in(run_dir, cfg, progress, encoding, evaluator, log, on_generation,
                     resume_log=False)


def _fresh_in(run_dir, cfg, progress, encoding, evaluator, log, on_generation,
              resume_log=True) -> RunResult:
    """Run ``cfg`` from generation 0 in ``run_dir`` (a log already there is emptied)."""
    import neuroevo.backends as backends
    encoding, spec = _prepare(cfg, encoding)
    initial = _initial_genomes(cfg, encoding)
    backend = backends.make_backend(cfg.backend, spec, evaluator=evaluator)
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        backend.close()
        raise UserError(f"{run_dir}: cannot create the run folder ({exc.strerror})") from None
    _save_config(run_dir, cfg)
    lower, upper = _bounds(encoding)
    evo = Evolution(cfg, lower, upper, encoding.random_genomes, backend.evaluate,
                    initial_genes=initial)
    writer = None
    if log:
        writer = _writer(run_dir, cfg, resume=True, keep_up_to=-1) if resume_log \
            else _writer(run_dir, cfg, resume=False)
    return _finish(run_dir, cfg, encoding, evo, backend, writer, progress, on_generation)


def _diff(a, b, prefix="") -> list[str]:
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if not prefix and k in RESULT_NEUTRAL_KEYS:
                continue
            p = f"{prefix}{k}"
            if k not in a:
                out.append(f"{p}: (absent) -> {json.dumps(b[k])}")
            elif k not in b:
                out.append(f"{p}: {json.dumps(a[k])} -> (absent)")
            else:
                out.extend(_diff(a[k], b[k], p + "."))
    elif a != b:
        out.append(f"{prefix[:-1]}: {json.dumps(a)} -> {json.dumps(b)}")
    return out


def check_compatible(meta: dict, cfg: ExperimentConfig, force: bool) -> list[str]:
    """Reasons the checkpoint ``meta`` cannot be resumed under ``cfg`` (raises unless ``force``)."""
    problems = []
    if meta["config_hash"] != config_hash(cfg):
        changed = _diff(meta["config"], resolved_dict(cfg)) or ["(config hash differs)"]
        problems.append("config changed since the checkpoint: " + "; ".join(changed[:4])
                        + (f"; and {len(changed) - 4} more" if len(changed) > 4 else ""))
    cv_old, cv_new = meta["code_version"], ck.code_version()
    if cv_old.get("sha256") != cv_new["sha256"]:
        old_s, new_s = cv_old.get("sources", {}), cv_new["sources"]
        files = sorted(f for f in set(old_s) | set(new_s) if old_s.get(f) != new_s.get(f))
        what = []
        if cv_old.get("package") != cv_new["package"]:
            what.append(f"package {cv_old.get('package')} -> {cv_new['package']}")
        if files:
            what.append("changed sources: " + ", ".join(files[:5])
                        + (f" and {len(files) - 5} more" if len(files) > 5 else ""))
        problems.append("code version changed since the checkpoint: " + ("; ".join(what) or "?"))
    if problems and not force:
        raise UserError("resume refused: " + " | ".join(problems) + " (use --force to resume anyway)")
    return problems


def resume_run(run_dir, *, generations: Optional[int] = None, force: bool = False,
               backend: Optional[dict] = None,
               progress: Optional[bool] = None, encoding=None, evaluator=None, log: bool = True,
               warn: Optional[Callable[[str], None]] = None,
               on_generation: Optional[Callable] = None) -> RunResult:
    """Continue the run in ``run_dir`` from its newest valid checkpoint to ``generations``.

    ``backend``: a ``backend`` section (dict) replacing the run's (results do not
    depend on it), e.g. ``{"name": "dask", "workers": 2}``.
    """
    run_dir = pathlib.Path(run_dir)
    cfg = load_run_config(run_dir)
    if generations is not None:
        if generations < 1:
            raise UserError(f"--generations: expected an integer >= 1, got {generations}")
        cfg = cfg.model_copy(update={"generations": int(generations)})
    if backend is not None:
        d = resolved_dict(cfg)
        d["backend"] = backend
        cfg = validate_dict(d, "--backend")
    if not ck.list_checkpoints(run_dir):
        # stopped before its first checkpoint: everything is deterministic, so starting
        # again from generation 0 is the exact continuation
        print(f"warning: {run_dir} has no checkpoint yet; running it from generation 0",
              file=sys.stderr)
        return _fresh_in(run_dir, cfg, progress, encoding, evaluator, log, on_generation)
    meta, arrays, path = ck.load_latest(run_dir, warn=warn)
    problems = check_compatible(meta, cfg, force)
    for p in problems:
        print(f"warning: {p} (resuming anyway: --force)", file=sys.stderr)
    done = int(meta["generation"]) + 1
    if done > cfg.generations:
        raise UserError(f"{run_dir}: the checkpoint already holds {done} generations, "
                        f"more than --generations {cfg.generations}")
    encoding, backend = _build(cfg, encoding, evaluator)
    lower, upper = _bounds(encoding)
    evo = Evolution(cfg, lower, upper, encoding.random_genomes, backend.evaluate)
    try:
        evo.set_state(meta["state"], arrays)
    except (KeyError, ValueError, TypeError) as exc:
        backend.close()
        raise UserError(f"{path}: checkpoint does not fit this run ({exc})") from None
    if evo.hof_genes.shape[1:] != lower.shape:
        backend.close()
        raise UserError(f"{path}: checkpoint genomes have {evo.hof_genes.shape[1]} genes, "
                        f"the encoding has {lower.shape[0]}")
    _save_config(run_dir, cfg)
    writer = _writer(run_dir, cfg, resume=True, keep_up_to=evo.generation) if log else None
    return _finish(run_dir, cfg, encoding, evo, backend, writer, progress, on_generation)


def inspect_run(run_dir, warn: Optional[Callable[[str], None]] = None) -> dict:
    """Summary of a run's newest valid checkpoint (what ``neuroevo inspect --json`` prints)."""
    run_dir = pathlib.Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(f"{run_dir}: no such run folder")
    meta, arrays, path = ck.load_latest(run_dir, warn=warn)
    st = meta["state"]
    hof = arrays["hof_genes"]
    best = hof[0]
    last = st["logbook"][-1] if st["logbook"] else {}
    info = {
        "run_dir": str(run_dir),
        "checkpoint": f"{ck.CKPT_DIR}/{path.name}",
        "generation": int(meta["generation"]),
        "generations": int(meta["config"].get("generations", 0)),
        "algorithm": st["algorithm"],
        "evaluations": int(st["evaluations"]),
        "best_fitness": float(arrays["hof_score"][0]),
        "best_genome_sha256": genome_sha256(best),
        "best_terms": {t: float(arrays["hof_terms"][0, i]) for i, t in enumerate(FITNESS_TERMS)},
        "n_genes": int(best.shape[0]),
        "population_mean_fitness": last.get("fitness", {}).get("mean"),
        "config_hash": meta["config_hash"],
        "code_version": meta["code_version"].get("sha256"),
    }
    fit_cfg = meta["config"].get("fitness", {})
    if fit_cfg.get("mode") == "multiobjective":
        f = np.asarray(arrays["pop_fit"], dtype=np.float64)
        le = (f[:, None, :] <= f[None, :, :]).all(axis=2)
        lt = (f[:, None, :] < f[None, :, :]).any(axis=2)
        dominated = (le & lt).any(axis=0)            # some j dominates i
        front = f[~dominated]
        names = fit_cfg.get("objectives") or [
            t for t in FITNESS_TERMS if fit_cfg.get("weights", {}).get(t, 0) > 0]
        info["objectives"] = list(names)
        info["pareto_front"] = front[np.lexsort(front.T[::-1])].tolist()
    return info
