"""Recruitment metrics of one traced episode (issue 10, ``docs/recruitment.md``).

``recruitment_metrics(trace, c0_nominal=..., f_max_N=...) -> dict`` measures
one normalised episode trace (the dict of
``neuroevo.sim.episode_trace.episode_trace``; it reads ``dt_s``, ``time_s``,
``force`` (n, 2) [N], ``c0`` (n, n_mu) [gf], ``pulses`` (n, n_mu) [0/1],
``unit_names``, ``unit_types``, ``unit_muscle``) and returns a JSON-ready dict
(plain floats, ints, bools, lists; ``None`` where a figure is undefined, so
``json.dumps(..., allow_nan=False)`` works):

``{"muscle1": {...}, "muscle2": {...}, "settings": {...}}``

Per muscle (``n_m`` = the muscle's units, in trace order; ``{S, FR, FF}`` = a
dict keyed by fibre type, ``None`` for a type the muscle lacks):

======================= ========== =================================================
key                     shape      meaning [unit]
======================= ========== =================================================
``unit_names``          n_m        e.g. ``"m1_S0"``
``unit_types``          n_m        ``"S"``, ``"FR"``, ``"FF"``
``unit_index``          n_m        the units' indices in the trace (0 .. n_mu - 1)
``c0_nominal_gf``       n_m        unit size: nominal C0 [gf]
``n_pulses``            n_m        end-plate pulses in the episode [count]
``n_bursts``            n_m        bursts (onsets) in the episode [count]
``recruited``           n_m        the unit has an onset (in ``threshold_window``)
``threshold_N``         n_m        recruitment threshold [N]; None if never recruited
``threshold_fraction``  n_m        ``threshold_N / f_max_N`` [-]; None if never recruited
``rho``                 scalar     Spearman(size, threshold) [-]; None if undefined
``rho_null_975``        scalar     97.5th percentile of rho's permutation null [-]
``rho_null_method``     scalar     ``"exact"``, ``"monte-carlo"`` or ``"undefined"``
``rho_p``               scalar     one-sided permutation p: P(rho_null >= rho) [-]
``concordance``         scalar     share of different-size pairs recruited smaller-first
``tau_b``               scalar     Kendall tau_b(size, threshold) [-]; None if undefined
``tau_b_null_975``      scalar     97.5th percentile of tau_b's exact permutation null [-]
``recruitment_range``   scalar     last / first recruitment threshold [-]; None if < 2 recruited
``n_pairs``             scalar     pairs counted in ``concordance`` [count]
``pulse_share``         {S,FR,FF}  share of the muscle's pulses [-]
``rate_Hz``             {S,FR,FF}  mean pulse rate per unit over the episode [Hz]
``rate_on_Hz``          {S,FR,FF}  pulse rate while on (pooled over the type) [Hz]
``duty``                {S,FR,FF}  mean share of the episode a unit is on [-]
``switches_per_s``      scalar     on/off switches per unit per second, hold window [1/s]
``switches_per_s_unit`` n_m        the same per unit [1/s]
``substitutions``       scalar     substitutions in the hold window [count]
``substitutions_per_s`` scalar     substitutions per second of hold window [1/s]
``min_c0_ratio``        {S,FR,FF}  lowest C0 / C0_nominal over the episode [-]
``min_c0_ratio_unit``   n_m        the same per unit [-]
``time_below_0p9_s``    {S,FR,FF}  time with C0 / C0_nominal < 0.9, mean per unit [s]
``force_mean_N``        scalar     mean muscle force in the hold window [N]
``force_cv``            scalar     std / mean of muscle force in the hold window [-]
``f_max_N``             scalar     the muscle's maximal force used for fractions [N]
======================= ========== =================================================

``settings``: ``burst_gap_s``, ``gap_steps``, ``substitution_s``,
``substitution_steps``, ``dt_s``, ``n_steps``, ``duration_s``, ``hold_steps``,
``hold_s`` (seconds of hold window), ``threshold_steps``.

Definitions (sources in ``docs/recruitment.md``), with ``dt`` the step and
``g = max(1, ceil(burst_gap_s / dt))`` steps:

- **burst**: a maximal run of a unit's pulses in which consecutive pulses are
  separated by fewer than ``g`` silent steps; its **onset** is its first pulse
  (the episode's first pulse of a unit is an onset). A unit is **on** from the
  first to the last pulse of a burst (inclusive), off otherwise.
- **threshold**: the muscle force at the end of the step before each onset
  (``force[k - 1]``; ``force[0]`` for an onset in step 0, the first recorded
  value), median over the unit's onsets (inside ``threshold_window``). The
  force is the trace's muscle force, passive tension included.
- **rho**: Pearson correlation of the average ranks (ties averaged) of size and
  threshold over the muscle's units; never-recruited units rank above every
  recruited unit, tied among themselves. Undefined (None) with fewer than 2
  units or when sizes or thresholds all tie.
- **rho_null_975**: the smallest q with P(rho_null <= q) >= 0.975, rho_null =
  rho of the muscle's sizes (ties as they are) against a uniformly random
  permutation of distinct threshold ranks; exact over all n! permutations for
  n <= 8, else ``NULL_DRAWS`` Monte Carlo permutations with seed ``NULL_SEED``.
  So a random order exceeds it with probability <= 2.5 %. Cached per mix.
- **concordance**: over pairs of units of different size, 1 if the smaller has
  the lower threshold, 0 if the higher, 0.5 on a tie; a never-recruited unit's
  threshold is +inf; pairs where neither unit is recruited are left out (they
  say nothing about order). None if no pair.
- **tau_b**: Kendall's tau_b of size against threshold (``scipy.stats.kendalltau``,
  ties in both handled by the tau_b denominator), never-recruited units ranked
  above every recruited unit, tied among themselves (as for rho). Undefined
  (None) with fewer than 2 units or when sizes or thresholds all tie.
- **tau_b_null_975**: the smallest q with P(tau_null <= q) >= 0.975, tau_null =
  tau_b of the muscle's sizes (ties as they are) against a uniformly random
  permutation of distinct threshold ranks, from its exact distribution
  (:func:`tau_b_null`: the discordant pairs of a random order are the
  inversions of a random word over the size classes, counted by the
  q-multinomial coefficient), for any pool size.
- **recruitment_range**: the highest threshold over the lowest, over the
  recruited units (Fuglevand, Winter & Patla 1993's range of recruitment
  thresholds); None with fewer than 2 recruited units or a lowest threshold
  <= 0. Near 1: no gradation (every unit comes on at once), whatever the order.
- **rotation** (hold window): a switch is a change of a unit's on state between
  two consecutive steps both in the window; ``switches_per_s`` = switches /
  (n_m * window seconds). A **substitution** is an off switch of one unit with
  an on switch of another unit of the same muscle within
  ``s = round(substitution_s / dt)`` steps (before or after); each off switch
  counts at most once.
- **desensitization**: ``c0[:, u] / c0_nominal[u]``; time below 0.9 = steps
  with a ratio < 0.9 times dt, averaged over the type's units.
- **steadiness**: population std / mean of the muscle force over the hold
  window; None if the mean is 0 or the window is empty.

Per-type pulse share, rate and duty use the whole episode; rotation and
steadiness the hold window; thresholds the ``threshold_window`` (default the
whole episode).

Also here: :func:`size_order_assignment` and :func:`random_assignment`, the
motoneuron-to-unit reassignments of Dideriksen et al.'s (2013) test, and
:func:`unit_sizes` (nominal C0 and maximal forces of a ``PlantParams``).
"""

from __future__ import annotations

import functools
import itertools
import math
from typing import Any, Mapping, Sequence

import numpy as np

from plant.formulas import GF_TO_N

TYPE_NAMES = ("S", "FR", "FF")
#: a C0 ratio below this counts as desensitized in ``time_below_0p9_s``
DESENS_LEVEL = 0.9
#: exact null when n! <= this (8 units)
NULL_EXACT_MAX = 40320
#: Monte Carlo permutations of the null for larger mixes, and their seed
NULL_DRAWS = 20000
NULL_SEED = 20130610
# Kendall tau_b, its exact null and the recruitment range live in order_stats (re-exported)
from neuroevo.metrics.order_stats import (RHO_DECIMALS, kendall_tau_b, quantile_975_weighted,
                                           recruitment_range, tau_b_null)

__all__ = ["recruitment_metrics", "size_order_assignment", "random_assignment",
           "unit_sizes", "rho_null", "spearman_rho", "kendall_tau_b", "tau_b_null",
           "recruitment_range", "TYPE_NAMES", "DESENS_LEVEL"]


# ---------------------------------------------------------------- small helpers

def _json_float(x: float):
    x = float(x)
    return None if math.isnan(x) else x


def _json_list(a: np.ndarray) -> list:
    return [None if v != v else v for v in np.asarray(a, dtype=np.float64).tolist()]


def _window_mask(window: Any, time_s: np.ndarray, dt: float, n: int, name: str) -> np.ndarray:
    """(n,) bool of the steps in ``window``: None (all), an (n,) bool mask, or
    ``(t0_s, t1_s)``: the steps whose middle ``time_s - dt/2`` lies in [t0, t1]."""
    if window is None:
        return np.ones(n, dtype=bool)
    w = np.asarray(window)
    if w.dtype == bool:
        if w.shape != (n,):
            raise ValueError(f"{name}: a mask needs shape ({n},), got {w.shape}")
        return w.copy()
    if w.shape != (2,):
        raise ValueError(f"{name}: expected (t0_s, t1_s) or an ({n},) bool mask, got shape {w.shape}")
    t0, t1 = float(w[0]), float(w[1])
    mid = time_s - 0.5 * dt
    return (mid >= t0) & (mid <= t1)


def _ranks2(x: np.ndarray) -> np.ndarray:
    """Twice the average ranks (1-based) of ``x`` (n,), no NaN: int64 (n,), exact.

    ``scipy.stats.rankdata(x, method="average")`` doubled: average ranks of ties are
    whole or halves, so twice them are integers and the correlation below can sum
    them exactly.  ``scipy.stats`` is imported here, not at the top: the study
    workers' forkserver preload (``study/worker_preload.py``) imports this module
    and must not pay its 0.7 s (``tests/study/test_dask_workers.py``).
    """
    from scipy.stats import rankdata

    return np.rint(2.0 * rankdata(np.asarray(x), method="average")).astype(np.int64)


def _rho_from_ranks2(rx: np.ndarray, ry: np.ndarray) -> float:
    """Pearson correlation of two rank vectors (twice the ranks, ints); NaN if undefined.

    Sums are integers (exact); the same arithmetic as :func:`_null_values`, so
    equal correlations give equal floats."""
    n = rx.shape[0]
    if n < 2:
        return math.nan
    dx = n * rx - rx.sum()
    dy = n * ry - ry.sum()
    sxx = float((dx * dx).sum())
    syy = float((dy * dy).sum())
    if sxx == 0.0 or syy == 0.0:
        return math.nan
    sxy = float((dx * dy).sum())
    return float(np.round(sxy / (np.sqrt(sxx) * np.sqrt(syy)), RHO_DECIMALS))


def spearman_rho(sizes: Sequence[float], thresholds: Sequence[float]) -> float:
    """Spearman rho [-] of ``sizes`` (n,) against ``thresholds`` (n,), ties averaged.

    NaN thresholds (never recruited) rank above every finite one, tied among
    themselves.  Returns NaN (no warning) with n < 2 or all sizes or all
    thresholds tied.

    ``scipy.stats.spearmanr(sizes, thresholds).statistic`` rounded to
    ``RHO_DECIMALS`` (tested against it).  The ranks are scipy's
    (:func:`_ranks2`); the Pearson correlation of the ranks is summed here in
    integers, not by ``spearmanr``, because the permutation null
    (:func:`_null_values`) sums its permuted ranks the same way: a rho and a null
    value of the same correlation are then the same float, where ``spearmanr``'s
    float sums could differ from the null's in the last bit and move rho across
    the null's quantile."""
    s = np.asarray(sizes, dtype=np.float64)
    t = np.asarray(thresholds, dtype=np.float64)
    if s.shape != t.shape or s.ndim != 1:
        raise ValueError(f"spearman_rho: sizes {s.shape} and thresholds {t.shape} must be equal (n,)")
    if s.size < 2:
        return math.nan
    t = np.where(np.isnan(t), np.inf, t)
    return _rho_from_ranks2(_ranks2(s), _ranks2(t))


@functools.lru_cache(maxsize=64)
def _null_values(size_ranks2: tuple[int, ...]) -> tuple[np.ndarray, str]:
    """Sorted null rho values for a mix given as sorted twice-ranks of sizes."""
    x = np.asarray(size_ranks2, dtype=np.int64)
    n = x.size
    if n < 2 or np.all(x == x[0]):
        return np.empty(0), "undefined"
    if math.factorial(n) <= NULL_EXACT_MAX:
        perms = np.array(list(itertools.permutations(range(n))), dtype=np.int64)
        method = "exact"
    else:
        rng = np.random.default_rng(NULL_SEED)
        perms = rng.permuted(np.tile(np.arange(n, dtype=np.int64), (NULL_DRAWS, 1)), axis=1)
        method = "monte-carlo"
    ry = 2 * (perms + 1)
    dx = n * x - x.sum()
    dy = n * ry - ry.sum(axis=1, keepdims=True)
    sxx = float((dx * dx).sum())
    syy = (dy * dy).sum(axis=1).astype(np.float64)
    sxy = (dy @ dx).astype(np.float64)
    vals = np.sort(np.round(sxy / (np.sqrt(sxx) * np.sqrt(syy)), RHO_DECIMALS))
    vals.setflags(write=False)
    return vals, method


def rho_null(sizes: Sequence[float]) -> tuple[np.ndarray, str]:
    """rho's permutation null for a unit mix: ``(values, method)``.

    values: sorted (N,) rho of ``sizes`` against every permutation of distinct
    threshold ranks (``method == "exact"``, N = n!) or ``NULL_DRAWS`` seeded
    random ones (``"monte-carlo"``); empty with ``"undefined"`` when rho is
    undefined for the mix.  Cached per mix; the array is read-only."""
    s = np.asarray(sizes, dtype=np.float64)
    if s.size < 2:
        return np.empty(0), "undefined"
    return _null_values(tuple(sorted(_ranks2(s).tolist())))


def _quantile_975(vals: np.ndarray) -> float:
    """Smallest q with share(vals <= q) >= 0.975 (vals sorted)."""
    if vals.size == 0:
        return math.nan
    k = math.ceil(0.975 * vals.size - 1e-9) - 1
    return float(vals[max(k, 0)])


def _concordance(sizes: np.ndarray, thr: np.ndarray) -> tuple[float, int]:
    """(share, pairs): pairs of different size, smaller-first 1, tie 0.5, reversed 0;
    thr NaN = never recruited (+inf); pairs of two never-recruited units left out."""
    n = sizes.size
    if n < 2:
        return math.nan, 0
    never = np.isnan(thr)
    t = np.where(never, np.inf, thr)
    iu, ju = np.triu_indices(n, 1)
    keep = (sizes[iu] != sizes[ju]) & ~(never[iu] & never[ju])
    iu, ju = iu[keep], ju[keep]
    if iu.size == 0:
        return math.nan, 0
    small = np.where(sizes[iu] < sizes[ju], iu, ju)
    large = np.where(sizes[iu] < sizes[ju], ju, iu)
    ts, tl = t[small], t[large]
    score = np.where(ts < tl, 1.0, np.where(ts == tl, 0.5, 0.0))
    return float(score.mean()), int(iu.size)


def _bursts(col: np.ndarray, gap: int) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) step indices of the bursts of one unit's pulse column."""
    idx = np.flatnonzero(col)
    if idx.size == 0:
        return idx, idx
    brk = np.flatnonzero(np.diff(idx) - 1 >= gap)
    starts = np.concatenate((idx[:1], idx[brk + 1]))
    ends = np.concatenate((idx[brk], idx[-1:]))
    return starts, ends


def _count_in(sorted_k: np.ndarray, k: np.ndarray, half: int) -> np.ndarray:
    """For each k, how many of sorted_k lie in [k - half, k + half]."""
    return (np.searchsorted(sorted_k, k + half, side="right")
            - np.searchsorted(sorted_k, k - half, side="left"))


# ---------------------------------------------------------------- public API

def unit_sizes(params: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(c0_nominal, f_max_N)`` of a ``plant.params.PlantParams``.

    c0_nominal: (n_mu,) nominal C0 per unit [gf] (``params.mu_c0_gf``, seed (24b)).
    f_max_N: (2,) each muscle's maximal force [N]: force_multiplier * sum of
    its units' nominal C0 * 9.807e-3 N/gf (seed (30), (41) at full tension,
    passive tension excluded)."""

    c0 = np.array(params.mu_c0_gf, dtype=np.float64)
    f_max = np.array(params.max_force_gf, dtype=np.float64) * params.force_multiplier * GF_TO_N
    return c0, f_max


def recruitment_metrics(trace: Mapping[str, Any], *, c0_nominal: Sequence[float],
                        f_max_N: float | Sequence[float], burst_gap_s: float = 0.05,
                        hold_window: Any = None, threshold_window: Any = None,
                        substitution_s: float = 0.05) -> dict:
    """Recruitment metrics of one normalised episode trace, per muscle (module docstring).

    trace: the dict of ``episode_trace`` (n steps, n_mu units).
    c0_nominal: (n_mu,) nominal C0 per unit [gf], > 0 (unit size; ``unit_sizes``).
    f_max_N: the muscles' maximal force [N], scalar or (2,), > 0.
    burst_gap_s: silence [s] that separates bursts (> 0); rounded up to whole
        steps (0.05 s = 5 steps at 10 ms: firing slower than ~17 Hz counts as
        separate bursts).
    hold_window: steps of the hold for rotation and steadiness: None (whole
        episode), ``(t0_s, t1_s)`` (steps whose middle lies in [t0, t1]), or an
        (n,) bool mask.
    threshold_window: the same form; onsets outside it are not used for
        thresholds (e.g. the rising half of a ramp). None: whole episode.
    substitution_s: how close [s] an on switch must be to an off switch of
        another unit to count as a substitution (rounded to whole steps).

    Returns a JSON-ready dict ``{"muscle1", "muscle2", "settings"}``; never
    raises or warns on degenerate data (undefined figures are None).  Raises
    ValueError on inconsistent shapes or non-positive sizes/forces/gap."""
    dt = float(trace["dt_s"])
    force = np.asarray(trace["force"], dtype=np.float64)
    c0 = np.asarray(trace["c0"], dtype=np.float64)
    pulses = np.asarray(trace["pulses"]) > 0
    n, n_mu = pulses.shape
    time_s = np.asarray(trace.get("time_s", np.arange(1, n + 1) * dt), dtype=np.float64)
    muscle = np.asarray(trace["unit_muscle"], dtype=np.int64)
    types = list(trace["unit_types"])
    names = list(trace.get("unit_names") or [f"u{i}" for i in range(n_mu)])
    c0n = np.asarray(c0_nominal, dtype=np.float64)
    fmax = np.broadcast_to(np.asarray(f_max_N, dtype=np.float64), (2,))
    if not (dt > 0):
        raise ValueError(f"recruitment_metrics: dt_s must be > 0, got {dt}")
    if force.shape != (n, 2) or c0.shape != (n, n_mu) or time_s.shape != (n,):
        raise ValueError(f"recruitment_metrics: force {force.shape}, c0 {c0.shape}, time_s "
                         f"{time_s.shape} do not fit pulses {pulses.shape}")
    if c0n.shape != (n_mu,) or muscle.shape != (n_mu,) or len(types) != n_mu or len(names) != n_mu:
        raise ValueError(f"recruitment_metrics: c0_nominal {c0n.shape}, unit_muscle {muscle.shape}, "
                         f"{len(types)} unit_types, {len(names)} unit_names for {n_mu} units")
    if not np.all(c0n > 0) or not np.all(fmax > 0):
        raise ValueError("recruitment_metrics: c0_nominal and f_max_N must be > 0")
    if not (burst_gap_s > 0) or not (substitution_s >= 0):
        raise ValueError(f"recruitment_metrics: burst_gap_s must be > 0 and substitution_s >= 0, "
                         f"got {burst_gap_s}, {substitution_s}")
    gap = max(1, math.ceil(burst_gap_s / dt - 1e-9))
    sub = int(round(substitution_s / dt))
    hold = _window_mask(hold_window, time_s, dt, n, "hold_window")
    thr_mask = _window_mask(threshold_window, time_s, dt, n, "threshold_window")
    n_hold = int(hold.sum())
    hold_s = n_hold * dt
    duration_s = n * dt

    # per unit: bursts, on state, thresholds
    delta = np.zeros((n + 1, n_mu), dtype=np.int64)
    n_bursts = np.zeros(n_mu, dtype=np.int64)
    threshold = np.full(n_mu, np.nan)
    for u in range(n_mu):
        starts, ends = _bursts(pulses[:, u], gap)
        n_bursts[u] = starts.size
        delta[starts, u] += 1
        delta[ends + 1, u] -= 1
        on_k = starts[thr_mask[starts]]
        if on_k.size:
            f = force[np.maximum(on_k - 1, 0), muscle[u] - 1]
            threshold[u] = float(np.median(f))
    on = np.cumsum(delta[:n], axis=0) > 0                       # (n, n_mu)
    n_pulses = pulses.sum(axis=0)
    on_steps = on.sum(axis=0)
    d = np.diff(on.astype(np.int8), axis=0)                     # (n-1, n_mu), step k = row + 1
    pair = (hold[1:] & hold[:-1])[:, None]
    sw_on = (d == 1) & pair
    sw_off = (d == -1) & pair
    switches = sw_on.sum(axis=0) + sw_off.sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = c0 / c0n                                        # (n, n_mu)
    below_s = (ratio < DESENS_LEVEL).sum(axis=0) * dt
    min_ratio = ratio.min(axis=0) if n else np.full(n_mu, np.nan)

    out: dict[str, Any] = {}
    for m in (1, 2):
        idx = np.flatnonzero(muscle == m)
        sizes = c0n[idx]
        thr = threshold[idx]
        r = spearman_rho(sizes, thr) if idx.size >= 2 else math.nan
        vals, method = rho_null(sizes)
        q975 = _quantile_975(vals)
        p = (math.nan if math.isnan(r) or vals.size == 0
             else float(vals.size - np.searchsorted(vals, r, side="left")) / vals.size)
        conc, n_pairs = _concordance(sizes, thr)
        tau = kendall_tau_b(sizes, thr) if idx.size >= 2 else math.nan
        tau_q975 = quantile_975_weighted(*tau_b_null(sizes))
        # rotation
        with np.errstate(divide="ignore", invalid="ignore"):
            sw_unit = switches[idx] / hold_s if hold_s > 0 else np.full(idx.size, np.nan)
            sw_mean = (float(switches[idx].sum()) / (idx.size * hold_s)
                       if hold_s > 0 and idx.size else math.nan)
        off_k, off_u = np.nonzero(sw_off[:, idx])
        on_k, on_u = np.nonzero(sw_on[:, idx])
        n_sub = 0
        if off_k.size and on_k.size:
            order = np.argsort(on_k, kind="stable")
            all_on = on_k[order]
            others = _count_in(all_on, off_k, sub)
            for j in range(idx.size):
                mine = np.sort(on_k[on_u == j])
                sel = off_u == j
                if mine.size and sel.any():
                    others[sel] -= _count_in(mine, off_k[sel], sub)
            n_sub = int((others > 0).sum())
        # steadiness
        fh = force[hold, m - 1]
        f_mean = float(fh.mean()) if fh.size else math.nan
        cv = (float(fh.std()) / f_mean) if fh.size and f_mean != 0.0 else math.nan
        # per type
        mtypes = [types[i] for i in idx]
        tot = int(n_pulses[idx].sum())
        per: dict[str, dict] = {k: {} for k in ("pulse_share", "rate_Hz", "rate_on_Hz", "duty",
                                                "min_c0_ratio", "time_below_0p9_s")}
        for t in TYPE_NAMES:
            sel = idx[[tt == t for tt in mtypes]] if idx.size else idx
            if sel.size == 0:
                for k in per:
                    per[k][t] = None
                continue
            np_t = int(n_pulses[sel].sum())
            on_t = int(on_steps[sel].sum())
            per["pulse_share"][t] = np_t / tot if tot else None
            per["rate_Hz"][t] = np_t / (sel.size * duration_s) if n else None
            per["rate_on_Hz"][t] = np_t / (on_t * dt) if on_t else None
            per["duty"][t] = on_t / (sel.size * n) if n else None
            per["min_c0_ratio"][t] = _json_float(min_ratio[sel].min()) if n else None
            per["time_below_0p9_s"][t] = float(below_s[sel].mean())
        recruited = ~np.isnan(thr)
        out[f"muscle{m}"] = {
            "unit_names": [names[i] for i in idx],
            "unit_types": mtypes,
            "unit_index": idx.tolist(),
            "c0_nominal_gf": sizes.tolist(),
            "n_pulses": n_pulses[idx].astype(int).tolist(),
            "n_bursts": n_bursts[idx].astype(int).tolist(),
            "recruited": recruited.tolist(),
            "threshold_N": _json_list(thr),
            "threshold_fraction": _json_list(thr / fmax[m - 1]),
            "rho": _json_float(r),
            "rho_null_975": _json_float(q975),
            "rho_null_method": method,
            "rho_p": _json_float(p),
            "concordance": _json_float(conc),
            "n_pairs": n_pairs,
            "tau_b": _json_float(tau),
            "tau_b_null_975": _json_float(tau_q975),
            "recruitment_range": _json_float(recruitment_range(thr)),
            **{k: per[k] for k in ("pulse_share", "rate_Hz", "rate_on_Hz", "duty")},
            "switches_per_s": _json_float(sw_mean),
            "switches_per_s_unit": _json_list(sw_unit),
            "substitutions": n_sub,
            "substitutions_per_s": _json_float(n_sub / hold_s) if hold_s > 0 else None,
            "min_c0_ratio": per["min_c0_ratio"],
            "min_c0_ratio_unit": _json_list(min_ratio[idx]),
            "time_below_0p9_s": per["time_below_0p9_s"],
            "force_mean_N": _json_float(f_mean),
            "force_cv": _json_float(cv),
            "f_max_N": float(fmax[m - 1]),
        }
    out["settings"] = {
        "burst_gap_s": float(burst_gap_s), "gap_steps": gap,
        "substitution_s": float(substitution_s), "substitution_steps": sub,
        "dt_s": dt, "n_steps": int(n), "duration_s": duration_s,
        "hold_steps": n_hold, "hold_s": hold_s, "threshold_steps": int(thr_mask.sum()),
    }
    return out


def _unit_thresholds(thresholds: Any, n_mu: int) -> np.ndarray:
    if isinstance(thresholds, Mapping):
        thr = np.full(n_mu, np.nan)
        for m in (1, 2):
            mm = thresholds.get(f"muscle{m}")
            if mm:
                thr[np.asarray(mm["unit_index"], dtype=np.int64)] = [
                    np.nan if v is None else v for v in mm["threshold_N"]]
        return thr
    thr = np.array([np.nan if v is None else v for v in np.asarray(thresholds, dtype=object).ravel()],
                   dtype=np.float64)
    if thr.shape != (n_mu,):
        raise ValueError(f"size_order_assignment: {thr.size} thresholds for {n_mu} units")
    return thr


def size_order_assignment(thresholds: Any, c0_nominal: Sequence[float],
                          unit_muscle: Sequence[int]) -> np.ndarray:
    """The size-order reassignment of Dideriksen et al. (2013): (n_mu,) int64 ``assign``.

    thresholds: (n_mu,) recruitment threshold of the motoneuron now driving
        each unit [any unit; NaN/None = never recruited], or the dict of
        :func:`recruitment_metrics` (its per-muscle ``threshold_N`` by ``unit_index``).
    c0_nominal: (n_mu,) unit sizes [gf]; unit_muscle: (n_mu,) muscle of each unit.

    Within each muscle the motoneurons, sorted by their own threshold (never
    recruited last, ties by index), are matched to the units sorted by size
    (ties by index): the motoneuron now driving unit ``i`` is to drive unit
    ``assign[i]``.  For per-motoneuron parameter rows ``old`` (row i drives
    unit i) the reassigned rows are ``new[assign] = old``, i.e.
    ``new = old[np.argsort(assign)]``.  A size-ordered controller gets the
    identity (up to swaps among equal-size units)."""
    c0 = np.asarray(c0_nominal, dtype=np.float64)
    mus = np.asarray(unit_muscle, dtype=np.int64)
    n_mu = c0.size
    if mus.shape != (n_mu,):
        raise ValueError(f"size_order_assignment: unit_muscle {mus.shape} for {n_mu} units")
    thr = _unit_thresholds(thresholds, n_mu)
    key = np.where(np.isnan(thr), np.inf, thr)
    assign = np.arange(n_mu, dtype=np.int64)
    for m in np.unique(mus):
        idx = np.flatnonzero(mus == m)
        mn_order = idx[np.lexsort((idx, key[idx]))]
        unit_order = idx[np.lexsort((idx, c0[idx]))]
        assign[mn_order] = unit_order
    return assign


def random_assignment(unit_muscle: Sequence[int], rng: np.random.Generator) -> np.ndarray:
    """A uniformly random motoneuron-to-unit reassignment within each muscle,
    (n_mu,) int64, same convention as :func:`size_order_assignment`."""
    mus = np.asarray(unit_muscle, dtype=np.int64)
    assign = np.arange(mus.size, dtype=np.int64)
    for m in np.unique(mus):
        idx = np.flatnonzero(mus == m)
        assign[idx] = rng.permutation(idx)
    return assign
