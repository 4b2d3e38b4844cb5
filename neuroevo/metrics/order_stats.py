"""Order statistics of a motor-unit pool's recruitment (issue 20, ``docs/recruitment.md``).

- :func:`kendall_tau_b`: Kendall's tau_b of unit size against recruitment threshold
  (``scipy.stats.kendalltau``, variant b, ties handled);
- :func:`tau_b_null`: its exact permutation null for a pool's mix of sizes (the
  q-multinomial distribution of inversions, MacMahon), and
  :func:`quantile_975_weighted` of such a null;
- :func:`recruitment_range`: the highest over the lowest recruited threshold.

Pure functions of arrays; :mod:`neuroevo.metrics.recruitment` uses and re-exports them.
"""
from __future__ import annotations

import functools
import math
from typing import Sequence

import numpy as np

#: decimals rho, tau_b and their nulls are rounded to, so that equal values compare equal
RHO_DECIMALS = 12

__all__ = ["kendall_tau_b", "tau_b_null", "quantile_975_weighted", "recruitment_range",
           "RHO_DECIMALS"]


def kendall_tau_b(sizes: Sequence[float], thresholds: Sequence[float]) -> float:
    """Kendall tau_b [-] of ``sizes`` (n,) against ``thresholds`` (n,) (``scipy.stats.kendalltau``,
    variant b: ties in either handled). NaN thresholds (never recruited) rank above every
    finite one, tied among themselves. NaN (no warning) with n < 2 or all sizes or all
    thresholds tied."""
    from scipy.stats import kendalltau

    s = np.asarray(sizes, dtype=np.float64)
    t = np.asarray(thresholds, dtype=np.float64)
    if s.shape != t.shape or s.ndim != 1:
        raise ValueError(f"kendall_tau_b: sizes {s.shape} and thresholds {t.shape} must be equal (n,)")
    t = np.where(np.isnan(t), np.inf, t)
    if s.size < 2 or np.all(s == s[0]) or np.all(t == t[0]):
        return math.nan
    return float(np.round(kendalltau(s, t, variant="b").statistic, RHO_DECIMALS))


def _q_binomial(n: int, m: int) -> np.ndarray:
    """Coefficients (float64, index = power of q) of the Gaussian binomial [n choose m]_q:
    the number of words of m ones and n - m zeros with each number of inversions."""
    m = min(m, n - m)
    # Pascal's rule [N, j] = [N - 1, j - 1] + q^j [N - 1, j], rows N = 0..n, j = 0..m
    row = [np.ones(1)] + [np.zeros(1)] * m
    for N in range(1, n + 1):
        new = [np.ones(1)]
        for j in range(1, min(N, m) + 1):
            a, b = row[j - 1], row[j] if j < N else np.zeros(0)
            out = np.zeros(max(a.size, b.size + j))
            out[:a.size] += a
            out[j:j + b.size] += b
            new.append(out)
        row = new + [np.zeros(1)] * (m + 1 - len(new))
    return row[m]


@functools.lru_cache(maxsize=64)
def _tau_null(groups: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(values, probabilities) of tau_b's null for size classes of these counts (sorted)."""
    n = sum(groups)
    n0 = n * (n - 1) // 2
    pairs = n0 - sum(g * (g - 1) // 2 for g in groups)  # pairs of different size
    if n < 2 or pairs == 0:
        return np.empty(0), np.empty(0)
    # inversions D of a random word over the classes: the q-multinomial coefficient,
    # the product of [N_j choose n_j]_q with N_j the first j classes' count
    dist, cum = np.ones(1), 0
    for g in groups:
        cum += g
        dist = np.convolve(dist, _q_binomial(cum, g))
    dist = dist / dist.sum()
    d = np.arange(dist.size)
    vals = np.round((pairs - 2 * d) / math.sqrt(pairs * n0), RHO_DECIMALS)  # S = C - D
    order = np.argsort(vals, kind="stable")
    v, pr = vals[order], dist[order]
    v.setflags(write=False)
    pr.setflags(write=False)
    return v, pr


def tau_b_null(sizes: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """tau_b's exact permutation null for a unit mix: ``(values, probabilities)``, values
    sorted ascending [-]: tau_b of ``sizes`` (ties as they are) against a uniformly random
    permutation of distinct threshold ranks.  Empty when tau_b is undefined for the mix.

    With classes of equal size of counts ``n_1 .. n_k`` (ascending size), ``n0 = n(n-1)/2``
    and ``P = n0 - sum n_j (n_j - 1) / 2`` pairs of different size, a random order's
    discordant pairs ``D`` are the inversions of a uniformly random word with ``n_j``
    letters ``j``, distributed as the coefficients of the q-multinomial
    ``[n; n_1, ..., n_k]_q`` (MacMahon); ``tau_b = (P - 2 D) / sqrt(P n0)``.  Exact for any
    pool; cached per mix."""
    s = np.asarray(sizes, dtype=np.float64)
    if s.size < 2:
        return np.empty(0), np.empty(0)
    _, counts = np.unique(s, return_counts=True)
    return _tau_null(tuple(int(c) for c in counts))


def quantile_975_weighted(vals: np.ndarray, prob: np.ndarray) -> float:
    """Smallest q of ``vals`` (sorted) with P(value <= q) >= 0.975."""
    if vals.size == 0:
        return math.nan
    k = int(np.searchsorted(np.cumsum(prob), 0.975 - 1e-12, side="left"))
    return float(vals[min(k, vals.size - 1)])


def recruitment_range(thresholds: Sequence[float]) -> float:
    """Highest over lowest recruitment threshold of the recruited units [-] (NaN = never
    recruited, left out); NaN with fewer than 2 recruited or a lowest threshold <= 0."""
    t = np.asarray(thresholds, dtype=np.float64)
    t = t[~np.isnan(t)]
    if t.size < 2 or not t.min() > 0.0:
        return math.nan
    return float(t.max() / t.min())
