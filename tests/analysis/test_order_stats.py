"""Order statistics of issue 20 section 6: Kendall tau_b with ties, its exact null, and
the recruitment range.  Expected values are hand computed (in the comments), or
``scipy.stats.kendalltau`` enumerated over every permutation (an independent reference
for the null), never taken from ``neuroevo.metrics.recruitment`` itself."""
from __future__ import annotations

import itertools
import math
from collections import Counter

import numpy as np
import pytest
from scipy import stats

from neuroevo.metrics.recruitment import (kendall_tau_b, recruitment_metrics, recruitment_range,
                                           tau_b_null)

DT = 0.01
MIX = ["S"] * 5 + ["FR"] * 2 + ["FF"]
SIZE = {"S": 0.77, "FR": 3.06, "FF": 6.11}          # nominal C0 [gf], like the plant's
C0_NOM = np.array([SIZE[t] for t in MIX * 2])


def ramp_trace(onsets):
    """Both muscles' units fire every step from their onset step on; muscle 1's force
    is 0.1 k N at step k (a normalised-trace dict with the keys the metrics read)."""
    n = 120
    p = np.zeros((n, 16), np.uint8)
    for u, k in enumerate(list(onsets) * 2):
        p[k:, u] = 1
    k = np.arange(n)
    return {"dt_s": DT, "time_s": np.arange(1, n + 1) * DT,
            "force": np.stack([0.1 * k, 0.2 * k], axis=1), "c0": np.tile(C0_NOM, (n, 1)),
            "pulses": p, "unit_types": MIX * 2, "unit_muscle": np.array([1] * 8 + [2] * 8),
            "unit_names": [f"u{i}" for i in range(16)]}


def metrics(trace):
    return recruitment_metrics(trace, c0_nominal=C0_NOM, f_max_N=6.3)

pytestmark = pytest.mark.filterwarnings("error")


# ------------------------------------------------------------------ tau_b, worked examples

def test_tau_b_ties_in_both():
    # sizes 1 1 2 3, thresholds 1 2 2 3; pairs: (0,1) size tie; (0,2) C; (0,3) C;
    # (1,2) threshold tie; (1,3) C; (2,3) C -> C = 4, D = 0; n0 = 6, one tie in each:
    # tau_b = 4 / sqrt((6 - 1) (6 - 1)) = 0.8
    assert kendall_tau_b([1, 1, 2, 3], [1, 2, 2, 3]) == pytest.approx(0.8, abs=1e-12)


def test_tau_b_seed_like_mix():
    # sizes 1 1 1 2 2 3 (classes of 3, 2, 1): 11 pairs of different size, n0 = 15.
    # thresholds 3 1 2 5 4 6: every different-size pair smaller-first: C = 11, D = 0,
    # tau_b = 11 / sqrt(11 * 15) = sqrt(11 / 15)
    assert kendall_tau_b([1, 1, 1, 2, 2, 3], [3, 1, 2, 5, 4, 6]) == pytest.approx(
        math.sqrt(11 / 15), abs=1e-12)
    # thresholds 1 2 6 3 4 5: class 1 {1,2,6} vs class 2 {3,4}: C 4, D 2; vs class 3 {5}:
    # C 2, D 1; class 2 vs 3: C 2 -> C = 8, D = 3: tau_b = 5 / sqrt(165)
    assert kendall_tau_b([1, 1, 1, 2, 2, 3], [1, 2, 6, 3, 4, 5]) == pytest.approx(
        5 / math.sqrt(165), abs=1e-12)
    # reversed: tau_b = -sqrt(11 / 15)
    assert kendall_tau_b([1, 1, 1, 2, 2, 3], [6, 5, 4, 2, 3, 1]) == pytest.approx(
        -math.sqrt(11 / 15), abs=1e-12)


def test_never_recruited_rank_above_and_tie():
    # thresholds 1, never, never -> 1, inf, inf: (0,1) C, (0,2) C, (1,2) threshold tie;
    # n0 = 3, n2 = 1: tau_b = 2 / sqrt(3 * 2)
    assert kendall_tau_b([1, 2, 3], [1.0, np.nan, np.nan]) == pytest.approx(2 / math.sqrt(6),
                                                                              abs=1e-12)


def test_tau_b_undefined():
    assert math.isnan(kendall_tau_b([1, 1, 1], [1, 2, 3]))          # sizes all tie
    assert math.isnan(kendall_tau_b([1, 2, 3], [2, 2, 2]))          # thresholds all tie
    assert math.isnan(kendall_tau_b([1], [1]))


# ------------------------------------------------------------------ the exact null

def test_null_of_a_three_unit_mix_by_hand():
    # sizes 1 1 2: random orders of 3 ranks give the class words aab, aba, baa (1/3 each),
    # D = 0, 1, 2; P = 2 pairs of different size, n0 = 3: tau = (2 - 2D) / sqrt(6)
    v, p = tau_b_null([1, 1, 2])
    got = Counter()
    for a, b in zip(v, p):
        got[round(float(a), 12)] += b
    want = {round(2 / math.sqrt(6), 12): 1 / 3, 0.0: 1 / 3, round(-2 / math.sqrt(6), 12): 1 / 3}
    assert set(k for k, q in got.items() if q > 0) == set(want)
    for k, q in want.items():
        assert got[k] == pytest.approx(q, abs=1e-15)


@pytest.mark.parametrize("sizes, q975", [
    # distinct sizes, n = 4: D is Mahonian 1 3 5 6 5 3 1 (/24); P(D >= 1) = 23/24 < 0.975,
    # so the 97.5 % point is tau at D = 0: 1
    ([1, 2, 3, 4], 1.0),
    # n = 5: Mahonian 1 4 9 15 20 22 20 15 9 4 1 (/120): P(D >= 1) = 119/120 >= 0.975 and
    # P(D >= 2) = 115/120 < 0.975: the point is tau at D = 1 = 1 - 2/10
    ([1, 2, 3, 4, 5], 0.8),
])
def test_null_975_by_hand(sizes, q975):
    v, p = tau_b_null(sizes)
    k = int(np.searchsorted(np.cumsum(p), 0.975 - 1e-12))
    assert float(v[k]) == pytest.approx(q975, abs=1e-12)


@pytest.mark.parametrize("sizes", [[1, 1, 2, 2, 3], [1, 1, 1, 2, 2, 3], [1, 2, 3, 4, 5, 6]])
def test_null_equals_scipy_over_every_permutation(sizes):
    """The q-multinomial distribution against scipy's tau_b of all n! orders."""
    ref = Counter(round(stats.kendalltau(sizes, perm).statistic, 12)
                  for perm in itertools.permutations(range(len(sizes))))
    n = sum(ref.values())
    v, p = tau_b_null(sizes)
    got = Counter()
    for a, b in zip(v, p):
        got[round(float(a), 12)] += b
    assert {k for k, q in got.items() if q > 0} == set(ref)
    for k, c in ref.items():
        assert got[k] == pytest.approx(c / n, abs=1e-12)


def test_null_of_the_seed_mix_and_a_large_pool():
    # the seed pool's 5 S, 2 FR, 1 FF: 17 pairs of different size, n0 = 28
    v, p = tau_b_null(C0_NOM[:8])
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    assert v.max() == pytest.approx(17 / math.sqrt(17 * 28), abs=1e-12)
    v, p = tau_b_null(np.arange(120.0))                  # a graded pool: exact too
    assert p.sum() == pytest.approx(1.0, abs=1e-9) and v.size == 120 * 119 // 2 + 1
    # symmetric about 0, and the 97.5 % point near the normal approximation's
    # 1.96 sqrt(2 (2n + 5) / (9 n (n - 1)))
    k = int(np.searchsorted(np.cumsum(p), 0.975 - 1e-12))
    approx = 1.96 * math.sqrt(2 * (2 * 120 + 5) / (9 * 120 * 119))
    assert float(v[k]) == pytest.approx(approx, rel=0.03)


# ------------------------------------------------------------------ the range

def test_recruitment_range():
    assert recruitment_range([2.0, np.nan, 0.5, 1.0]) == 4.0       # 2.0 / 0.5
    assert math.isnan(recruitment_range([1.0, np.nan]))            # one recruited
    assert math.isnan(recruitment_range([0.0, 1.0]))               # first threshold 0


def test_in_recruitment_metrics():
    # units on at steps 10..45 by 5: thresholds 0.9, 1.4, ..., 4.4 N (force 0.1 k N);
    # sizes 5 S, 2 FR, 1 FF in that order -> the seed-like tau_b with distinct thresholds:
    # C = 17, D = 0: tau_b = 17 / sqrt(17 * 28); range 4.4 / 0.9
    m = metrics(ramp_trace([10, 15, 20, 25, 30, 35, 40, 45]))
    mm = m["muscle1"]
    assert mm["tau_b"] == pytest.approx(17 / math.sqrt(17 * 28), abs=1e-12)
    assert mm["recruitment_range"] == pytest.approx(4.4 / 0.9, rel=1e-12)
    assert -1.0 < mm["tau_b_null_975"] < mm["tau_b"]
    # everything on at once: no gradation (range 1) and tau_b undefined (thresholds tie)
    m = metrics(ramp_trace([20] * 8))
    assert m["muscle1"]["recruitment_range"] == 1.0 and m["muscle1"]["tau_b"] is None
