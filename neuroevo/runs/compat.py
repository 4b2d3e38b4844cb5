"""Can a checkpoint be resumed under this config and this code?  (:func:`check_compatible`)"""
from __future__ import annotations

import json

from neuroevo.errors import UserError
from neuroevo.config import ExperimentConfig, RESULT_NEUTRAL_KEYS, config_hash, resolved_dict
from neuroevo.runs import checkpoint as ck

__all__ = ["check_compatible", "json_diff"]


def json_diff(a, b, prefix: str = "", skip_top=()) -> list[str]:
    """Where two JSON-like values differ, one ``"dotted.key: old -> new"`` line each (a key
    only on one side: ``(absent)``), keys in sorted order; ``skip_top``: top-level keys
    not compared.  Used for a changed experiment (here) and a changed study
    (``neuroevo.study.run``)."""
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if not prefix and k in skip_top:
                continue
            p = f"{prefix}{k}"
            if k not in a:
                out.append(f"{p}: (absent) -> {json.dumps(b[k])}")
            elif k not in b:
                out.append(f"{p}: {json.dumps(a[k])} -> (absent)")
            else:
                out.extend(json_diff(a[k], b[k], p + "."))
    elif a != b:
        out.append(f"{prefix[:-1]}: {json.dumps(a)} -> {json.dumps(b)}")
    return out


def check_compatible(meta: dict, cfg: ExperimentConfig, force: bool) -> list[str]:
    """Reasons the checkpoint ``meta`` cannot be resumed under ``cfg`` (raises unless ``force``)."""
    problems = []
    if meta["config_hash"] != config_hash(cfg):
        changed = (json_diff(meta["config"], resolved_dict(cfg), skip_top=RESULT_NEUTRAL_KEYS)
                   or ["(config hash differs)"])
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
