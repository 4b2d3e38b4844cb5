"""The run log: one MCAP file per run with per-generation statistics and best genome.

File: ``RUN_DIR/runlog.mcap`` (``runlog_path(run_dir)``), JSON messages with JSON
schemas (``neuroevo.runs.mcap_json``), readable by Foxglove and by ``read_generations``.

Contents
--------
- metadata ``"config"``: the resolved config flattened to ``{"a.b.c": JSON of the
  leaf}`` (lists are leaves); metadata ``"runlog"``: ``{"format":
  "neuroevo.runs.runlog", "version": "1"}``; attachment ``config.resolved.json``: the
  resolved config as JSON (the authoritative copy, ``read_config``).
- ``/generation/stats`` (schema ``neuroevo.GenerationStats``), one per generation::

      {"generation": int, "evaluations": int (cumulative evaluations so far),
       "eval_time_s": float [s], "diversity": float,
       "terms": {term: {"min": f, "mean": f, "max": f}}, ...extra keys kept}

- ``/generation/best`` (schema ``neuroevo.GenerationBest``), one per generation::

      {"generation": int, "fitness": float or [float] (multi-objective),
       "metrics": {name: float | [float] | ...}, "genes": [float],
       "n_genes": int, "genes_sha256": hex sha256 of the genes as little-endian
       float64 bytes (``genome_sha256(genes)``), ...extra keys kept}

- ``/generation/recruitment`` (schema ``neuroevo.GenerationRecruitment``; the channel
  is registered with its first message), one per generation when the run computes
  it (``neuroevo.runs.recruitment_log``; absent in older logs and with
  ``NEUROEVO_RECRUITMENT_LOG=0``): the recruitment metrics of that generation's
  best individual on the ramp probe (by default) and/or the run's task::

      {"generation": int, "index": int, "genes_sha256": str, "elapsed_s": float,
       "task": null or {"muscle1": {...}, "muscle2": {...}},
       "probe": null or {"name": str, "muscle1": {...}, "muscle2": {...}}}

  per muscle ``rho``, ``rho_null_975``, ``concordance``, ``switches_per_s``,
  ``force_cv`` (number or null), ``pulse_share``, ``min_c0_ratio`` ({S, FR, FF}),
  ``threshold_fraction`` (per unit); ``read_generations`` returns it as the
  generation's ``"recruitment"`` key (only where it was logged).

  Log time of all three messages = generation x 1 s (so Foxglove's plots have the
  generation on their time axis). Floats are written with Python's exact repr:
  a fitness read back equals the one written bit for bit; non-finite floats are
  written as the strings "NaN", "Infinity", "-Infinity" and read back as floats.

Crash safety
------------
Both messages of a generation go into one chunk, which ``write_generation``
closes, flushes and fsyncs before returning. A file cut anywhere (SIGKILL, or
read while the run is still writing) still yields every generation whose
``write_generation`` returned: ``read_json_mcap`` stops at the first incomplete
record. ``salvage(path)`` rewrites such a file into a valid, finished MCAP.

Resume
------
``RunLogWriter(path, config, resume=True, keep_up_to=k)`` reads the existing
log, keeps the complete generations ``<= k`` (all complete ones if ``k`` is None),
rewrites the file atomically (temp file, fsync, rename) with them and the
current config, and goes on appending to it. So resuming from a checkpoint of
generation k never duplicates or loses a generation, even if the killed run had
logged generations past its last checkpoint. ``write_generation`` refuses a
generation that is not after the last one in the file.

Public API
----------
``RunLogWriter``, ``read_runlog(path_or_dir) -> RunLog``,
``read_generations(path_or_dir) -> list[dict]`` (``{"generation", "stats", "best"}``
each, in order, each generation once), ``read_config(path_or_dir) -> dict | None``,
``salvage(path) -> int``, ``runlog_path(run_dir)``,
``term_stats({term: values}) -> {term: {"min", "mean", "max"}}``, ``STATS_SCHEMA``,
``BEST_SCHEMA``, ``RECRUITMENT_SCHEMA``, ``TOPIC_STATS``, ``TOPIC_BEST``, ``TOPIC_RECRUITMENT``.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import jsonschema
import numpy as np

from neuroevo.errors import UserError
from neuroevo.evolution.loop import genome_sha256
from neuroevo.runs.mcap_json import (JsonMcapWriter, McapContents, _chmod_default, _fsync_dir,
                                read_json_mcap,
                                restore_nonfinite, rewrite_json_mcap, to_jsonable)

RUNLOG_FILENAME = "runlog.mcap"
CONFIG_ATTACHMENT = "config.resolved.json"
TOPIC_STATS = "/generation/stats"
TOPIC_BEST = "/generation/best"
TOPIC_RECRUITMENT = "/generation/recruitment"
FORMAT_NAME = "neuroevo.runs.runlog"
FORMAT_VERSION = "1"
NS_PER_GENERATION = 1_000_000_000

_NUM = {"anyOf": [{"type": "number"}, {"enum": ["NaN", "Infinity", "-Infinity"]}]}

STATS_SCHEMA: dict = {
    "title": "neuroevo.GenerationStats",
    "description": "Statistics of one generation of a neuroevo run.",
    "type": "object",
    "properties": {
        "generation": {"type": "integer", "minimum": 0},
        "evaluations": {"type": "integer", "minimum": 0,
                        "description": "evaluations so far in the run (cumulative)"},
        "eval_time_s": {**_NUM, "description": "wall time of the generation's evaluation [s]"},
        "diversity": {**_NUM, "description": "population diversity (gene-space spread)"},
        "terms": {
            "type": "object",
            "description": "per fitness term: min, mean, max over the population",
            "additionalProperties": {
                "type": "object",
                "properties": {"min": _NUM, "mean": _NUM, "max": _NUM},
                "required": ["min", "mean", "max"],
            },
        },
    },
    "required": ["generation", "evaluations", "eval_time_s", "diversity", "terms"],
}

BEST_SCHEMA: dict = {
    "title": "neuroevo.GenerationBest",
    "description": "Best individual of one generation of a neuroevo run.",
    "type": "object",
    "properties": {
        "generation": {"type": "integer", "minimum": 0},
        "fitness": {"anyOf": [_NUM, {"type": "array", "items": _NUM}]},
        "metrics": {"type": "object"},
        "genes": {"type": "array", "items": {"type": "number"}},
        "n_genes": {"type": "integer", "minimum": 0},
        "genes_sha256": {"type": "string", "pattern": "^[0-9a-f]{64}$"},
    },
    "required": ["generation", "fitness", "metrics", "genes", "n_genes", "genes_sha256"],
}

_STATS_VALIDATOR = jsonschema.Draft202012Validator(STATS_SCHEMA)
_BEST_VALIDATOR = jsonschema.Draft202012Validator(BEST_SCHEMA)

_NUM_OR_NULL = {"anyOf": [{"type": "null"}, *_NUM["anyOf"]]}
_PER_TYPE = {"type": "object", "additionalProperties": _NUM_OR_NULL}
_MUSCLE = {
    "type": "object",
    "properties": {"rho": _NUM_OR_NULL, "rho_null_975": _NUM_OR_NULL, "concordance": _NUM_OR_NULL,
                   "switches_per_s": _NUM_OR_NULL, "force_cv": _NUM_OR_NULL,
                   "pulse_share": _PER_TYPE, "min_c0_ratio": _PER_TYPE,
                   "threshold_fraction": {"type": "array", "items": _NUM_OR_NULL}},
    "required": ["rho", "rho_null_975", "concordance", "switches_per_s", "force_cv",
                 "pulse_share", "min_c0_ratio", "threshold_fraction"],
}
_MUSCLES = {"type": "object", "properties": {"muscle1": _MUSCLE, "muscle2": _MUSCLE},
            "required": ["muscle1", "muscle2"]}

RECRUITMENT_SCHEMA: dict = {
    "title": "neuroevo.GenerationRecruitment",
    "description": "Recruitment metrics of one generation's best individual "
                   "(docs/recruitment.md): on the run's task and on the probe.",
    "type": "object",
    "properties": {
        "generation": {"type": "integer", "minimum": 0},
        "index": {"type": "integer", "minimum": 0},
        "genes_sha256": {"type": "string", "pattern": "^[0-9a-f]{64}$"},
        "elapsed_s": {**_NUM, "description": "wall time of the measurement [s]"},
        "task": {"anyOf": [{"type": "null"}, _MUSCLES]},
        "probe": {"anyOf": [{"type": "null"},
                            {**_MUSCLES, "properties": {**_MUSCLES["properties"],
                                                        "name": {"type": "string"}}}]},
    },
    "required": ["generation", "task", "probe"],
}
_RECRUITMENT_VALIDATOR = jsonschema.Draft202012Validator(RECRUITMENT_SCHEMA)


def _normalise_recruitment(gen: int, rec: Mapping[str, Any], checked: dict | None = None) -> dict:
    """The message, schema-checked.  ``checked``: the ``task`` / ``probe`` parts validated
    before (updated here); a part equal to the one checked last (a genome met again:
    elitism keeps a best for many generations) is not walked by the validator again."""
    msg = to_jsonable({**dict(rec), "generation": int(gen)})
    light = msg
    if checked is not None:
        light = dict(msg)
        for part in ("task", "probe"):
            if part in msg and msg[part] is not None and checked.get(part) == msg[part]:
                light[part] = None  # the same value as a message that passed: nothing new to check
    errors = sorted(_RECRUITMENT_VALIDATOR.iter_errors(light), key=str)
    if errors:
        raise ValueError(f"run log recruitment of generation {gen}: {errors[0].message}")
    if checked is not None:
        checked.update({part: msg[part] for part in ("task", "probe") if part in msg})
    return msg


def runlog_path(run_dir: str | os.PathLike) -> Path:
    """The run log of a run folder: ``RUN_DIR/runlog.mcap``."""
    return Path(run_dir) / RUNLOG_FILENAME


def _resolve(path_or_dir: str | os.PathLike) -> Path:
    p = Path(path_or_dir)
    return runlog_path(p) if p.is_dir() else p


def term_stats(values: Mapping[str, Any]) -> dict[str, dict[str, float]]:
    """``{term: {"min", "mean", "max"}}`` of each term's population values
    (any array shape; NaN propagates)."""
    out = {}
    for name, v in values.items():
        a = np.asarray(v, dtype=np.float64)
        out[str(name)] = {"min": float(np.min(a)), "mean": float(np.mean(a)),
                          "max": float(np.max(a))}
    return out


def flatten_config(cfg: Mapping[str, Any], prefix: str = "") -> dict[str, str]:
    """Flat ``{"a.b": JSON of the leaf}`` map of a nested dict (lists are leaves)."""
    flat: dict[str, str] = {}
    for k, v in cfg.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and v:
            flat.update(flatten_config(v, key + "."))
        else:
            flat[key] = json.dumps(to_jsonable(v), allow_nan=False, sort_keys=True)
    return flat


def _normalise_stats(gen: int, stats: Mapping[str, Any]) -> dict:
    msg = dict(stats)
    msg["generation"] = int(gen)
    terms = msg.get("terms", {})
    norm = {}
    for name, t in dict(terms).items():
        if isinstance(t, Mapping):
            norm[str(name)] = {"min": t["min"], "mean": t["mean"], "max": t["max"]}
        else:  # raw population values
            norm.update(term_stats({name: t}))
    msg["terms"] = norm
    msg = to_jsonable(msg)
    errors = sorted(_STATS_VALIDATOR.iter_errors(msg), key=str)
    if errors:
        raise ValueError(f"run log stats of generation {gen}: {errors[0].message}")
    return msg


def _normalise_best(gen: int, best: Mapping[str, Any]) -> dict:
    msg = dict(best)
    genes = np.asarray(msg["genes"], dtype=np.float64).ravel()
    msg["generation"] = int(gen)
    msg["genes"] = genes
    msg["n_genes"] = int(genes.size)
    msg["genes_sha256"] = genome_sha256(genes)
    msg.setdefault("metrics", {})
    fit = msg["fitness"]
    if isinstance(fit, (list, tuple, np.ndarray)):
        fit = np.asarray(fit, dtype=np.float64)
        msg["fitness"] = fit if fit.ndim else float(fit)
    if not np.all(np.isfinite(genes)):
        raise ValueError(f"run log best of generation {gen}: genes are not all finite")
    msg = to_jsonable(msg)
    # the genes (checked above) are left out of the schema check: it costs ~40 us per gene
    errors = sorted(_BEST_VALIDATOR.iter_errors({**msg, "genes": []}), key=str)
    if errors:
        raise ValueError(f"run log best of generation {gen}: {errors[0].message}")
    return msg


@dataclass
class RunLog:
    """A read run log: ``config`` (resolved config dict or None), ``generations``
    (list of ``{"generation", "stats", "best"}``, ascending, each once), ``finished``
    (footer present), ``problem`` (why reading stopped early, or None), ``path``."""

    path: Path
    config: dict | None
    generations: list[dict] = field(default_factory=list)
    finished: bool = False
    problem: str | None = None

    @property
    def last_generation(self) -> int | None:
        return self.generations[-1]["generation"] if self.generations else None


def _config_from(contents: McapContents) -> dict | None:
    for name, _mt, blob in contents.attachments:
        if name == CONFIG_ATTACHMENT:
            return json.loads(blob)
    for name, md in contents.metadata:
        if name == "config":
            cfg: dict = {}
            for key, val in md.items():
                node = cfg
                parts = key.split(".")
                for p in parts[:-1]:
                    node = node.setdefault(p, {})
                node[parts[-1]] = json.loads(val)
            return cfg
    return None


def _generations_from(contents: McapContents) -> list[dict]:
    """Complete generations (stats and best both present) in ascending order;
    a generation seen more than once keeps its last (newest) record."""
    stats: dict[int, dict] = {}
    best: dict[int, dict] = {}
    recr: dict[int, dict] = {}
    for m in contents.messages:
        if m.topic == TOPIC_STATS:
            d = restore_nonfinite(m.data)
            stats[int(d["generation"])] = d
        elif m.topic == TOPIC_BEST:
            d = restore_nonfinite(m.data)
            best[int(d["generation"])] = d
        elif m.topic == TOPIC_RECRUITMENT:
            d = restore_nonfinite(m.data)
            recr[int(d["generation"])] = d
    gens = sorted(set(stats) & set(best))
    return [{"generation": g, "stats": stats[g], "best": best[g],
             **({"recruitment": recr[g]} if g in recr else {})} for g in gens]


def read_runlog(path_or_dir: str | os.PathLike) -> RunLog:
    """Read a run log (a file or a run folder), tolerating truncation.
    A missing file raises ``FileNotFoundError``; a non-MCAP file ``ValueError``."""
    path = _resolve(path_or_dir)
    contents = read_json_mcap(path)
    return RunLog(path=path, config=_config_from(contents),
                  generations=_generations_from(contents),
                  finished=contents.finished, problem=contents.problem)


def read_generations(path_or_dir: str | os.PathLike) -> list[dict]:
    """Every complete generation of the run log, in order, each exactly once:
    ``[{"generation": g, "stats": {...}, "best": {...}}, ...]``."""
    return read_runlog(path_or_dir).generations


def read_config(path_or_dir: str | os.PathLike) -> dict | None:
    """The resolved config stored in the run log (attachment, else metadata)."""
    return read_runlog(path_or_dir).config


def salvage(path: str | os.PathLike) -> int:
    """Rewrite a truncated or unfinished run log into a valid, finished MCAP file
    holding its complete generations (atomically). Returns their number. A
    finished, intact file is left untouched."""
    path = _resolve(path)
    contents = read_json_mcap(path)
    gens = _generations_from(contents)
    if contents.finished and contents.problem is None:
        return len(gens)
    keep_g = {g["generation"] for g in gens}
    rewrite_json_mcap(contents, path, keep=lambda m: _msg_generation(m) in keep_g)
    return len(gens)


def _msg_generation(m) -> int | None:
    if m.topic in (TOPIC_STATS, TOPIC_BEST, TOPIC_RECRUITMENT):
        return int(m.data["generation"])
    return None


class RunLogWriter:
    """Appends one run's generations to its MCAP run log (see module docstring).

    Parameters
    ----------
    path : the run log file (``runlog_path(run_dir)``) or a run folder.
    resolved_config : the resolved experiment config (JSON-able dict).
    resume : continue an existing log instead of starting a new one.
    keep_up_to : with ``resume``, the generation of the checkpoint resumed from:
        generations after it are dropped from the log (they will be recomputed).
    """

    def __init__(self, path: str | os.PathLike, resolved_config: Mapping[str, Any],
                 resume: bool = False, keep_up_to: int | None = None,
                 rebuild: Callable[[int], tuple[Mapping, Mapping] | None] | None = None) -> None:
        p = Path(path)
        self.path = runlog_path(p) if p.is_dir() else p
        self._checked_parts: dict = {}   # the recruitment parts validated last
        self.config = to_jsonable(dict(resolved_config))
        self.last_generation: int | None = None
        #: when a list (set by the caller), every ``/generation/recruitment`` message this
        #: writer logs is appended to it, as written (``to_jsonable`` form: non-finite
        #: values as the strings "NaN", "Infinity", "-Infinity")
        self.kept_recruitment: list[dict] | None = None
        #: why the old log could not be read at all (it was rebuilt), or None
        self.problem: str | None = None
        #: generations written again by ``rebuild`` (missing from the old log), ascending
        self.rebuilt: list[int] = []
        self.path.parent.mkdir(parents=True, exist_ok=True)
        old: McapContents | None = None
        kept: list[dict] = []
        if resume and self.path.exists():
            try:
                old = read_json_mcap(self.path)
            except (ValueError, OSError) as exc:
                if rebuild is None:
                    raise UserError(f"{self.path}: cannot resume the run log: {exc}") from None
                self.problem = f"unreadable ({exc})"
                old = None
            if old is not None:
                kept = [g for g in _generations_from(old)
                        if keep_up_to is None or g["generation"] <= keep_up_to]
        fill: dict[int, tuple[dict, dict]] = {}
        if resume and rebuild is not None and keep_up_to is not None:
            have = {g["generation"] for g in kept}
            for g in range(int(keep_up_to) + 1):
                if g not in have:
                    got = rebuild(g)
                    if got is not None:
                        fill[g] = (_normalise_stats(g, got[0]), _normalise_best(g, got[1]))
        self.rebuilt = sorted(fill)
        fd, tmp = tempfile.mkstemp(prefix=self.path.name + ".", suffix=".tmp",
                                   dir=self.path.parent)
        _chmod_default(fd)
        fh = os.fdopen(fd, "wb")
        try:
            self._w = JsonMcapWriter(fh, chunk_size=64 << 20)
            self._start(old, {g["generation"] for g in kept}, fill)
            self._w.flush(fsync=True)
            os.replace(tmp, self.path)  # the open handle follows the rename
        except BaseException as exc:
            try:
                fh.close()
            except OSError:
                pass        # flushing the buffer fails again (e.g. ENOSPC): the unlink matters
            if os.path.exists(tmp):
                os.unlink(tmp)
            if isinstance(exc, OSError) and not exc.filename:
                raise OSError(exc.errno, exc.strerror, str(self.path)) from None
            raise
        self._fh = fh
        _fsync_dir(self.path.parent)
        self.last_generation = max([g["generation"] for g in kept] + self.rebuilt, default=None)

    def _start(self, old: McapContents | None, kept: set[int],
               fill: Mapping[int, tuple[dict, dict]] | None = None) -> None:
        w = self._w
        w.add_metadata("runlog", {"format": FORMAT_NAME, "version": FORMAT_VERSION})
        w.add_metadata("config", flatten_config(self.config))
        w.add_attachment(CONFIG_ATTACHMENT, "application/json",
                         json.dumps(self.config, indent=2, sort_keys=True,
                                    allow_nan=False).encode("utf-8"))
        w.add_channel(TOPIC_STATS, STATS_SCHEMA)
        w.add_channel(TOPIC_BEST, BEST_SCHEMA)
        if old is not None and any(m.topic == TOPIC_RECRUITMENT for m in old.messages):
            w.add_channel(TOPIC_RECRUITMENT, RECRUITMENT_SCHEMA)   # else added with its first message
        out = []        # (generation, order, writer call) in generation order
        if old is not None:
            for i, m in enumerate(old.messages):
                g = _msg_generation(m)
                if m.topic in (TOPIC_STATS, TOPIC_BEST, TOPIC_RECRUITMENT) and g in kept:
                    out.append((g, i, lambda m=m: w.write_raw(m.topic, m.raw, m.log_time,
                                                              m.publish_time)))
        for g, (s, b) in (fill or {}).items():
            t = g * NS_PER_GENERATION
            out.append((g, -2, lambda s=s, t=t: w.write(TOPIC_STATS, s, t)))
            out.append((g, -1, lambda b=b, t=t: w.write(TOPIC_BEST, b, t)))
        for _g, _i, write in sorted(out, key=lambda x: (x[0], x[1])):
            write()

    def write_generation(self, gen: int, stats: Mapping[str, Any], best: Mapping[str, Any],
                         recruitment: Mapping[str, Any] | None = None) -> None:
        """Log generation ``gen``: ``stats`` with keys ``terms`` ({term: {min, mean,
        max}} or {term: population values}), ``diversity``, ``eval_time_s``,
        ``evaluations`` (extra keys kept); ``best`` with ``fitness`` (float or
        sequence), ``metrics`` (dict), ``genes`` (1-D floats), extra keys kept.
        ``recruitment``: the ``/generation/recruitment`` message (optional).
        Returns once the messages are on disk (flushed and fsynced)."""
        gen = int(gen)
        if self.last_generation is not None and gen <= self.last_generation:
            raise ValueError(f"run log {self.path}: generation {gen} is not after "
                             f"the last logged generation {self.last_generation}")
        s = _normalise_stats(gen, stats)
        b = _normalise_best(gen, best)
        r = None if recruitment is None else _normalise_recruitment(gen, recruitment,
                                                                      self._checked_parts)
        t = gen * NS_PER_GENERATION
        try:
            self._w.write(TOPIC_STATS, s, t, jsonable=True)    # the _normalise_* are to_jsonable's
            self._w.write(TOPIC_BEST, b, t, jsonable=True)
            if r is not None:
                self._w.add_channel(TOPIC_RECRUITMENT, RECRUITMENT_SCHEMA)   # once
                self._w.write(TOPIC_RECRUITMENT, r, t, jsonable=True)
            self._w.flush(fsync=True)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None
        self.last_generation = gen
        if r is not None and self.kept_recruitment is not None:
            self.kept_recruitment.append(r)

    def close(self) -> None:
        """Write the summary and footer and close the file (idempotent).

        The file is closed even if writing the footer fails (the error, an
        ``OSError`` naming the log, is raised after); the generations flushed
        before stay readable."""
        if self._fh.closed:
            return
        try:
            self._w.finish()
            self._fh.flush()
            os.fsync(self._fh.fileno())
        except OSError as exc:
            try:
                self._fh.close()
            except OSError:
                pass
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None
        self._fh.close()

    finish = close

    def __enter__(self) -> "RunLogWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
