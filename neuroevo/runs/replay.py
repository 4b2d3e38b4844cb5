"""Replay: re-simulate a run's best genome and write ``replay.mcap`` for Foxglove.

``write_replay_mcap(path, traces, geometry, metadata=None) -> {topic: count}``
writes normalised episode traces (``neuroevo.sim.episode_trace``), one message per
plant step per channel:

=========================  ===========================  =============================================
topic                      schema                       content
=========================  ===========================  =============================================
``/joint``                 ``neuroevo.Joint``           theta, omega, target [rad, rad/s], in deg
                                                        too; external torque [N m], range limit
``/muscle/1``, ``/muscle/2`` ``neuroevo.Muscle``        length [m], velocity [m/s], force [N]
``/motor_units``           ``neuroevo.MotorUnits``      per unit (arrays in ``names`` order) Q_C,
                                                        C0, T_SEC [gf], pulse [0/1], ``types``
``/spikes/motoneurons``    ``neuroevo.Spikes``          spikes per unit in the step, fired indices
``/spikes/sensory``        ``neuroevo.Spikes``          spikes per sensory neuron in the step
``/spikes/command``        ``neuroevo.Spikes``          spikes per command neuron in the step
``/afferents``             ``neuroevo.Afferents``       named afferent drives [Hz]
``/contact``               ``neuroevo.Contact``         obstacle contact force [N], in_contact
``/tf``                    ``foxglove.FrameTransform``  world -> limb (rotation about the pivot)
``/scene``                 ``foxglove.SceneUpdate``     bones, pivot, muscles, obstacle
=========================  ===========================  =============================================

Every neuroevo message also has ``episode`` (index) and ``t_s`` (episode time,
end of the step [s]). Log time = episode time in ns (``(k + 1) dt`` for step
k); episodes follow one another: episode e starts at
``e * (n_steps * dt + 1 s)``, so with one episode log time is exactly episode
time. Metadata ``"replay"`` records the run, generation, fitness and genome hash;
metadata ``"units"`` the motor units, each a JSON array in unit-index order:
``index``, ``names``, ``types``, ``muscle`` (1/2) and ``c0_nominal_gf`` (the unit's
size, nominal C0 [gf]; ``null`` when the traces do not carry it), so that any tool can
rank the units of a graded pool by size.

``replay_run(run_dir, generation=None, out=None, plots_dir=None) -> ReplayResult``
does the whole replay of a run folder (see its docstring); the result holds the
replayed episodes (``ReplayResult.episodes``, ``neuroevo.runs.episode.Episode``).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from neuroevo.view import foxglove as fx
from neuroevo.errors import UserError
from neuroevo.evolution.loop import genome_sha256
from neuroevo.runs.champion import same_bits
from neuroevo.runs.mcap_json import JsonMcapWriter

REPLAY_FILENAME = "replay.mcap"
EPISODE_GAP_NS = 1_000_000_000

TOPIC_JOINT = "/joint"
TOPIC_MUSCLE = ("/muscle/1", "/muscle/2")
TOPIC_UNITS = "/motor_units"
TOPIC_MN = "/spikes/motoneurons"
TOPIC_SENSORY = "/spikes/sensory"
TOPIC_COMMAND = "/spikes/command"
TOPIC_AFFERENTS = "/afferents"
TOPIC_CONTACT = "/contact"
TOPIC_TF = "/tf"
TOPIC_SCENE = "/scene"
STEP_TOPICS = (TOPIC_JOINT, *TOPIC_MUSCLE, TOPIC_UNITS, TOPIC_MN, TOPIC_SENSORY, TOPIC_COMMAND,
               TOPIC_AFFERENTS, TOPIC_CONTACT, TOPIC_TF, TOPIC_SCENE)

_NUM = {"type": ["number", "null"]}  # null: not finite (a diverged episode)
_NUMS = {"type": "array", "items": _NUM}
_STRS = {"type": "array", "items": {"type": "string"}}
_BASE = {"episode": {"type": "integer", "minimum": 0}, "t_s": {"type": "number"}}


def _obj(title: str, desc: str, props: dict) -> dict:
    allp = {**_BASE, **props}
    return {"title": title, "description": desc, "type": "object", "properties": allp,
            "required": list(allp)}


JOINT_SCHEMA = _obj("neuroevo.Joint", "Joint state and target at the end of a plant step.", {
    "theta_rad": _NUM, "omega_rad_per_s": _NUM, "target_rad": _NUM,
    "theta_deg": _NUM, "target_deg": _NUM, "ext_torque_Nm": _NUM, "limit": {"type": "boolean"}})
MUSCLE_SCHEMA = _obj("neuroevo.Muscle", "One muscle in a plant step.", {
    "muscle": {"type": "integer"}, "length_m": _NUM, "velocity_m_per_s": _NUM, "force_N": _NUM})
UNITS_SCHEMA = _obj("neuroevo.MotorUnits", "Every motor unit in a plant step (arrays in `names` order).", {
    "names": _STRS, "types": _STRS, "muscle": {"type": "array", "items": {"type": "integer"}},
    "q_c_gf": _NUMS, "c0_gf": _NUMS, "t_sec_gf": _NUMS,
    "pulse": {"type": "array", "items": {"type": "integer", "minimum": 0, "maximum": 1}}})
SPIKES_SCHEMA = _obj("neuroevo.Spikes", "Spikes of a neuron group in a plant step.", {
    "names": _STRS, "count": {"type": "array", "items": {"type": "integer", "minimum": 0}},
    "fired": {"type": "array", "items": {"type": "integer", "minimum": 0}}})
CONTACT_SCHEMA = _obj("neuroevo.Contact", "Obstacle contact in a plant step.", {
    "force_N": _NUM, "in_contact": {"type": "boolean"}})


def afferents_schema(names: Sequence[str]) -> dict:
    """Schema of ``/afferents``: one number [Hz] per afferent name."""
    return _obj("neuroevo.Afferents", "Afferent drives [Hz] in a plant step.",
                {n: _NUM for n in names})


def _f(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _fl(a: np.ndarray) -> list:
    return [v if math.isfinite(v) else None for v in np.asarray(a, dtype=np.float64).tolist()]


def _units_metadata(tr: Mapping[str, Any]) -> dict[str, str]:
    """The ``"units"`` metadata record of a normalised trace (module docstring)."""
    n = len(tr["unit_names"])
    size = tr.get("unit_c0_nominal_gf")
    return {"index": json.dumps([int(i) for i in tr.get("unit_index", range(n))]),
            "names": json.dumps(list(tr["unit_names"])),
            "types": json.dumps(list(tr["unit_types"])),
            "muscle": json.dumps([int(m) for m in tr["unit_muscle"]]),
            "c0_nominal_gf": json.dumps(None if size is None else _fl(size))}


def write_replay_mcap(path: str | os.PathLike, traces: Sequence[Mapping[str, Any]],
                      geometry: fx.LimbGeometry, metadata: Mapping[str, str] | None = None) -> dict:
    """Write the replay log of normalised episode traces (module docstring) to
    ``path``; returns ``{topic: number of messages}``. Non-finite values (a diverged
    episode) are written as JSON null in neuroevo channels; the drawing uses a
    finite stand-in."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    counts = {t: 0 for t in STEP_TOPICS}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        w = JsonMcapWriter(fh, chunk_size=4 << 20)
        if metadata:
            w.add_metadata("replay", {str(k): str(v) for k, v in metadata.items()})
        first = traces[0] if traces else None
        if first is not None:
            w.add_metadata("units", _units_metadata(first))
        w.add_channel(TOPIC_JOINT, JOINT_SCHEMA)
        for t in TOPIC_MUSCLE:
            w.add_channel(t, MUSCLE_SCHEMA)
        w.add_channel(TOPIC_UNITS, UNITS_SCHEMA)
        w.add_channel(TOPIC_MN, SPIKES_SCHEMA)
        w.add_channel(TOPIC_SENSORY, SPIKES_SCHEMA)
        w.add_channel(TOPIC_COMMAND, SPIKES_SCHEMA)
        w.add_channel(TOPIC_AFFERENTS, afferents_schema(first["afferent_names"] if first else []))
        w.add_channel(TOPIC_CONTACT, CONTACT_SCHEMA)
        w.add_channel(TOPIC_TF, fx.load_schema(fx.SCHEMA_FRAME_TRANSFORM))
        w.add_channel(TOPIC_SCENE, fx.load_schema(fx.SCHEMA_SCENE_UPDATE))
        offset_ns = 0
        for ep, tr in enumerate(traces):
            n = len(tr["theta"])
            dt_ns = int(round(tr["dt_s"] * 1e9))
            names, types = list(tr["unit_names"]), list(tr["unit_types"])
            muscle = [int(m) for m in tr["unit_muscle"]]
            snames = list(tr["sensory_names"])
            anames = list(tr["afferent_names"])
            theta, omega, target = (_fl(tr[k]) for k in ("theta", "omega", "target"))
            length, vel, force = (np.asarray(tr[k], np.float64) for k in ("length", "velocity", "force"))
            qc, c0, tsec = (np.asarray(tr[k], np.float64) for k in ("q_c", "c0", "t_sec"))
            pulses = np.asarray(tr["pulses"]).astype(int)
            mn = np.asarray(tr["mn_spikes"]).astype(int)
            ss = np.asarray(tr["sensory_spikes"]).astype(int)
            cs = np.asarray(tr["command_spikes"]).astype(int)
            cnames = list(tr["command_names"])
            ext = _fl(tr["ext_torque"])
            limit = np.asarray(tr["limit"]) > 0
            aff = np.asarray(tr["afferents"], np.float64)
            contact = np.asarray(tr["contact"], np.float64)
            th_draw = np.asarray(tr["theta"], np.float64)
            for k in range(n):
                t_ns = offset_ns + (k + 1) * dt_ns
                base = {"episode": ep, "t_s": (k + 1) * tr["dt_s"]}
                th, tg = theta[k], target[k]
                w.write(TOPIC_JOINT, {**base, "theta_rad": th, "omega_rad_per_s": omega[k],
                                      "target_rad": tg,
                                      "theta_deg": None if th is None else math.degrees(th),
                                      "target_deg": None if tg is None else math.degrees(tg),
                                      "ext_torque_Nm": ext[k], "limit": bool(limit[k])}, t_ns)
                for m in range(2):
                    w.write(TOPIC_MUSCLE[m], {**base, "muscle": m + 1, "length_m": _f(length[k, m]),
                                              "velocity_m_per_s": _f(vel[k, m]),
                                              "force_N": _f(force[k, m])}, t_ns)
                w.write(TOPIC_UNITS, {**base, "names": names, "types": types, "muscle": muscle,
                                      "q_c_gf": _fl(qc[k]), "c0_gf": _fl(c0[k]),
                                      "t_sec_gf": _fl(tsec[k]),
                                      "pulse": pulses[k].tolist()}, t_ns)
                w.write(TOPIC_MN, {**base, "names": names, "count": mn[k].tolist(),
                                   "fired": np.nonzero(mn[k])[0].tolist()}, t_ns)
                w.write(TOPIC_SENSORY, {**base, "names": snames, "count": ss[k].tolist(),
                                        "fired": np.nonzero(ss[k])[0].tolist()}, t_ns)
                w.write(TOPIC_COMMAND, {**base, "names": cnames, "count": cs[k].tolist(),
                                        "fired": np.nonzero(cs[k])[0].tolist()}, t_ns)
                w.write(TOPIC_AFFERENTS, {**base, **dict(zip(anames, _fl(aff[k])))}, t_ns)
                w.write(TOPIC_CONTACT, {**base, "force_N": _f(contact[k]),
                                        "in_contact": bool(contact[k] > 0.0)}, t_ns)
                w.write(TOPIC_TF, fx.limb_transform(th_draw[k], t_ns), t_ns)
                w.write(TOPIC_SCENE, fx.limb_scene(geometry, th_draw[k], (force[k, 0], force[k, 1]),
                                                   contact[k], t_ns), t_ns)
            for t in STEP_TOPICS:
                counts[t] += n
            offset_ns += n * dt_ns + EPISODE_GAP_NS
        w.finish()
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return counts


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
               genes: np.ndarray | None = None, write_log: bool = True) -> ReplayResult:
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
    ind = _individual_trace(trace)
    traces = [episode_trace(ind, e, params=plant_params, dt_s=episodes.dt,
                            target=None if _has(ind, "target") else episodes.target[e])
              for e in range(episodes.n_episodes)]
    size, fmax = unit_sizes(plant_params)
    terms = {t: float(scores.terms[0, k]) for k, t in enumerate(FITNESS_TERMS)}
    hold = (float(task.settle_s), float(task.duration_s)) if hasattr(task, "settle_s") else None
    eps = [Episode.from_trace(tr, unit_size_c0_gf=size, muscle_f_max_N=fmax, fitness_terms=terms,
                              fitness=replayed, hold_window_s=hold, episode=e, generation=gen,
                              index=index) for e, tr in enumerate(traces)]
    out_path, counts = None, {}
    if write_log:
        out_path = Path(out) if out is not None else run_dir / REPLAY_FILENAME
        meta = {"run_dir": str(run_dir), "generation": gen, "index": index,
                "fitness": repr(replayed), "logged_fitness": repr(logged), "matches": matches,
                "genes_sha256": sha, "seed": spec.seed, "task": task.name,
                "episodes": episodes.n_episodes, "dt_s": repr(episodes.dt)}
        try:
            counts = write_replay_mcap(out_path, traces, fx.LimbGeometry.from_params(plant_params),
                                       meta)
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


def _has(src: Any, key: str) -> bool:
    if isinstance(src, Mapping):
        return src.get(key) is not None
    return getattr(src, key, None) is not None
