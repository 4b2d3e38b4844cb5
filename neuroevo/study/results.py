"""What a study's results need to be replayed without its run folders: each run's
champion and each condition's resolved experiment, written beside study.json.

``OUT/champions/<condition>-s<seed>.json``: the run's champion (the single definition of
``neuroevo.runs.champion``: the newest checkpoint's hall-of-fame best, in the generation
where it was scored), a genome file (``genomes.io``, what ``neuroevo replay --genome``
reads) whose ``metadata`` holds ``study``, ``condition``, ``seed``, ``generation`` and
``index`` (the task episodes and the individual index it was scored with),
``score`` (its weighted cost) and ``genes_sha256``.

``OUT/conditions/<condition>.yaml``: the resolved experiment of the condition
(``neuroevo.config.resolved_dict``) without ``seed`` and ``output``: ``neuroevo study
replay`` sets the seed; with ``seed: S`` added it is the run config of (condition, S)
(the same ``config_hash``).

:func:`write_results` writes both (``study.report.write_report`` calls it); a champion
file already there for the same genome is left alone, and a run folder that is gone
leaves its champion file as it was.
"""
from __future__ import annotations

import json
import pathlib
import yaml

from neuroevo.errors import UserError

__all__ = ["write_results", "champion_file", "condition_file", "condition_config",
           "CHAMPIONS", "CONDITIONS", "DROPPED_KEYS"]

CHAMPIONS = "champions"
CONDITIONS = "conditions"
#: keys of a resolved experiment a condition file leaves out (the study sets them per run)
DROPPED_KEYS = ("seed", "output")


def champion_file(out, condition: str, seed: int) -> pathlib.Path:
    """``OUT/champions/<condition>-s<seed>.json``."""
    return pathlib.Path(out) / CHAMPIONS / f"{condition}-s{int(seed)}.json"


def condition_file(out, condition: str) -> pathlib.Path:
    """``OUT/conditions/<condition>.yaml``."""
    return pathlib.Path(out) / CONDITIONS / f"{condition}.yaml"


def _condition_text(rs, condition: str) -> str:
    d = {k: v for k, v in rs.experiments[condition].items() if k not in DROPPED_KEYS}
    d["name"] = f"{rs.study.name}-{condition}"
    head = (f"# study {rs.study.name}, condition {condition}: its resolved experiment.\n"
            f"# seed: set per run (the study's seeds: {list(rs.study.seeds)}); add `seed: S` to\n"
            f"# get the config of the run (condition {condition}, seed S). Replay its champion:\n"
            f"#   neuroevo study replay RESULTS --condition {condition} --seed S --out F.mcap\n")
    return head + yaml.safe_dump(d, sort_keys=False, allow_unicode=True)


def _champion(run_dir: pathlib.Path, genome: dict):
    """The run's champion (``champion_from_checkpoint``), located by the analysis' own
    record of it (generation, index, sha256) instead of reading the whole run log."""
    from neuroevo.runs import checkpoint as ck
    from neuroevo.runs.champion import champion_from_checkpoint, find_champion
    meta, arrays, path = ck.load_latest(run_dir)
    entry = [{"generation": genome.get("generation"), "index": genome.get("index", 0),
              "genes_sha256": genome.get("genes_sha256")}] if genome.get("genes_sha256") else []
    champ = champion_from_checkpoint(meta, arrays, path, entry)
    if champ.note is not None:                  # not the analysed genome: the full definition
        champ = find_champion(run_dir, latest=(meta, arrays, path))
    return champ


def write_results(out, rs, rows: list) -> dict:
    """Write ``conditions/*.yaml`` and ``champions/*.json`` into the study folder ``out``
    (module docstring) for the analysed runs ``rows`` (``folder.collect_runs``);
    returns ``{"conditions": [...], "champions": [...]}`` (paths relative to ``out``)."""
    from genomes import io as gio
    from neuroevo.config import resolve_encoding, resolve_plant
    from neuroevo.runs.checkpoint import atomic_write_bytes
    from neuroevo.study.folder import run_folder
    out = pathlib.Path(out)
    done: dict = {"conditions": [], "champions": []}
    for c in rs.conditions:
        p = condition_file(out, c)
        p.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(p, _condition_text(rs, c).encode("utf-8"))
        done["conditions"].append(str(p.relative_to(out)))
    encs: dict = {}
    for r in rows:
        c, s = r["condition"], int(r["seed"])
        target = champion_file(out, c, s)
        genome = ((r.get("final") or {}).get("genome") or {})
        if target.is_file():
            try:
                old = json.loads(target.read_text(encoding="utf-8")).get("metadata", {})
            except (OSError, json.JSONDecodeError):
                old = {}
            if old.get("genes_sha256") and old.get("genes_sha256") == genome.get("genes_sha256"):
                done["champions"].append(str(target.relative_to(out)))
                continue
        run_dir = run_folder(out, c, s)
        if not run_dir.is_dir():
            continue
        champ = _champion(run_dir, genome)
        if c not in encs:
            cfg = rs.run_config(c, s)
            encs[c] = resolve_encoding(cfg, resolve_plant(cfg))
        target.parent.mkdir(parents=True, exist_ok=True)
        gio.save_genome(target, encs[c], champ.genes, fitness=[champ.score], metadata={
            "study": rs.study.name, "condition": c, "seed": s,
            "generation": int(champ.generation), "index": int(champ.index),
            "score": float(champ.score), "genes_sha256": champ.genes_sha256,
            "checkpoint_generation": int(champ.checkpoint_generation),
            "definition": "neuroevo.runs.champion (the newest checkpoint's hall-of-fame best)"})
        done["champions"].append(str(target.relative_to(out)))
    return done


def condition_config(results, condition: str, seed: int):
    """The validated ``ExperimentConfig`` of (``condition``, ``seed``) from a results folder's
    ``conditions/<condition>.yaml``; ``UserError`` naming what is missing."""
    from neuroevo.config import parse_experiment
    results = pathlib.Path(results)
    if not results.is_dir():
        raise UserError(f"{results}: no such results folder")
    p = condition_file(results, condition)
    if not p.is_file():
        known = sorted(q.stem for q in (results / CONDITIONS).glob("*.yaml"))
        raise UserError(f"condition: {condition!r} is not a condition of {results} ("
                        + (f"known: {', '.join(known)}" if known else
                           f"no {CONDITIONS}/*.yaml there: not a study's results folder") + ")")
    data = yaml.safe_load(p.read_text(encoding="utf-8")) or {}
    data["seed"] = int(seed)
    return parse_experiment(yaml.safe_dump(data, sort_keys=False), str(p))


def champion_path(results, condition: str, seed: int) -> pathlib.Path:
    """``champions/<condition>-s<seed>.json`` of a results folder; ``UserError`` (naming
    the seeds there are) when it is missing."""
    p = champion_file(results, condition, seed)
    if not p.is_file():
        have = sorted(int(q.stem.rsplit("-s", 1)[1]) for q in
                      (pathlib.Path(results) / CHAMPIONS).glob(f"{condition}-s*.json")
                      if q.stem.rsplit("-s", 1)[1].isdigit())
        raise UserError(f"seed: {int(seed)}: no champion {p} ("
                        + (f"seeds of {condition}: {', '.join(map(str, have))}" if have else
                           f"no champions of {condition} there") + ")")
    return p

