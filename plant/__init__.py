"""The seed's single-joint limb: two Hill-type muscles made of motor units.

Seed: R. Wells, "Kinetics and Muscle Modeling of a Single Degree of Freedom
Joint, Part I: Mechanics" (2003).  ``docs/model.md`` maps every seed equation
to the function that implements it and lists every departure.

Public API::

    from plant import PlantParams, simulate, simulate_batch
    p = PlantParams()                       # documented defaults
    tr = simulate(p, pulses, theta0=1.2)    # pulses: (n_steps, p.n_mu) bool
"""

from plant.jit import configure_numba

# first, before any kernel is decorated: numba's cache folder for this code version
# and the LLVM options (plant/jit.py); ``import neuroevo`` alone does not get here
configure_numba()

from plant.params import PlantArrays, PlantParams, PlantParamsError  # noqa: E402
from plant.simulate import Trajectory, simulate, simulate_batch  # noqa: E402

__all__ = ["PlantArrays", "PlantParams", "PlantParamsError", "Trajectory", "simulate", "simulate_batch"]
