"""Which code decided a run's results: a hash of the result-deciding sources.

:func:`code_version` is what a checkpoint records and what a resume and a Dask
worker compare: the sha256 of every ``.py`` file of the result packages
(:data:`RESULT_PACKAGES`) but the result-neutral parts (:data:`RESULT_NEUTRAL`),
found in the tree, so a module added later is covered without editing a list.
The files are read as text, never imported: this module imports none of the project.
"""
from __future__ import annotations

import hashlib
import json
import pathlib
from importlib.metadata import PackageNotFoundError, version
from typing import Optional

__all__ = ["RESULT_PACKAGES", "RESULT_NEUTRAL", "result_sources", "code_version"]

_ROOT = pathlib.Path(__file__).resolve().parent.parent

#: Packages whose sources decide the results of a run (relative to the repo root).
RESULT_PACKAGES = ("plant", "genomes", "neuroevo")

#: Parts of those packages that cannot change a run's results (views, exports,
#: the command line, benchmarks, analysis of finished runs, study bookkeeping,
#: the recruitment probes and the run log's per-generation recruitment records).
#: Everything else found under ``RESULT_PACKAGES`` is hashed, so a new module
#: counts by default.
RESULT_NEUTRAL = ("neuroevo/view", "neuroevo/export", "neuroevo/analysis", "neuroevo/study",
                  "neuroevo/cli.py", "neuroevo/bench.py", "neuroevo/sim/probes.py",
                  "neuroevo/runs/recruitment_log.py")


def result_sources(root: pathlib.Path = _ROOT) -> list[pathlib.Path]:
    """Every ``.py`` file under :data:`RESULT_PACKAGES` but :data:`RESULT_NEUTRAL`, sorted."""
    out = []
    for pkg in RESULT_PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            rel = f.relative_to(root).as_posix()
            if not any(rel == n or rel.startswith(n + "/") for n in RESULT_NEUTRAL):
                out.append(f)
    return out


_CODE_VERSION: Optional[dict] = None


def code_version() -> dict:
    """``{"package": version, "sources": {relpath: sha256}, "sha256": combined}``.

    Computed once per process, when this module is imported (``neuroevo.runs.checkpoint``
    and ``neuroevo.backends.dask_cluster`` import it with the kernels' modules,
    before anything compiles), so it names the code this process loaded even if
    the files are edited while it runs.  A copy is returned.
    """
    global _CODE_VERSION
    if _CODE_VERSION is None:
        try:
            pkg = version("neuroevo")
        except PackageNotFoundError:  # pragma: no cover
            pkg = "0+unknown"
        files = {f.relative_to(_ROOT).as_posix(): hashlib.sha256(f.read_bytes()).hexdigest()
                 for f in result_sources(_ROOT)}
        combined = hashlib.sha256(json.dumps([pkg, sorted(files.items())]).encode()).hexdigest()
        _CODE_VERSION = {"package": pkg, "sources": files, "sha256": combined}
    return json.loads(json.dumps(_CODE_VERSION))


code_version()  # at import: see its docstring
