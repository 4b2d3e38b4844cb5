"""Studies: one base experiment under named conditions x seeds, with statistics (issue 11).

- :mod:`neuroevo.study.schema`: the study file (strict pydantic model, JSON Schema) and
  :func:`~neuroevo.study.schema.load_study`, which validates every condition up front;
- :mod:`neuroevo.study.run`: :func:`~neuroevo.study.run.run_study` /
  :func:`~neuroevo.study.run.resume_study`, each (condition, seed) an ordinary run folder,
  locally or several at once on Dask;
- :mod:`neuroevo.study.report`: medians with bootstrap CIs, Wilcoxon, Mann-Whitney U
  (Holm), Wilson shares; study.json / .csv / .md and plots;
- :mod:`neuroevo.study.stats`: the statistics, NaN-safe;
- :mod:`neuroevo.study.columns`: the per-run columns a study will produce (known before
  it runs) and each run's values; :mod:`neuroevo.study.predictions`: the verdicts of a
  registered ``predictions:`` block;
- :mod:`neuroevo.study.results`: champions and condition configs beside the report;
  :mod:`neuroevo.study.replay`: ``neuroevo study replay`` from those alone.
- :mod:`neuroevo.study.worker_preload`: what the Dask workers of a study import once, in
  the forkserver they are forked from;
- :mod:`neuroevo.study.folder`: a study folder's layout and rows, and :func:`load`
  (``neuroevo.study.load(path) -> Study``, imported on first use so that importing the
  package stays light; its subcommands are ``neuroevo.cli_study``).
"""

__all__ = ["load", "Study"]


def __getattr__(name):
    if name in ("load", "Study"):
        from neuroevo.study import folder
        return getattr(folder, name)
    raise AttributeError(f"module 'neuroevo.study' has no attribute {name!r}")
