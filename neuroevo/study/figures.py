"""The per-run figures every study part reads, by name: the muscles, the fibre types, the
per-muscle figures reported beside rho and concordance (``EXTRA_METRICS``), and how to read
one out of an analysis dict (``get_metric``, ``is_ordered``).  It imports nothing of
``neuroevo.study``, so ``folder``, ``columns`` and ``schema`` can all use it (no circle)."""
from __future__ import annotations

import math
from typing import Optional

__all__ = ["MUSCLES", "TYPES", "EXTRA_METRICS", "get_metric", "is_ordered"]

MUSCLES = ("muscle1", "muscle2")
TYPES = ("S", "FR", "FF")
#: per-muscle recruitment figures reported beside rho and concordance: (name, key, type or None)
EXTRA_METRICS = (
    [(f"pulse_share_{t}", "pulse_share", t) for t in TYPES]
    + [(f"rate_Hz_{t}", "rate_Hz", t) for t in TYPES]
    + [(f"min_c0_ratio_{t}", "min_c0_ratio", t) for t in TYPES]
    + [("force_cv", "force_cv", None), ("switches_per_s", "switches_per_s", None),
       ("substitutions_per_s", "substitutions_per_s", None)])


def get_metric(d: Optional[dict], muscle: str, key: str, sub: Optional[str] = None):
    """``d[muscle][key]`` (``[sub]``) when it is a number, else None (missing, None, NaN)."""
    if not d:
        return None
    m = d.get(muscle)
    if not isinstance(m, dict):
        return None
    v = m.get(key)
    if sub is not None:
        v = v.get(sub) if isinstance(v, dict) else None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return None if (isinstance(v, float) and math.isnan(v)) else float(v)


def is_ordered(d: Optional[dict], muscle: str) -> bool:
    """rho above its permutation null's 97.5th percentile (both known)."""
    r, q = get_metric(d, muscle, "rho"), get_metric(d, muscle, "rho_null_975")
    return r is not None and q is not None and r > q
