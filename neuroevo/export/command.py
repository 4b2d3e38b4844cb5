"""``neuroevo export RUN_DIR [--generation G] [--genome FILE] --format nir --out FILE.nir``.

:func:`export_run` does the work and returns an :class:`ExportResult`; the
command (``neuroevo.cli.cmd_export``) prints one summary line on stdout and one
``warning: ...`` line on stderr per :class:`~neuroevo.export.nir.NIRExportWarning`.

Which genome (the functions ``replay`` and ``inspect`` use, not copies):

- default: the run's champion (``neuroevo.runs.champion``: the hall of fame's
  best of the newest valid checkpoint, what ``neuroevo inspect`` reports as
  ``best_genome_sha256``; its ``generation`` is the one it was scored in, the
  checkpoint's is ``checkpoint_generation``); a run folder without a checkpoint
  is refused;
- ``--generation G``: that generation's best from the run log
  (``champion.generation_record``, as ``neuroevo replay --generation G``);
- ``--genome FILE``: a genome file (``genomes.io``) of the run's encoding.

The run folder supplies the encoding, the plant (the motor-unit mapping) and
the task (the encoders' noise) for the metadata.  Bad input raises
:class:`neuroevo.errors.UserError` with one line: an unknown format, a genome of
another encoding, an output path in a missing folder, no checkpoint.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from neuroevo.errors import UserError
from neuroevo.evolution.loop import genome_sha256

__all__ = ["EXPORT_FORMATS", "ExportResult", "export_run"]

#: format name -> file suffix it is usually written with
EXPORT_FORMATS = {"nir": ".nir"}


@dataclass
class ExportResult:
    """What :func:`export_run` wrote: ``path``, the ``graph``, where the genome came from
    (``source``: ``checkpoint``, ``runlog`` or ``file``), ``generation`` (None for a
    file without one), ``genes_sha256``, ``warnings`` (messages), ``exact``."""

    path: Path
    graph: Any
    source: str
    generation: int | None
    genes_sha256: str
    warnings: list
    exact: bool

    def summary(self) -> str:
        from neuroevo.export.nir import graph_summary

        gen = "" if self.generation is None else f" generation {self.generation}"
        return (f"export: {self.path}: {self.source}{gen} genome {self.genes_sha256[:16]}...; "
                f"{graph_summary(self.graph)}")


def _encoding_difference(a, b) -> str:
    if a.name != b.name:
        return f"encoding {a.name!r}, the run's is {b.name!r}"
    da, db = a.to_dict(), b.to_dict()
    diff = [k for k in sorted(set(da) | set(db)) if da.get(k) != db.get(k)]
    shown = ", ".join(f"{k} {da.get(k)!r} (run: {db.get(k)!r})" for k in diff[:3])
    more = f" and {len(diff) - 3} more" if len(diff) > 3 else ""
    return f"encoding {a.name!r} with {shown}{more}"


def _genome_from_run(run_dir: Path, generation: int | None) -> tuple[np.ndarray, str, int, dict]:
    """``(genes, source, generation, info)``: the run's champion
    (``neuroevo.runs.champion``) or generation ``generation``'s best (run log)."""
    from neuroevo.runs.champion import find_champion, generation_record, read_records

    if generation is None:
        champ = find_champion(run_dir)
        info = {"checkpoint": champ.checkpoint, "checkpoint_generation": champ.checkpoint_generation,
                "index": champ.index, "best_fitness": champ.score}
        return champ.genes, "checkpoint", champ.generation, info
    records = read_records(run_dir, missing_ok=False)
    rec = generation_record(run_dir, records, generation)
    best = rec["best"]
    genes = np.asarray(best["genes"], dtype=np.float64)
    if genome_sha256(genes) != best["genes_sha256"]:
        raise UserError(f"{run_dir}: generation {rec['generation']}: the logged genes do not "
                        f"match their sha256")
    return genes, "runlog", int(rec["generation"]), {"fitness": best.get("fitness"),
                                                     "index": best.get("index")}


def export_run(run_dir, *, out, fmt: str = "nir", generation: int | None = None,
               genome=None) -> ExportResult:
    """Export a run's controller (module docstring) to ``out``; returns an :class:`ExportResult`.

    Warnings (``NIRExportWarning``) are recorded in the result and also issued
    to Python's ``warnings`` (so library callers see them).
    """
    from genomes.io import load_genome
    from neuroevo.config import resolve_encoding, resolve_plant
    from neuroevo.export.nir import genome_to_nir, write_nir, NIRExportWarning
    from neuroevo.runs.run import load_run_config
    from neuroevo.sim.tasks import make_task

    if fmt not in EXPORT_FORMATS:
        raise UserError(f"fmt {fmt!r}: unknown export format (known: {', '.join(EXPORT_FORMATS)})")
    if generation is not None and genome is not None:
        raise UserError("generation and genome: give one of them, not both")
    out = Path(out)
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise UserError(f"out {out}: folder {parent} does not exist")
    if out.is_dir():
        raise UserError(f"out {out}: is a folder, expected a file name")
    run_dir = Path(run_dir)
    cfg = load_run_config(run_dir)
    plant_params = resolve_plant(cfg)
    encoding = resolve_encoding(cfg, plant_params)
    try:
        task = make_task(cfg.task)
    except UserError:
        task = make_task(dict(cfg.task))
    info: dict = {}
    if genome is not None:
        rec = load_genome(genome)
        if rec.encoding != encoding:
            raise UserError(f"genome {genome}: a genome of {_encoding_difference(rec.encoding, encoding)}; "
                            f"{run_dir} evolves another encoding")
        genes = np.asarray(rec.genes, dtype=np.float64)
        source = "file"
        gen = rec.metadata.get("generation") if isinstance(rec.metadata, dict) else None
        gen = int(gen) if isinstance(gen, (int, np.integer)) else None
        info = {"genome_file": str(genome)}
    else:
        genes, source, gen, info = _genome_from_run(run_dir, generation)
        if genes.shape != (encoding.n_genes,):
            raise UserError(f"{run_dir}: the stored genome has {genes.size} genes, the run's "
                            f"encoding {encoding.n_genes}")
    sha = genome_sha256(genes)
    meta = {"run_dir": str(run_dir), "genome_source": source, "generation": gen,
            "genes_sha256": sha, "task": getattr(task, "name", None), "seed": cfg.seed,
            **{k: v for k, v in info.items() if v is not None}}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", NIRExportWarning)
        graph = genome_to_nir(encoding, genes, plant_params=plant_params, task=task, metadata=meta)
    msgs = []
    for wm in caught:
        if issubclass(wm.category, NIRExportWarning):
            msgs.append(str(wm.message))
        warnings.warn_explicit(wm.message, wm.category, wm.filename, wm.lineno)
    path = write_nir(out, graph)
    return ExportResult(path=path, graph=graph, source=source, generation=gen, genes_sha256=sha,
                        warnings=msgs, exact=bool(graph.metadata["exact"]))
