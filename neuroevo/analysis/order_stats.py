"""Re-export of :mod:`neuroevo.metrics.order_stats` (its import path before issue 23)."""
from neuroevo.metrics.order_stats import *  # noqa: F401,F403
from neuroevo.metrics.order_stats import __all__  # noqa: F401
