"""neuroevo: evolve pulse-coded (spiking) controllers for the seed's single-joint limb.

The public API (``import neuroevo as ne``; ``neuroevo.api`` for the details)::

    ne.load_config(path_or_dict, overrides=None) -> ExperimentConfig
    ne.evolve(config, run_dir=None, generations=None) -> Run
    ne.load_run(path) -> Run          # .config .history .records .champion() .genomes(g)
                                      # .replay(genome=None, episodes=None, probe=None) .resume(n)
    ne.recruitment(episode) -> dict   # recruitment metrics of an Episode
    ne.plot.<name>(..., ax=None)      # every plot, into your Axes (neuroevo.plot)
    ne.study.load(path) -> Study      # a study folder and its report
    ne.evaluate(genomes, encoding, task, plant_params, seed, generation, ...)  # one kernel call
    ne.Run, ne.Episode, ne.Champion, ne.Metrics, ne.UserError (a ValueError)

Importing the package is light and changes nothing process-wide: it sets no
environment variable, no numba option and no LLVM flag, and touches no file (the
numba cache folder and the LLVM options are set by ``plant.jit.configure_numba``,
which ``plant/__init__`` calls before its first kernel is decorated). Every name
above is resolved on first use by the module ``__getattr__`` (PEP 562), so
``import neuroevo`` imports neither numba kernels nor pydantic, DEAP, scipy or
matplotlib, and a script that only reads a run never compiles a kernel.

The subpackages, lowest layer first (``docs/architecture.md``): ``errors`` and
``version`` (the error class, the code version) -> ``sim`` (tasks, the
closed-loop kernels, evaluation) -> ``config`` (the experiment schema) ->
``evolution`` (algorithms, operators, the generation loop, fitness) ->
``backends`` (local, Dask) -> ``view`` (plots, Foxglove) -> ``runs`` (run
folders, checkpoints, run log, replay, the champion) -> ``analysis``, ``study``
and ``export`` (finished runs), with ``api``, ``plot`` and ``cli`` on top.
"""

__all__ = ["evaluate", "Metrics", "load_config", "evolve", "load_run", "recruitment", "Run",
           "Episode", "Champion", "UserError", "plot", "study"]

def evaluate(genomes, encoding, task, plant_params, seed, generation, **kwargs):
    """Score a population: :func:`neuroevo.sim.evaluate.evaluate` (imported on first call)."""
    from neuroevo.sim.evaluate import evaluate as _evaluate

    return _evaluate(genomes, encoding, task, plant_params, seed, generation, **kwargs)


def __getattr__(name):
    # explicit imports (not strings) so that tests/test_layering.py sees every dependency
    if name in ("load_config", "evolve", "load_run", "recruitment", "Run"):
        import neuroevo.api as mod
    elif name == "Metrics":
        from neuroevo.sim import evaluate as mod
    elif name == "Episode":
        from neuroevo.runs import episode as mod
    elif name == "Champion":
        from neuroevo.runs import champion as mod
    elif name == "UserError":
        from neuroevo import errors as mod
    elif name == "plot":
        import neuroevo.plot as value
    elif name == "study":
        import neuroevo.study as value
    else:
        raise AttributeError(f"module 'neuroevo' has no attribute {name!r}")
    if name not in ("plot", "study"):
        value = getattr(mod, name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
