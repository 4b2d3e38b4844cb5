"""The public Python API (``import neuroevo as ne``): experiments, runs, episodes, recruitment.

::

    import neuroevo as ne
    run = ne.load_run("runs/demo")            # a Run (after mne.io.read_raw: an object back)
    run.history["best_fitness"]               # per generation, a NumPy record array
    champ = run.champion()                    # genes, generation, index, score
    ep = run.replay()[0]                      # Episodes: arrays with units in their names
    ne.recruitment(ep)["muscle1"]["rho"]
    ne.plot.raster(ep, ax=ax)                 # draws into your Axes, returns it

``load_config(path_or_dict, overrides=None)`` validates an experiment;
``evolve(config, run_dir=None, generations=None)`` runs it and returns its Run;
``load_run(path)`` opens a run folder.  Bad input raises ``ValueError`` (the
project's ``UserError``) naming the parameter or the file.  Nothing here prints,
exits or reads ``argparse`` namespaces: the command line (``neuroevo.cli``) sits on
top of these same functions.
"""
from __future__ import annotations

import os
import pathlib
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from neuroevo.errors import UserError
from neuroevo.config import FITNESS_TERMS, ExperimentConfig, load_experiment, validate_dict
from neuroevo.runs import checkpoint as ck
from neuroevo.runs.champion import Champion, find_champion, generation_record, read_records
from neuroevo.runs.episode import Episode

__all__ = ["Run", "Episode", "Champion", "load_run", "load_config", "evolve", "recruitment",
           "history_array"]


def load_config(path_or_dict: str | os.PathLike | Mapping | ExperimentConfig,
                overrides: Optional[Mapping[str, Any]] = None) -> ExperimentConfig:
    """An experiment's validated config from a YAML file, a dict or a config.

    ``overrides``: dotted keys set first (``{"population": 8, "task.duration_s": 2.0}``),
    as the CLI's ``--set``.  Bad input: ``ValueError`` naming the key."""
    from neuroevo.config import apply_overrides, resolved_dict

    if overrides is not None and not isinstance(overrides, Mapping):
        raise UserError(f"overrides: expected a mapping of dotted keys to values, got "
                        f"{type(overrides).__name__}")
    if isinstance(path_or_dict, ExperimentConfig):
        if not overrides:
            return path_or_dict
        return validate_dict(apply_overrides(resolved_dict(path_or_dict), dict(overrides)),
                             "<config>")
    if isinstance(path_or_dict, Mapping):
        data = dict(path_or_dict)
        if overrides:
            data = apply_overrides(data, dict(overrides))
        return validate_dict(data, "<dict>")
    if isinstance(path_or_dict, (str, os.PathLike)):
        return load_experiment(path_or_dict, dict(overrides) if overrides else None)
    raise UserError(f"path_or_dict: expected a YAML path, a dict or an ExperimentConfig, got "
                    f"{type(path_or_dict).__name__}")


def evolve(config: str | os.PathLike | Mapping | ExperimentConfig,
           run_dir: str | os.PathLike | None = None, *, generations: Optional[int] = None,
           progress: bool = False) -> "Run":
    """Run an experiment (a config, a dict or a YAML path) into ``run_dir`` (default:
    the config's ``output``, else ``runs/<name>``) and return the finished :class:`Run`;
    ``generations`` overrides the config's.  The same run as ``neuroevo run``."""
    from neuroevo.runs.run import start_run

    if generations is not None and (isinstance(generations, bool)
                                    or not isinstance(generations, (int, np.integer))
                                    or generations < 1):
        raise UserError(f"generations: expected an integer >= 1, got {generations!r}")
    cfg = load_config(config, {"generations": int(generations)} if generations is not None else None)
    target = run_dir if run_dir is not None else cfg.run_dir
    res = start_run(cfg, target, progress=progress)
    return Run(res.run_dir)


def load_run(path: str | os.PathLike) -> "Run":
    """The run folder ``path`` as a :class:`Run` (``ValueError`` if it is none)."""
    return Run(path)


def recruitment(episode: Episode, *, burst_gap_s: float = 0.05,
                hold_window: Any = "task", threshold_window: Any = None) -> dict:
    """The recruitment metrics of one :class:`Episode`
    (``neuroevo.metrics.recruitment.recruitment_metrics``: per muscle rho,
    concordance, thresholds, pulse shares...; keys in docs/recruitment.md).

    Unit sizes and the muscles' maximal forces come from the episode's plant;
    ``hold_window``: ``"task"`` (the episode's task hold, ``episode.hold_window_s``),
    None (the whole episode), ``(t0_s, t1_s)`` or an (n,) bool mask;
    ``threshold_window`` likewise (None: the whole episode)."""
    from neuroevo.metrics.recruitment import recruitment_metrics

    if not isinstance(episode, Episode):
        raise UserError(f"episode: expected a neuroevo Episode (Run.replay()), got "
                        f"{type(episode).__name__}")
    hold = episode.hold_window_s if isinstance(hold_window, str) and hold_window == "task" \
        else hold_window
    return recruitment_metrics(episode.trace, c0_nominal=episode.unit_size_c0_gf,
                               f_max_N=episode.muscle_f_max_N, burst_gap_s=burst_gap_s,
                               hold_window=hold, threshold_window=threshold_window)


def history_array(records: Sequence[Mapping]) -> np.ndarray:
    """Per-generation statistics of run-log records as a NumPy record array, one row a
    generation: ``generation``, ``evaluations``, ``eval_time_s`` [s], ``diversity``,
    ``best_fitness`` (the generation's best; its first objective in a multi-objective
    run), ``best_index`` (its global individual index), and ``<term>_min``,
    ``<term>_mean``, ``<term>_max`` of the population for every fitness term
    (``neuroevo.config.FITNESS_TERMS``; NaN where the log lacks it)."""
    terms = list(FITNESS_TERMS)
    fields = [("generation", np.int64), ("evaluations", np.int64), ("eval_time_s", np.float64),
              ("diversity", np.float64), ("best_fitness", np.float64), ("best_index", np.int64)]
    fields += [(f"{t}_{k}", np.float64) for t in terms for k in ("min", "mean", "max")]
    out = np.zeros(len(records), dtype=fields).view(np.recarray)

    def num(x):
        return np.nan if x is None else float(x)

    for i, r in enumerate(records):
        st, best = r.get("stats", {}), r.get("best", {})
        fit = best.get("fitness")
        out[i]["generation"] = int(r["generation"])
        out[i]["evaluations"] = int(st.get("evaluations", 0))
        out[i]["eval_time_s"] = num(st.get("eval_time_s"))
        out[i]["diversity"] = num(st.get("diversity"))
        out[i]["best_fitness"] = num(fit if fit is None or np.ndim(fit) == 0 else fit[0])
        out[i]["best_index"] = int(best.get("index", -1))
        for t in terms:
            d = st.get("terms", {}).get(t, {})
            for k in ("min", "mean", "max"):
                out[i][f"{t}_{k}"] = num(d.get(k))
    return out


class Run:
    """A run folder (``neuroevo run``'s output), read lazily.

    ``path``; ``config``: its ``ExperimentConfig``; ``records``: the run log's
    per-generation records (``runlog.read_generations``); ``history``: those as a
    record array (:func:`history_array`); :meth:`champion`, :meth:`genomes`,
    :meth:`replay`, :meth:`resume`."""

    def __init__(self, path: str | os.PathLike):
        from neuroevo.runs.run import load_run_config

        self.path = pathlib.Path(path)
        if not self.path.is_dir():
            raise UserError(f"path {self.path}: no such run folder")
        self.config: ExperimentConfig = load_run_config(self.path)
        self._records: Optional[list] = None

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r}: {self.config.name}, {len(self.records)} generations logged)"

    @property
    def records(self) -> list:
        """The run log's records, ``[{"generation", "stats", "best", ...}]`` (read once)."""
        if self._records is None:
            self._records = read_records(self.path)
        return self._records

    @property
    def history(self) -> np.ndarray:
        """Per-generation statistics, a NumPy record array (:func:`history_array`)."""
        return history_array(self.records)

    def champion(self, generation: Optional[int] = None) -> Champion:
        """The run's champion (``neuroevo.runs.champion``: the newest checkpoint's
        hall-of-fame best, in the generation it was scored in), or with ``generation``
        that generation's best from the run log (``score``: its weighted cost;
        ``checkpoint`` empty)."""
        if generation is None:
            return find_champion(self.path, self.records)
        _check_int("generation", generation, 0)
        rec = generation_record(self.path, self.records, int(generation))
        best = rec["best"]
        genes = np.asarray(best["genes"], dtype=np.float64)
        score = best.get("score", best.get("fitness"))
        return Champion(genes=genes, genes_sha256=best["genes_sha256"],
                        generation=int(rec["generation"]), index=int(best.get("index", 0)),
                        score=float(score) if np.ndim(score) == 0 else float("nan"),
                        logged_fitness=best.get("fitness"), checkpoint="",
                        checkpoint_generation=-1, source="generation")

    def genomes(self, generation: int) -> np.ndarray:
        """``(population, n_genes)`` the population a checkpoint of ``generation`` holds
        (after that generation's selection); only checkpointed generations have one
        (``checkpoints/``, the newest ``checkpoint.keep``)."""
        _check_int("generation", generation, 0)
        found = dict(ck.list_checkpoints(self.path))
        if int(generation) not in found:
            have = ", ".join(str(g) for g in sorted(found)) or "none"
            raise UserError(f"generation: {generation} has no checkpoint in {self.path} "
                            f"(checkpointed generations: {have})")
        _meta, arrays = ck.load_checkpoint(found[int(generation)])
        if "pop_genes" not in arrays:
            raise UserError(f"generation: the checkpoint of {generation} holds no population "
                            f"(algorithm {_meta['state']['algorithm']!r})")
        return np.array(arrays["pop_genes"], dtype=np.float64)

    def replay(self, genome: Any = None, episodes: Optional[Sequence[int]] = None,
               probe: Optional[str] = None) -> list[Episode]:
        """Re-simulate a genome and return its :class:`Episode` objects (no file written).

        ``genome``: None (the champion, on the episodes of the generation it was scored
        in, with its index: its fitness reproduced bit for bit, as ``neuroevo replay``),
        a :class:`Champion` (e.g. ``champion(generation=5)``), or genes ``(n_genes,)``
        (individual 0 of generation 0).  ``probe``: a probe name
        (``neuroevo.sim.probes.PROBES``, e.g. ``"ramp"``) to replay on that fixed probe
        instead of the run's task.  ``episodes``: the indices to keep (default all)."""
        if probe is None:
            eps = self._replay_task(genome)
        else:
            eps = self._replay_probe(genome, probe)
        if episodes is None:
            return eps
        idx = list(episodes)
        bad = [e for e in idx if isinstance(e, bool) or not isinstance(e, (int, np.integer))
               or not 0 <= e < len(eps)]
        if bad:
            raise UserError(f"episodes: {bad!r} not episode indices 0..{len(eps) - 1}")
        return [eps[int(e)] for e in idx]

    def _replay_task(self, genome) -> list[Episode]:
        from neuroevo.runs.replay import replay_run

        if genome is None:
            return replay_run(self.path, write_log=False).episodes
        if isinstance(genome, Champion):
            if genome.source == "generation":          # a generation's logged best
                return replay_run(self.path, generation=genome.generation, write_log=False).episodes
            if genome.note is None and genome.genes_sha256 == self.champion().genes_sha256:
                return replay_run(self.path, write_log=False).episodes
            return replay_run(self.path, generation=genome.generation, genes=genome.genes,
                              write_log=False).episodes
        return replay_run(self.path, genes=np.asarray(genome, dtype=np.float64),
                          write_log=False).episodes

    def _replay_probe(self, genome, probe) -> list[Episode]:
        from neuroevo.analysis.analyze import traced_population
        from neuroevo.metrics.recruitment import unit_sizes
        from neuroevo.config import FITNESS_TERMS as TERMS, resolve_encoding, resolve_plant
        from neuroevo.evolution.fitness import score_metrics
        from neuroevo.sim.evaluate import task_plant
        from neuroevo.sim.probes import PROBE_SEED, resolve_probe

        pr = resolve_probe(probe)
        if pr is None:
            raise UserError(f"probe: expected a probe name, got {probe!r}")
        genes = (self.champion().genes if genome is None else
                 genome.genes if isinstance(genome, Champion) else np.asarray(genome, dtype=np.float64))
        plant_params = resolve_plant(self.config)
        encoding = resolve_encoding(self.config, plant_params)
        if genes.shape != (encoding.n_genes,):
            raise UserError(f"genome: expected {encoding.n_genes} genes, got shape {genes.shape}")
        task = pr["task"]
        m, tr = traced_population(genes[None, :], encoding, task, plant_params, PROBE_SEED, 0, 0, [0])
        s = score_metrics(m, self.config.fitness, 1)
        fit = float(s.score[0]) if self.config.fitness.mode == "weighted" else s.fit[0].tolist()
        terms = {t: float(s.terms[0, k]) for k, t in enumerate(TERMS)}
        size, fmax = unit_sizes(task_plant(task, plant_params))
        hold = pr["hold_window_s"]
        return [Episode.from_trace(t, unit_size_c0_gf=size, muscle_f_max_N=fmax, fitness_terms=terms,
                                   fitness=fit, hold_window_s=None if hold is None else tuple(hold),
                                   episode=e, generation=0, index=0) for e, t in enumerate(tr[0])]

    def resume(self, generations: Optional[int] = None, *, force: bool = False,
               progress: bool = False) -> "Run":
        """Continue the run to ``generations`` in total (default: its config's), exactly
        as ``neuroevo resume``; returns this Run (its records read again)."""
        from neuroevo.runs.run import resume_run

        if generations is not None:
            _check_int("generations", generations, 1)
        resume_run(self.path, generations=generations, force=force, progress=progress)
        self.config = type(self)(self.path).config
        self._records = None
        return self


def _check_int(name: str, value: Any, lo: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise UserError(f"{name}: expected an integer >= {lo}, got {value!r}")
