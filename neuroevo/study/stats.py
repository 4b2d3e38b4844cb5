"""Statistics over seeds: the figures of a study report, NaN-safe.

Every function takes plain sequences of floats (``None`` and NaN are dropped
first: an undefined metric of one seed is missing data, not a number) and
returns plain Python floats or ``None`` where a figure is undefined, so the
results go straight into ``json.dumps(..., allow_nan=False)``.  None of them
warns or raises on degenerate data (n < 2, all values equal).

- :func:`median_ci`: the median and a 95 % bootstrap CI of the median
  (``scipy.stats.bootstrap``, percentile method, :data:`N_RESAMPLES`
  resamples, a fixed seed :data:`BOOTSTRAP_SEED`; computed by its steps, the
  resample indices of a sample size drawn once, the resample medians by a row
  sort: the same bits, about 3x faster).  The percentile method
  rather than BCa: BCa's jackknife acceleration is undefined when the median
  of every leave-one-out sample is the same (frequent with 8 seeds and tied
  values), and then gives NaN.
- :func:`wilcoxon_p`: one-sample two-sided Wilcoxon signed-rank test of the
  values against ``mu`` (``scipy.stats.wilcoxon``, zeros dropped, exact
  distribution where scipy uses it; for tied samples of up to 13 values, where
  scipy runs an exact permutation test one resample at a time, the same test
  vectorised: the same p, 25x faster).
- :func:`mannwhitney_p`: two-sided Mann-Whitney U test of two samples
  (``scipy.stats.mannwhitneyu``, ``method="auto"``: exact for small samples
  without ties).
- :func:`holm`: Holm's step-down adjustment of a family of p values.
- :func:`wilson`: the Wilson score interval of a share ``k / n``.
"""
from __future__ import annotations

import functools
import math
import warnings
from typing import Iterable, Optional, Sequence

import numpy as np

__all__ = ["clean", "median_ci", "wilcoxon_p", "mannwhitney_p", "holm", "wilson",
           "BOOTSTRAP_SEED", "N_RESAMPLES", "Z95"]

#: seed of the bootstrap's numpy Generator (fixed: a report is reproducible)
BOOTSTRAP_SEED = 20261215
#: bootstrap resamples
N_RESAMPLES = 9999
#: the 97.5 % quantile of the standard normal (two-sided 95 %)
Z95 = 1.959963984540054


def clean(values: Iterable) -> np.ndarray:
    """``values`` as a float64 array (n,) without None and NaN."""
    a = np.asarray([float(v) for v in values if v is not None], dtype=np.float64)
    return a[~np.isnan(a)]


def _f(x) -> Optional[float]:
    x = float(x)
    return None if math.isnan(x) else x


def median_ci(values: Iterable, confidence: float = 0.95) -> dict:
    """``{"median", "ci95": [lo, hi], "n"}`` of ``values`` (None/NaN dropped).

    n = 0: median and CI None; n = 1 or all values equal: the CI is
    ``[x, x]`` (no spread to resample).  Otherwise the percentile bootstrap
    CI of the median."""
    x = clean(values)
    n = int(x.size)
    if n == 0:
        return {"median": None, "ci95": [None, None], "n": 0}
    med = float(np.median(x))
    if n == 1 or np.all(x == x[0]):
        return {"median": med, "ci95": [med, med], "n": n}
    lo, hi = _bootstrap_median_ci(x, confidence)
    return {"median": med, "ci95": [_f(lo), _f(hi)], "n": n}


@functools.lru_cache(maxsize=64)
def _resample_index(n: int) -> np.ndarray:
    """``(N_RESAMPLES, n)`` indices of the bootstrap resamples of a sample of ``n``: the
    draws ``scipy.stats.bootstrap`` makes from ``default_rng(BOOTSTRAP_SEED)`` (one batch),
    the same for every sample of that size, so drawn once."""
    i = np.random.default_rng(BOOTSTRAP_SEED).integers(0, n, (N_RESAMPLES, n))
    i.setflags(write=False)
    return i


def _row_medians(a: np.ndarray) -> np.ndarray:
    """``np.median(a, axis=-1)`` of a 2-D float array without NaN, by sorting the rows
    (3-4x faster than numpy's partition for rows of a few values): the middle value, or
    the two middle ones added and halved, as ``np.median`` averages them: the same bits.
    An array holding a zero goes to ``np.median`` itself: which of -0.0 and +0.0 a sort
    and a partition put in the middle differs."""
    n = a.shape[-1]
    if n == 0 or (a == 0).any():
        return np.median(a, axis=-1)
    s = np.sort(a, axis=-1)
    return s[:, n // 2] if n % 2 else (s[:, n // 2 - 1] + s[:, n // 2]) / 2


def _bootstrap_median_ci(x: np.ndarray, confidence: float) -> tuple[float, float]:
    """The percentile bootstrap CI of the median of ``x`` that ``scipy.stats.bootstrap(
    (x,), np.median, confidence_level=confidence, n_resamples=N_RESAMPLES,
    method="percentile", vectorized=True, random_state=default_rng(BOOTSTRAP_SEED))``
    computes, by its steps (resample indices, medians of the resamples, and
    ``scipy.stats.quantile`` at alpha and 1 - alpha) without its per-call checks, and
    with the indices of a sample size drawn once and the medians by
    :func:`_row_medians`: the same bits (tested against ``scipy.stats.bootstrap``),
    about 3x faster."""
    from scipy.stats import quantile
    theta = _row_medians(x[_resample_index(int(x.size))])
    alpha = np.asarray((1 - confidence) / 2, dtype=theta.dtype)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ci = quantile(theta, np.stack((alpha, 1 - alpha), axis=-1), axis=-1)
    return float(ci[..., 0]), float(ci[..., 1])


def wilcoxon_p(values: Iterable, mu: float = 0.0) -> Optional[float]:
    """Two-sided one-sample Wilcoxon signed-rank p of ``values - mu`` (None if undefined:
    no value differs from ``mu``)."""
    d = clean(values) - float(mu)
    d = d[d != 0.0]
    if d.size == 0:
        return None
    if 1 < d.size <= _PERMUTATION_MAX_N and np.unique(np.abs(d)).size < d.size:
        return _f(_wilcoxon_ties_p(d))
    from scipy.stats import wilcoxon
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            p = wilcoxon(d, alternative="two-sided").pvalue
        except ValueError:
            return None
    return _f(p)


#: up to this size, ``scipy.stats.wilcoxon(method="auto")`` answers a sample with ties
#: by an exact permutation test over all 2**n sign changes
_PERMUTATION_MAX_N = 13


def _r_plus(d: np.ndarray, axis: int = -1) -> np.ndarray:
    """Wilcoxon's statistic ``r_plus`` along ``axis``: the sum of the ranks of ``|d|``
    (ties averaged) where ``d > 0``.  The ranks are multiples of 1/2 and their sums are
    exact in float64, so the values do not depend on how they are added."""
    from scipy.stats import rankdata
    d = np.moveaxis(np.asarray(d, dtype=np.float64), axis, -1)
    r = rankdata(np.abs(d), method="average", axis=-1)
    return np.sum((d > 0).astype(np.float64) * r, axis=-1)


def _wilcoxon_ties_p(d: np.ndarray) -> float:
    """The two-sided p of ``scipy.stats.wilcoxon(d)`` for a sample with tied ``|d|``,
    no zeros and at most :data:`_PERMUTATION_MAX_N` values: scipy then runs
    ``permutation_test`` (sign changes, exact) with a statistic it evaluates one
    resample at a time (25 ms for n = 8); here the same test with the statistic
    vectorised (1 ms), the same null values, hence the same p (checked against
    ``scipy.stats.wilcoxon`` in ``tests/study/test_stats.py``)."""
    from scipy.stats import permutation_test
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = permutation_test((d,), _r_plus, vectorized=True, permutation_type="samples",
                               alternative="two-sided", axis=-1)
    return float(res.pvalue)


def mannwhitney_p(a: Iterable, b: Iterable) -> Optional[float]:
    """Two-sided Mann-Whitney U p of samples ``a`` and ``b`` (None if either is empty;
    1.0 when every value of both is equal)."""
    x, y = clean(a), clean(b)
    if x.size == 0 or y.size == 0:
        return None
    if np.all(np.concatenate((x, y)) == x[0]):
        return 1.0
    from scipy.stats import mannwhitneyu
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = mannwhitneyu(x, y, alternative="two-sided", method="auto").pvalue
    return _f(p)


def holm(pvalues: Sequence[Optional[float]]) -> list[Optional[float]]:
    """Holm-adjusted p values, same order; None entries stay None and are not counted.

    With the m defined p values sorted ascending, ``p_(i)`` (i = 1..m) becomes
    ``min(1, max_{j <= i} (m - j + 1) p_(j))``."""
    idx = [i for i, p in enumerate(pvalues) if p is not None and not math.isnan(p)]
    out: list[Optional[float]] = [None] * len(pvalues)
    m = len(idx)
    order = sorted(idx, key=lambda i: pvalues[i])
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, (m - rank) * float(pvalues[i]))
        out[i] = min(1.0, running)
    return out


def wilson(k: int, n: int, z: float = Z95) -> dict:
    """``{"value": k/n, "ci95": [lo, hi], "k", "n"}``: the Wilson score interval.

    ``lo, hi = (p + z^2/2n -/+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)``;
    n = 0 gives None."""
    k, n = int(k), int(n)
    if n <= 0:
        return {"value": None, "ci95": [None, None], "k": k, "n": n}
    p = k / n
    den = 1.0 + z * z / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo, hi = (centre - half) / den, (centre + half) / den
    lo = 0.0 if k == 0 else max(0.0, lo)            # exact at the ends (no rounding residue)
    hi = 1.0 if k == n else min(1.0, hi)
    return {"value": p, "ci95": [lo, hi], "k": k, "n": n}
