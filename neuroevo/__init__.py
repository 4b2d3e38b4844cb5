"""neuroevo: evolve pulse-coded (spiking) controllers for the seed's single-joint limb.

``neuroevo.evaluate(genomes, encoding, task, plant_params, seed, generation, ...)``
scores a population in one fused numba kernel call; it is
:func:`neuroevo.sim.evaluate.evaluate` (see there for the arguments).
Importing the package is light: it imports ``core.jit`` (numba, and the
numba cache folder keyed by the code version, which must be set before any
``njit(cache=True)`` decoration) and nothing else; the kernels are neither
imported nor compiled until ``neuroevo.evaluate`` is first called.

The subpackages follow the flow of a run (``docs/architecture.md``):
``config`` (experiment schema) -> ``sim`` (tasks, closed-loop kernel,
evaluation) -> ``evolution`` (algorithms, operators, the generation loop,
fitness) -> ``backends`` (local, Dask) -> ``runs`` (run folders, checkpoints,
run log, replay) -> ``view`` (plots, Foxglove), with ``analysis``
(recruitment metrics), ``study`` and ``export`` beside them and ``cli`` on top.
"""

import core.jit  # noqa: F401  (first: numba cache keyed by code version, see core/jit.py)

__all__ = ["evaluate", "Metrics"]


def evaluate(genomes, encoding, task, plant_params, seed, generation, **kwargs):
    """Score a population: :func:`neuroevo.sim.evaluate.evaluate` (imported on first call)."""
    from neuroevo.sim.evaluate import evaluate as _evaluate

    return _evaluate(genomes, encoding, task, plant_params, seed, generation, **kwargs)


def __getattr__(name):
    if name == "Metrics":
        from neuroevo.sim.evaluate import Metrics

        return Metrics
    raise AttributeError(f"module 'neuroevo' has no attribute {name!r}")
