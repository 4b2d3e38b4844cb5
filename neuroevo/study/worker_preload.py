"""What a study's Dask workers load once, in the forkserver they are forked from.

``neuroevo.study.run`` starts its ``LocalCluster`` with the ``forkserver``
multiprocessing method and this module as the forkserver's preload: the
forkserver imports it once, and every worker forked from it starts with the
modules imported and numba's typing and target registries built, instead of
doing that on its first task (about 1.5-2 s per worker, measured, plus 0.4 s
on the first kernel call).  It does not fill rho's permutation-null cache:
ranking takes ``scipy.stats.rankdata``, and scipy.stats is not imported here
(below); a worker fills the cache on its first analysis (0.1 s).

It holds what the runs and their analyses need, nothing for the report:
the forkserver's import is the longest part of a study's start, and the
workers wait for it.  ``scipy.stats`` (0.7 s) and matplotlib with its fonts
(0.5 s) are imported by the two report tasks at the end, at once, on two
workers (measured on a 4-run study: cluster start 1.8-2.1 s -> 0.95-1.1 s,
report 0.8-0.9 s -> 1.3-1.5 s).

Nothing here starts a thread or runs a kernel, so forking after it is safe,
and nothing here decides a result: a worker forked from it computes the same
bits as a spawned one (the study's tests compare a Dask study to a local one).
"""
from __future__ import annotations

import distributed  # noqa: F401
import mcap.reader  # noqa: F401
import neuroevo.analysis.analyze  # noqa: F401
import neuroevo.analysis.baselines  # noqa: F401
import neuroevo.config  # noqa: F401
import neuroevo.evolution  # noqa: F401
import neuroevo.runs.run  # noqa: F401
import neuroevo.runs.runlog  # noqa: F401
import neuroevo.sim.evaluate  # noqa: F401
import neuroevo.study.run  # noqa: F401


def _warm() -> None:
    from numba.core.registry import cpu_target
    cpu_target.typing_context.refresh()
    cpu_target.target_context.refresh()


_warm()
