"""A study folder's layout and its per-run rows: where each run and its analysis live,
the stored study (``load_resolved``), and the rows every report part reads
(``collect_runs``, ``baseline_rows``).  ``study.report``, ``study.plots`` and
``study.run`` all import this module, and it imports none of them (no circle).

Layout: ``OUT/study.resolved.json`` (the resolved study and its hash),
``OUT/runs/CONDITION/seed_S/`` (a run folder), ``OUT/analysis/CONDITION/seed_S.json``
(its analysis), ``OUT/analysis/baselines/NAME.json``.
"""
from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass
from typing import Any, Optional

from neuroevo.errors import UserError
from neuroevo.study.figures import EXTRA_METRICS, MUSCLES, TYPES, get_metric, is_ordered
from neuroevo.study.schema import ResolvedStudy, study_hash

__all__ = ["Study", "load", "STUDY_RESOLVED", "FORMAT", "VERSION", "MUSCLES", "TYPES", "EXTRA_METRICS",
           "run_folder", "analysis_file", "load_resolved", "get_metric", "is_ordered",
           "collect_runs", "baseline_rows"]

STUDY_RESOLVED = "study.resolved.json"
FORMAT = "neuroevo-study"
VERSION = 1

def collect_runs(out) -> tuple[Any, str, list[dict], list[str]]:
    """``(resolved study, hash, rows, missing)``: one row per analysed run, in study order."""
    out = pathlib.Path(out)
    rs, h = load_resolved(out)
    rows, missing = [], []
    for c in rs.conditions:
        for s in rs.study.seeds:
            p = analysis_file(out, c, s)
            if not p.is_file():
                missing.append(f"{c}/seed_{s}")
                continue
            rec = json.loads(p.read_text(encoding="utf-8"))
            ana = rec.get("analysis") or {}
            rows.append({"condition": c, "seed": int(s), "generation": rec["generation"],
                         "cost": rec["best_fitness"], "terms": rec.get("best_terms", {}),
                         "final": ana.get("final"), "gen0": ana.get("gen0"),
                         "series": ana.get("series")})
    return rs, h, rows, missing


def run_folder(out, condition: str, seed: int) -> pathlib.Path:
    """``OUT/runs/CONDITION/seed_S``."""
    return pathlib.Path(out) / "runs" / condition / f"seed_{int(seed)}"


def analysis_file(out, condition: str, seed: int) -> pathlib.Path:
    """``OUT/analysis/CONDITION/seed_S.json``."""
    return pathlib.Path(out) / "analysis" / condition / f"seed_{int(seed)}.json"


def load_resolved(out) -> tuple[ResolvedStudy, str]:
    """The study stored in a study folder, its hash checked; raises UserError."""
    from neuroevo.study.schema import StudyConfig

    out = pathlib.Path(out)
    if not out.is_dir():
        raise UserError(f"{out}: no such study folder")
    p = out / STUDY_RESOLVED
    if not p.is_file():
        raise UserError(f"{out}: not a study folder (no {STUDY_RESOLVED}; start a study with "
                        "`neuroevo study run STUDY.yaml --out DIR`)")
    try:
        meta = json.loads(p.read_text(encoding="utf-8"))
        if meta.get("format") != FORMAT:
            raise ValueError(f"format {meta.get('format')!r}")
        r = meta["resolved"]
        rs = ResolvedStudy(StudyConfig.model_validate(r["study"]),
                           pathlib.Path(r["study_file"]) if r.get("study_file") else None,
                           pathlib.Path(r["base_file"]) if r.get("base_file") else None,
                           r["experiments"], r.get("baselines", {}), r.get("base_data"))
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
        raise UserError(f"{p}: not a readable study record ({exc})") from None
    if study_hash(rs) != meta.get("hash"):
        raise UserError(f"{p}: its contents do not match its recorded hash (edited by hand?); "
                        "refusing to resume")
    return rs, meta["hash"]


def baseline_rows(out: pathlib.Path, rs) -> dict:
    """``{baseline name: its row (cost, genome, per-muscle figures) or None}``."""
    rows = {}
    for name in rs.baselines:
        p = out / "analysis" / "baselines" / f"{name}.json"
        if not p.is_file():
            rows[name] = None
            continue
        rec = json.loads(p.read_text(encoding="utf-8"))
        a = rec.get("analysis") or {}
        row: dict = {"cost": rec.get("cost"), "genome": rec.get("genome")}
        for m in MUSCLES:
            row[m] = {"rho": get_metric(a, m, "rho"), "rho_null_975": get_metric(a, m, "rho_null_975"),
                      "concordance": get_metric(a, m, "concordance"), "ordered": is_ordered(a, m)}
            for nm, key, sub in EXTRA_METRICS:
                row[m][nm] = get_metric(a, m, key, sub)
        rows[name] = row
    return rows




STUDY_REPORT = "study.json"


@dataclass
class Study:
    """A study folder (``neuroevo study run``'s output), as read by :func:`load`.

    ``path``; ``resolved``: the stored study (``schema.ResolvedStudy``: the study
    config, its experiments per condition); ``hash``; ``rows``: one dict per analysed
    run (``condition``, ``seed``, ``generation``, ``cost``, ``terms``, ``final``,
    ``gen0``, ``series``), in study order; ``missing``: ``"CONDITION/seed_S"`` of the
    runs without an analysis; ``report``: ``study.json`` (medians, CIs, tests) when
    written, else None (``neuroevo study report`` writes it)."""

    path: pathlib.Path
    resolved: Any
    hash: str
    rows: list
    missing: list
    report: Optional[dict]

    @property
    def conditions(self) -> list:
        return list(self.resolved.conditions)

    def run_dir(self, condition: str, seed: int) -> pathlib.Path:
        """The run folder of (``condition``, ``seed``) (open it with ``neuroevo.load_run``)."""
        if condition not in self.resolved.conditions:
            raise UserError(f"condition: {condition!r} is not a condition of {self.path} "
                            f"(known: {', '.join(self.resolved.conditions)})")
        return run_folder(self.path, condition, seed)


def load(path) -> Study:
    """The study folder ``path`` (its stored study checked against its hash); ``ValueError``
    (``UserError``) when it is none."""
    out = pathlib.Path(path)
    rs, h, rows, missing = collect_runs(out)
    rp = out / STUDY_REPORT
    report = json.loads(rp.read_text(encoding="utf-8")) if rp.is_file() else None
    return Study(path=out, resolved=rs, hash=h, rows=rows, missing=missing, report=report)
