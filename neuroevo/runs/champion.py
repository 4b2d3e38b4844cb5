"""The champion of a run folder: which genome it is, and which generation it belongs to.

One definition, used by ``neuroevo inspect`` (``runs.run.inspect_run``), ``replay``
(``runs.replay``), ``analyze`` (``analysis.analyze.genome_for_run``), ``export``
(``export.command``), the study's analysis of a run and ``neuroevo.load_run(...).champion()``:

- **which genome**: the hall of fame's best of the newest valid checkpoint
  (``hof_genes[0]``, its weighted cost ``hof_score[0]``): what ``inspect --json``
  reports as ``best_genome_sha256`` / ``best_fitness``;
- **which generation, which individual**: the generation in which it was scored,
  i.e. the first generation whose logged best has its genes *and* its score to the
  bit (else, when no logged best has the score, the first with its genes), with its
  index in that population.  Its encoder noise and task episodes are keyed by that
  (generation, index), so re-evaluating it there reproduces its fitness bit for
  bit.  The checkpoint's own generation (how far the run had got) is
  ``checkpoint_generation``: a champion found in generation 3 of a run
  checkpointed at 40 belongs to generation 3.
- when the run log lacks its record (a truncated log), the generation it entered
  the hall of fame is read from the checkpoint's logbook (``best_sha256``), else the
  checkpoint's generation, as individual 0, with a ``note`` saying so.

A run folder without a valid checkpoint has no champion (``UserError``, from
``checkpoint.load_latest``).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from neuroevo.errors import UserError
from neuroevo.evolution.loop import genome_sha256
from neuroevo.runs import checkpoint as ck
from neuroevo.runs.runlog import read_generations, runlog_path

__all__ = ["Champion", "find_champion", "champion_from_checkpoint", "locate_first_logged",
           "generation_record", "same_bits", "read_records"]


@dataclass(frozen=True)
class Champion:
    """A run's champion (module docstring).

    ``genes``: ``(n_genes,)`` float64; ``genes_sha256``: :func:`genome_sha256` of them;
    ``generation``, ``index``: where it was scored (the generation whose episodes and
    the global individual index whose noise re-evaluate it); ``score``: its weighted
    cost (the checkpoint's hall of fame); ``logged_fitness``: the run log's fitness of
    it (float, or a list for a multi-objective run; None without its record);
    ``checkpoint``: ``checkpoints/gen_NNNNNN.json``; ``checkpoint_generation``: that
    checkpoint's generation; ``note``: one line when the run log lacks its record;
    ``source``: see the field."""

    genes: np.ndarray
    genes_sha256: str
    generation: int
    index: int
    score: float
    logged_fitness: Any
    checkpoint: str
    checkpoint_generation: int
    note: Optional[str] = None
    #: ``"checkpoint"`` (the champion) or ``"generation"`` (a generation's logged best,
    #: ``neuroevo.api.Run.champion(generation=G)``; ``checkpoint`` then empty)
    source: str = "checkpoint"


def same_bits(a: Any, b: Any) -> bool:
    """True if ``a`` and ``b`` are the same float64 values to the bit (same shape too)."""
    a_arr = np.asarray(a, dtype=np.float64)
    b_arr = np.asarray(b, dtype=np.float64)
    return a_arr.shape == b_arr.shape and a_arr.tobytes() == b_arr.tobytes()


def _score_of(best: Mapping) -> Any:
    return best.get("score", best.get("fitness"))


def locate_first_logged(sha: str, score: Optional[float],
                        entries: Sequence[Mapping]) -> Optional[Mapping]:
    """The entry the champion belongs to: the first whose ``genes_sha256`` is ``sha`` and
    whose score (``score``, else ``fitness``) has ``score``'s bits, else the first with
    ``sha`` alone (also when ``score`` is None or the entries carry no score); None if
    no entry has ``sha``.  ``entries``: in generation order, each with ``generation``,
    ``genes_sha256``, and ``index`` (a run log record's ``best`` with its generation,
    or a ``/generation/recruitment`` message)."""
    same = [e for e in entries if e.get("genes_sha256") == sha]
    if score is not None:
        exact = [e for e in same if _score_of(e) is not None and same_bits(_score_of(e), score)]
        if exact:
            return exact[0]
    return same[0] if same else None


def read_records(run_dir: str | os.PathLike, *, missing_ok: bool = True) -> list[dict]:
    """The run log's generation records (``runlog.read_generations``); ``[]`` without a
    run log when ``missing_ok``, else ``UserError``; an unreadable log is a ``UserError``."""

    path = runlog_path(run_dir)
    if not path.is_file():
        if missing_ok:
            return []
        raise UserError(f"{run_dir}: no run log ({path.name})")
    try:
        return read_generations(path)
    except ValueError as exc:
        raise UserError(f"{path}: unreadable run log ({exc})") from None


def champion_from_checkpoint(meta: Mapping, arrays: Mapping, path: Path,
                             entries: Sequence[Mapping]) -> Champion:
    """The :class:`Champion` of a loaded checkpoint (``checkpoint.load_latest``'s
    ``(meta, arrays, path)``) given the logged bests ``entries``
    (:func:`locate_first_logged`)."""
    genes = np.ascontiguousarray(arrays["hof_genes"][0], dtype=np.float64)
    score = float(arrays["hof_score"][0])
    sha = genome_sha256(genes)
    where = f"{ck.CKPT_DIR}/{Path(path).name}"
    ck_gen = int(meta["generation"])
    hit = locate_first_logged(sha, score, entries)
    if hit is not None:
        return Champion(genes=genes, genes_sha256=sha, generation=int(hit["generation"]),
                        index=int(hit.get("index", 0)), score=score,
                        logged_fitness=hit.get("fitness"), checkpoint=where,
                        checkpoint_generation=ck_gen)
    born = [int(r["gen"]) for r in meta.get("state", {}).get("logbook", [])
            if r.get("best_sha256") == sha and same_bits(r.get("best_fitness"), score)]
    gen = born[0] if born else ck_gen
    note = (f"cannot check the replay against the run log: it has no record of the run's "
            f"best genome ({where}, generation {gen}; the log was truncated?); replayed it as "
            f"individual 0 of generation {gen}, whose noise may differ from the run's")
    return Champion(genes=genes, genes_sha256=sha, generation=gen, index=0, score=score,
                    logged_fitness=None, checkpoint=where, checkpoint_generation=ck_gen, note=note)


def _logged_bests(records: Sequence[Mapping]) -> list[dict]:
    return [dict(r["best"], generation=r["generation"]) for r in records
            if not r["best"].get("rebuilt")]


def find_champion(run_dir: str | os.PathLike, records: Optional[Sequence[Mapping]] = None, *,
                  latest: Optional[tuple] = None, warn=None) -> Champion:
    """The champion of the run folder ``run_dir`` (module docstring).

    ``records``: the run log's ``read_generations`` records when already read (else
    they are read; a run folder without a run log gives a champion with a note);
    ``latest``: ``checkpoint.load_latest(run_dir)`` when already loaded; ``warn``:
    passed to ``load_latest``.  No valid checkpoint: ``UserError``."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(f"{run_dir}: no such run folder")
    meta, arrays, path = ck.load_latest(run_dir, warn=warn) if latest is None else latest
    if records is None:
        records = read_records(run_dir)
    return champion_from_checkpoint(meta, arrays, path, _logged_bests(records))


def generation_record(run_dir: str | os.PathLike, records: Sequence[Mapping],
                      generation: int) -> Mapping:
    """The run log's record of ``generation`` (its best is that generation's best genome);
    ``UserError`` naming ``generation`` when the log lacks it or rebuilt it from a
    checkpoint (then it holds no genome)."""
    for r in records:
        if r["generation"] == generation:
            if r["best"].get("rebuilt"):
                raise UserError(
                    f"generation: the run log's record of generation {generation} of "
                    f"{run_dir} was rebuilt from a checkpoint (the log had lost it): it holds "
                    f"no genome of that generation's best")
            return r
    if not records:
        raise UserError(f"{run_dir}: the run log has no finished generation")
    raise UserError(f"generation: {generation} is not in the run log of {run_dir} "
                    f"(it holds generations {records[0]['generation']}..{records[-1]['generation']})")
