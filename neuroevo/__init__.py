"""neuroevo: evolve pulse-coded (spiking) controllers for the seed's single-joint limb.

``neuroevo.evaluate(genomes, encoding, task, plant_params, seed, generation, ...)``
scores a population in one fused numba kernel call (see :mod:`neuroevo.evaluate`).
Importing the package is light: it imports ``plant.jit`` (numba, and the
numba cache folder keyed by the code version, which must be set before any
``njit(cache=True)`` decoration) and nothing else; the kernels are neither
imported nor compiled until ``neuroevo.evaluate`` is first called.

``neuroevo.evaluate`` is the module :mod:`neuroevo.evaluate`, made callable:
calling it calls :func:`neuroevo.evaluate.evaluate` (a package attribute and a
submodule of the same name cannot be told apart by Python's import system, so
the module itself is the function).
"""

import plant.jit  # noqa: F401  (first: numba cache keyed by code version, see plant/jit.py)

__all__ = ["evaluate", "Metrics"]


def __getattr__(name):
    if name in ("evaluate", "Metrics"):
        import importlib

        mod = importlib.import_module("neuroevo.evaluate")
        return mod if name == "evaluate" else mod.Metrics
    raise AttributeError(f"module 'neuroevo' has no attribute {name!r}")
