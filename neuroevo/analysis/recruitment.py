"""Re-export of :mod:`neuroevo.metrics.recruitment` (its import path before issue 23).

The metrics moved to ``neuroevo/metrics/``, a layer below ``runs/`` and ``view/``;
this module keeps ``from neuroevo.analysis.recruitment import ...`` working.
"""
from neuroevo.metrics.recruitment import *  # noqa: F401,F403
from neuroevo.metrics.recruitment import __all__  # noqa: F401
