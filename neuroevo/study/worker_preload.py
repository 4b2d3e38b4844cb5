"""What a study's Dask workers load once, in the forkserver they are forked from.

``neuroevo.study.run`` starts its ``LocalCluster`` with the ``forkserver``
multiprocessing method and this module as the forkserver's preload: the
forkserver imports it once, and every worker forked from it starts with the
modules imported and numba's typing and target registries built, instead of
doing that on its first task (about 1.5-2 s per worker, measured, plus 0.4 s
on the first kernel call).  It also fills the cache of rho's exact
permutation null for the default plant's unit mix (0.1 s), and loads
matplotlib (Agg) with its fonts for the report's plots (0.4-0.7 s).

Nothing here starts a thread or runs a kernel, so forking after it is safe,
and nothing here decides a result: a worker forked from it computes the same
bits as a spawned one (the study's tests compare a Dask study to a local one).
"""
from __future__ import annotations

import distributed  # noqa: F401
import mcap.reader  # noqa: F401
import numpy as np
import scipy.stats  # noqa: F401

import neuroevo.analysis.analyze  # noqa: F401
import neuroevo.analysis.baselines  # noqa: F401
import neuroevo.config  # noqa: F401
import neuroevo.evolution  # noqa: F401
import neuroevo.runs.run  # noqa: F401
import neuroevo.runs.runlog  # noqa: F401
import neuroevo.sim.evaluate  # noqa: F401
import neuroevo.study.run  # noqa: F401


def _warm() -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(1, 1))           # the font cache and the text engine loaded
    fig.text(0.5, 0.5, "x")
    fig.canvas.draw()
    plt.close(fig)
    from numba.core.registry import cpu_target
    cpu_target.typing_context.refresh()
    cpu_target.target_context.refresh()
    try:
        from plant.params import PlantParams
        from neuroevo.analysis.recruitment import rho_null, unit_sizes
        params = PlantParams()
        c0, _ = unit_sizes(params)
        mus = np.asarray(params.mu_muscle)
        for m in np.unique(mus):
            rho_null(c0[mus == m])
    except Exception:  # noqa: BLE001 - a warm-up only: the worker computes it when needed
        pass


_warm()
