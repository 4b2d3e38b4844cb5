"""Recruitment metrics on hand-made pulse trains with known answers.

Expected values come from hand computation (in the comments), from
``scipy.stats`` on the same data, or from a published table, never from
``neuroevo.metrics.recruitment`` itself.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy import stats

from neuroevo.metrics.recruitment import (
    random_assignment, recruitment_metrics, rho_null, size_order_assignment, unit_sizes,
)

pytestmark = pytest.mark.filterwarnings("error")  # every metric is warning-free

DT = 0.01
MIX = ["S"] * 5 + ["FR"] * 2 + ["FF"]
SIZE = {"S": 0.77, "FR": 3.06, "FF": 6.11}          # nominal C0 [gf], like the plant's
F_MAX = 6.3                                          # [N]
C0_NOM = np.array([SIZE[t] for t in MIX * 2])


def make_trace(pulses, force=None, c0=None, dt=DT, types=None, muscle=None):
    """A normalised-trace dict (only the keys the metrics read)."""
    pulses = np.asarray(pulses, dtype=np.uint8)
    n, n_mu = pulses.shape
    types = list(types) if types is not None else (MIX * 2)[:n_mu]
    muscle = np.asarray(muscle) if muscle is not None else np.array(([1] * 8 + [2] * 8)[:n_mu])
    if force is None:
        force = np.zeros((n, 2))
    if c0 is None:
        c0 = np.tile(np.array([SIZE[t] for t in types]), (n, 1))
    return {"dt_s": dt, "time_s": np.arange(1, n + 1) * dt, "force": np.asarray(force, float),
            "c0": np.asarray(c0, float), "pulses": pulses, "unit_types": types,
            "unit_muscle": muscle, "unit_names": [f"u{i}" for i in range(n_mu)]}


def ramp_trace(onsets1, onsets2=None, n=120):
    """Units fire every step from their onset step on (None: never); force[k] = 0.1 k N
    in muscle 1 and 0.2 k N in muscle 2."""
    onsets2 = onsets1 if onsets2 is None else onsets2
    p = np.zeros((n, 16), np.uint8)
    for u, k in enumerate(list(onsets1) + list(onsets2)):
        if k is not None:
            p[k:, u] = 1
    k = np.arange(n)
    return make_trace(p, force=np.stack([0.1 * k, 0.2 * k], axis=1))


def metrics(trace, **kw):
    c0n = kw.pop("c0_nominal", None)
    if c0n is None:
        c0n = np.array([SIZE[t] for t in trace["unit_types"]])
    return recruitment_metrics(trace, c0_nominal=c0n, f_max_N=kw.pop("f_max_N", F_MAX), **kw)


# ------------------------------------------------------------------ order: rho, concordance

def test_size_ordered_ramp_tied_within_type_gives_rho_1_and_concordance_1():
    m = metrics(ramp_trace([10] * 5 + [30] * 2 + [50]))
    for key in ("muscle1", "muscle2"):
        assert m[key]["rho"] == pytest.approx(1.0, abs=1e-12)
        assert m[key]["concordance"] == 1.0
        assert m[key]["n_pairs"] == 17   # 5*2 + 5*1 + 2*1 pairs of different size
    # threshold = force at the end of the step before onset: muscle 1 force[9] = 0.9 N ...
    assert m["muscle1"]["threshold_N"] == pytest.approx([0.9] * 5 + [2.9] * 2 + [4.9])
    assert m["muscle2"]["threshold_N"] == pytest.approx([1.8] * 5 + [5.8] * 2 + [9.8])
    assert m["muscle1"]["threshold_fraction"] == pytest.approx(
        [0.9 / F_MAX] * 5 + [2.9 / F_MAX] * 2 + [4.9 / F_MAX])
    assert m["muscle1"]["recruited"] == [True] * 8


def test_size_ordered_distinct_thresholds_give_rho_sqrt_075():
    # by hand: size ranks S 3 (x5), FR 6.5 (x2), FF 8; threshold ranks 1..8; deviations
    # from 4.5: x = -1.5 x5, 2, 2, 3.5; y = -3.5 .. 3.5. Sxy = 11.25 + 8 + 12.25 = 31.5,
    # Sxx = 31.5, Syy = 42 -> rho = 31.5 / sqrt(31.5 * 42) = sqrt(0.75) = 0.8660.
    m = metrics(ramp_trace([10, 15, 20, 25, 30, 35, 40, 45]))
    assert m["muscle1"]["rho"] == pytest.approx(math.sqrt(0.75), abs=1e-12)
    assert m["muscle1"]["concordance"] == 1.0
    sizes = C0_NOM[:8]
    ref = stats.spearmanr(sizes, m["muscle1"]["threshold_N"]).statistic
    assert m["muscle1"]["rho"] == pytest.approx(ref, abs=1e-12)


def test_reversed_order_gives_minus_1_and_0():
    m = metrics(ramp_trace([50] * 5 + [30] * 2 + [10]))
    assert m["muscle1"]["rho"] == pytest.approx(-1.0, abs=1e-12)
    assert m["muscle1"]["concordance"] == 0.0
    m = metrics(ramp_trace([45, 40, 35, 30, 25, 20, 15, 10]))
    assert m["muscle1"]["rho"] == pytest.approx(-math.sqrt(0.75), abs=1e-12)
    assert m["muscle1"]["concordance"] == 0.0


def test_tied_thresholds_across_sizes_count_half_in_concordance():
    # S0..S4 at 10, FR at 10 too, FF at 30: S-FR pairs tie (10 pairs x 0.5), the 7 pairs
    # with FF are smaller-first: (5 + 7) / 17
    m = metrics(ramp_trace([10] * 7 + [30]))
    assert m["muscle1"]["concordance"] == pytest.approx(12 / 17)


def test_never_recruited_rank_above_every_recruited_unit():
    # S3, S4 and FF never fire: their thresholds tie above everything; compare with
    # scipy's Spearman on thresholds where "never" is a number above all.
    on = [10, 15, 20, None, None, 30, 35, None]
    m = metrics(ramp_trace(on))["muscle1"]
    assert m["recruited"] == [True, True, True, False, False, True, True, False]
    assert m["threshold_N"][3] is None and m["threshold_N"][7] is None
    assert m["threshold_fraction"][4] is None
    big = [0.1 * (k - 1) if k is not None else 1e9 for k in on]
    ref = stats.spearmanr(C0_NOM[:8], big).statistic
    assert m["rho"] == pytest.approx(ref, abs=1e-12)
    # concordance: pairs of different size, both-never pairs (S3-FF, S4-FF) left out.
    # S0..S2 vs FR (6 pairs): smaller first, 1; S0..S2 vs FF (3): 1; S3, S4 vs FR (4): the
    # FR fired, the S did not: 0; FR vs FF (2): 1 -> (6 + 3 + 2) / 15
    assert m["n_pairs"] == 15
    assert m["concordance"] == pytest.approx(11 / 15)


def test_recruiting_only_the_small_units_is_fully_concordant():
    m = metrics(ramp_trace([10, 12, 14, 16, 18, None, None, None]))["muscle1"]
    assert m["concordance"] == 1.0
    assert m["n_pairs"] == 15     # the two FR-FF pairs (both silent) are left out


def test_undefined_cases_give_none_never_an_exception():
    # every unit starts together: thresholds all tie -> rho undefined
    m = metrics(ramp_trace([10] * 8))
    assert m["muscle1"]["rho"] is None and m["muscle1"]["rho_p"] is None
    assert m["muscle1"]["concordance"] == 0.5
    # nothing fires: all never recruited (tied), no informative pair, no pulses
    m = metrics(make_trace(np.zeros((50, 16))))
    mm = m["muscle1"]
    assert mm["rho"] is None and mm["concordance"] is None and mm["n_pairs"] == 0
    assert mm["pulse_share"] == {"S": None, "FR": None, "FF": None}
    assert mm["rate_Hz"] == {"S": 0.0, "FR": 0.0, "FF": 0.0}
    assert mm["rate_on_Hz"]["S"] is None
    assert mm["force_cv"] is None   # force 0: mean 0
    assert mm["recruited"] == [False] * 8
    # no size variation: a muscle of S units only -> rho, its null and concordance undefined
    tr = make_trace(np.eye(8, dtype=np.uint8).repeat(5, axis=0), types=["S"] * 8,
                    muscle=[1] * 8)
    mm = metrics(tr)["muscle1"]
    assert mm["rho"] is None and mm["rho_null_975"] is None and mm["concordance"] is None
    assert mm["rho_null_method"] == "undefined"
    assert mm["pulse_share"]["FR"] is None and mm["pulse_share"]["S"] == 1.0
    # an empty muscle 2 (every unit in muscle 1), and a one-unit muscle
    m2 = metrics(tr)["muscle2"]
    assert m2["rho"] is None and m2["unit_names"] == [] and m2["switches_per_s"] is None
    tr1 = make_trace(np.ones((20, 2)), types=["S", "FF"], muscle=[1, 2])
    m = metrics(tr1)
    assert m["muscle1"]["rho"] is None and m["muscle1"]["concordance"] is None
    # a one-step and an empty episode
    for n in (1, 0):
        m = metrics(make_trace(np.ones((n, 16))))
        json.dumps(m, allow_nan=False)
    # everything is strict JSON
    json.dumps(metrics(ramp_trace([10] * 8)), allow_nan=False)


# ------------------------------------------------------------------ the permutation null

def _independent_null(sizes):
    """rho of sizes against every permutation, by scipy's ranks and a plain Pearson."""
    x = stats.rankdata(sizes)
    x = x - x.mean()
    y = np.array(list(itertools.permutations(range(1, len(sizes) + 1))), float)
    y = y - y.mean(axis=1, keepdims=True)
    return (y @ x) / np.sqrt((x * x).sum() * (y * y).sum(axis=1))


def test_rho_null_975_of_the_5_2_1_mix_is_exact():
    ref = _independent_null(C0_NOM[:8])
    q_ref = np.quantile(ref, 0.975, method="inverted_cdf")
    m = metrics(ramp_trace([10] * 8))["muscle1"]
    assert m["rho_null_method"] == "exact"
    assert m["rho_null_975"] == pytest.approx(q_ref, abs=1e-9)
    # its meaning: a random order exceeds it at most 2.5 % of the time, reaches it >= 2.5 %
    q = m["rho_null_975"]
    assert (ref > q + 1e-9).mean() <= 0.025 < (ref > q - 1e-9).mean()
    vals, method = rho_null(C0_NOM[:8])
    assert method == "exact" and vals.size == 40320


@pytest.mark.parametrize("sizes, q", [
    # 2 units: rho is -1 or 1, each with probability 1/2 -> q = 1
    ([1.0, 2.0], 1.0),
    # sizes 1, 1, 2 (ranks 1.5, 1.5, 3): rho = sqrt(3)/2 when the big unit ranks 3rd,
    # 0 when 2nd, -sqrt(3)/2 when 1st, 2/6 each -> P(rho <= 0) = 4/6 < 0.975 -> q = sqrt(3)/2
    ([1.0, 1.0, 2.0], math.sqrt(0.75)),
    # 5 distinct sizes: rho = 1 - D/20; P(rho = 1) = 1/120, P(rho = 0.9) = 4/120 (adjacent
    # swaps) -> P(rho <= 0.8) = 115/120 < 0.975 <= P(rho <= 0.9) = 119/120 -> q = 0.9
    ([1.0, 2.0, 3.0, 4.0, 5.0], 0.9),
])
def test_rho_null_975_of_small_mixes_by_hand(sizes, q):
    n = len(sizes)
    tr = make_trace(np.zeros((5, n)), types=["S"] * n, muscle=[1] * n)
    m = metrics(tr, c0_nominal=np.array(sizes))["muscle1"]
    assert m["rho_null_975"] == pytest.approx(q, abs=1e-9)


def test_rho_p_is_the_share_of_the_null_at_or_above_rho():
    m = metrics(ramp_trace([10, 15, 20, 25, 30, 35, 40, 45]))["muscle1"]
    ref = _independent_null(C0_NOM[:8])
    assert m["rho_p"] == pytest.approx((ref >= m["rho"] - 1e-9).mean())


def test_monte_carlo_null_matches_the_published_critical_value():
    # 10 units of distinct sizes: Spearman's one-sided 2.5 % critical value for n = 10 is
    # 0.648 (Zar, Biostatistical Analysis, table B.20); the 97.5th percentile is that value
    # or the one just below it (rho moves in steps of 12 / 990 = 0.0121).
    tr = make_trace(np.zeros((5, 10)), types=["S"] * 10, muscle=[1] * 10)
    m = metrics(tr, c0_nominal=np.arange(1.0, 11.0))["muscle1"]
    assert m["rho_null_method"] == "monte-carlo"
    assert 0.648 - 12 / 990 - 1e-6 <= m["rho_null_975"] <= 0.6485 + 1e-6


def test_random_orders_stay_inside_their_permutation_distribution():
    # 600 random orders of distinct onsets: rho > q with probability <= 2.5 % and
    # rho >= q with probability >= 2.5 %; bounds at the 1e-4 tails of Binomial(600, 0.025)
    rng = np.random.default_rng(12345)
    n_seeds = 600
    above = at_or_above = 0
    q = None
    for _ in range(n_seeds):
        on = list(10 + 5 * rng.permutation(8))
        mm = metrics(ramp_trace(on))["muscle1"]
        q = mm["rho_null_975"]
        above += mm["rho"] > q
        at_or_above += mm["rho"] >= q
    hi = stats.binom.ppf(1 - 1e-4, n_seeds, 0.025)
    lo = stats.binom.ppf(1e-4, n_seeds, 0.025)
    assert above <= hi
    assert at_or_above >= lo


# ------------------------------------------------------------------ thresholds and bursts

def test_threshold_reads_the_force_just_before_each_onset_median_over_bursts():
    n = 60
    p = np.zeros((n, 16), np.uint8)
    # unit 0: bursts at 3-5 (+10: 4 silent steps < 5, same burst), 16 (5 silent steps:
    # new burst), 40-41; onsets 3, 16, 40
    p[[3, 4, 5, 10, 16, 40, 41], 0] = 1
    # unit 1: the episode's first step is an onset: force[0]
    p[0, 1] = 1
    # unit 8 (muscle 2): one onset at 20
    p[20, 8] = 1
    force = np.zeros((n, 2))
    force[:, 0] = 100.0
    force[0, 0], force[2, 0], force[15, 0], force[39, 0] = 0.25, 2.0, 7.0, 3.0
    force[19, 1] = 1.5
    m = metrics(make_trace(p, force=force))
    m1 = m["muscle1"]
    assert m1["n_bursts"][:2] == [3, 1]
    assert m1["threshold_N"][0] == pytest.approx(3.0)      # median of 2.0, 7.0, 3.0
    assert m1["threshold_N"][1] == pytest.approx(0.25)
    assert m["muscle2"]["threshold_N"][0] == pytest.approx(1.5)
    assert m1["threshold_fraction"][0] == pytest.approx(3.0 / F_MAX)
    # a per-muscle maximal force
    m = metrics(make_trace(p, force=force), f_max_N=[3.0, 6.0])
    assert m["muscle1"]["threshold_fraction"][0] == pytest.approx(1.0)
    assert m["muscle2"]["threshold_fraction"][0] == pytest.approx(0.25)
    # a longer gap merges unit 0's first two bursts: onsets 3, 40 -> median of 2.0, 3.0
    m = metrics(make_trace(p, force=force), burst_gap_s=0.1)
    assert m["muscle1"]["n_bursts"][0] == 2
    assert m["muscle1"]["threshold_N"][0] == pytest.approx(2.5)
    # a threshold window keeps only onsets inside it: steps 10..30 -> the onset at 16
    m = metrics(make_trace(p, force=force), threshold_window=(0.10, 0.30))
    assert m["muscle1"]["threshold_N"][0] == pytest.approx(7.0)
    assert m["muscle1"]["recruited"][1] is False


# ------------------------------------------------------------------ per type

def test_pulse_share_rate_and_duty_per_type():
    n = 100                                                   # 1 s
    p = np.zeros((n, 16), np.uint8)
    p[0:10, 0:5] = 1                                          # each S: 10 pulses, on 10 steps
    p[50:90:2, 5:7] = 1                                       # each FR: 20 pulses at 50 Hz
    m = metrics(make_trace(p))["muscle1"]
    assert m["pulse_share"] == pytest.approx({"S": 50 / 90, "FR": 40 / 90, "FF": 0.0})
    assert m["rate_Hz"] == pytest.approx({"S": 10.0, "FR": 20.0, "FF": 0.0})
    # FR is on from its first to its last pulse: steps 50..88 = 39 steps
    assert m["duty"] == pytest.approx({"S": 0.10, "FR": 0.39, "FF": 0.0})
    assert m["rate_on_Hz"]["S"] == pytest.approx(100.0)
    assert m["rate_on_Hz"]["FR"] == pytest.approx(40 / (2 * 0.39))
    assert m["rate_on_Hz"]["FF"] is None
    assert m["n_pulses"] == [10] * 5 + [20, 20, 0]


def test_min_c0_ratio_and_time_below_0p9():
    n = 50
    c0 = np.tile(C0_NOM, (n, 1))
    c0[10:20, 0] = 0.95 * SIZE["S"]
    c0[20:30, 0] = 0.85 * SIZE["S"]          # 10 steps below 0.9
    c0[30:35, 0] = 0.80 * SIZE["S"]          # 5 more
    c0[5:8, 5] = 0.89 * SIZE["FR"]           # FR0: 3 steps
    c0[:, 8] = 0.5 * SIZE["S"]               # muscle 2's S0 all along
    m = metrics(make_trace(np.zeros((n, 16)), c0=c0))
    m1 = m["muscle1"]
    assert m1["min_c0_ratio"] == pytest.approx({"S": 0.80, "FR": 0.89, "FF": 1.0})
    # mean per unit of the type: S 0.15 s / 5, FR 0.03 s / 2
    assert m1["time_below_0p9_s"] == pytest.approx({"S": 0.03, "FR": 0.015, "FF": 0.0})
    assert m1["min_c0_ratio_unit"][0] == pytest.approx(0.80)
    assert m["muscle2"]["time_below_0p9_s"]["S"] == pytest.approx(0.5 / 5)
    assert m["muscle2"]["min_c0_ratio"]["S"] == pytest.approx(0.5)


# ------------------------------------------------------------------ rotation

def rotation_trace():
    """Muscle 1, 80 steps (0.8 s): S0 fires 0-19 and 40-59, S1 20-39 and 60-79 (every
    step, hand-offs at 20, 40, 60), S2 50-69 (nobody takes over)."""
    p = np.zeros((80, 16), np.uint8)
    p[0:20, 0] = p[40:60, 0] = 1
    p[20:40, 1] = p[60:80, 1] = 1
    p[50:70, 2] = 1
    return make_trace(p)


def test_switches_and_substitutions_on_a_rotation_pattern():
    m = metrics(rotation_trace())["muscle1"]
    # S0: off 20, on 40, off 60 = 3; S1: on 20, off 40, on 60 = 3; S2: on 50, off 70 = 2
    assert m["switches_per_s_unit"] == pytest.approx([3 / 0.8, 3 / 0.8, 2 / 0.8] + [0.0] * 5)
    assert m["switches_per_s"] == pytest.approx(8 / (8 * 0.8))
    # substitutions: S0 off / S1 on at 20, S1 off / S0 on at 40, S0 off / S1 on at 60; S2's
    # off at 70 has no on switch within 5 steps
    assert m["substitutions"] == 3
    assert m["substitutions_per_s"] == pytest.approx(3 / 0.8)


def test_rotation_counts_only_inside_the_hold_window():
    # steps whose middle is in [0.3, 0.8] s: 30..79 (0.5 s); switches between two window
    # steps: S0 on 40, off 60; S1 off 40, on 60; S2 on 50, off 70 = 6; substitutions at 40, 60
    tr = rotation_trace()
    m = metrics(tr, hold_window=(0.3, 0.8))["muscle1"]
    assert m["switches_per_s"] == pytest.approx(6 / (8 * 0.5))
    assert m["substitutions"] == 2
    mask = np.zeros(80, bool)
    mask[30:] = True
    assert metrics(tr, hold_window=mask)["muscle1"] == m
    assert metrics(tr, hold_window=mask)["settings"]["hold_steps"] == 50


def test_substitution_tolerance_and_steady_firing():
    p = np.zeros((80, 16), np.uint8)
    p[0:20, 0] = 1           # S0 falls silent at 20
    p[23:40, 1] = 1          # S1 starts 3 steps later: a substitution (<= 5 steps)
    p[47:60, 2] = 1          # S2 starts 7 steps after S1 stops at 40: not one
    p[0:80:2, 3] = 1         # S3 fires every other step (50 Hz) to the end: one burst,
    p[79, 3] = 1             # on from step 0 to the last step, never switches
    m = metrics(make_trace(p))["muscle1"]
    assert m["substitutions"] == 1
    assert m["switches_per_s_unit"][3] == 0.0
    assert m["n_bursts"][3] == 1
    assert metrics(make_trace(p), substitution_s=0.02)["muscle1"]["substitutions"] == 0
    assert metrics(make_trace(p), substitution_s=0.07)["muscle1"]["substitutions"] == 2
    # a unit pausing for 5 steps (off at 10, on again at 15) is not its own substitute
    p = np.zeros((40, 16), np.uint8)
    p[0:10, 0] = p[15:25, 0] = 1
    m = metrics(make_trace(p))["muscle1"]
    assert m["n_bursts"][0] == 2 and m["substitutions"] == 0


# ------------------------------------------------------------------ steadiness

def test_force_cv_in_the_hold_window():
    n = 100
    f = np.zeros((n, 2))
    f[:, 0] = 50.0                               # outside the window: must not count
    f[40:80, 0] = np.tile([1.0, 3.0], 20)        # mean 2, population std 1 -> CV 0.5
    f[40:80, 1] = 4.0                            # constant: CV 0
    m = metrics(make_trace(np.zeros((n, 16)), force=f), hold_window=(0.40, 0.80))
    assert m["muscle1"]["force_cv"] == pytest.approx(0.5)
    assert m["muscle1"]["force_mean_N"] == pytest.approx(2.0)
    assert m["muscle2"]["force_cv"] == 0.0
    # an empty window: undefined
    m = metrics(make_trace(np.zeros((n, 16)), force=f), hold_window=(5.0, 6.0))
    assert m["muscle1"]["force_cv"] is None and m["muscle1"]["switches_per_s"] is None


# ------------------------------------------------------------------ renaming units

@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 80), rate=st.floats(0.02, 0.9))
def test_renaming_units_of_equal_size_changes_nothing(seed, n, rate):
    rng = np.random.default_rng(seed)
    p = (rng.random((n, 16)) < rate).astype(np.uint8)
    force = np.cumsum(rng.random((n, 2)), axis=0)
    c0 = C0_NOM * rng.uniform(0.6, 1.0, (n, 16))
    # a random permutation within each (muscle, type) group
    perm = np.arange(16)
    for lo, hi in ((0, 5), (5, 7), (8, 13), (13, 15)):
        perm[lo:hi] = lo + rng.permutation(hi - lo)
    a = metrics(make_trace(p, force=force, c0=c0), hold_window=(0.2 * n * DT, n * DT))
    b = metrics(make_trace(p[:, perm], force=force, c0=c0[:, perm]),
                hold_window=(0.2 * n * DT, n * DT))
    for key in ("muscle1", "muscle2"):
        ma, mb = a[key], b[key]
        for k in ("rho", "rho_null_975", "rho_p", "concordance", "n_pairs", "substitutions",
                  "switches_per_s", "force_cv"):
            assert mb[k] == (pytest.approx(ma[k], rel=1e-12, abs=1e-15)
                             if ma[k] is not None else None), k
        for k in ("pulse_share", "rate_Hz", "rate_on_Hz", "duty", "min_c0_ratio",
                  "time_below_0p9_s"):
            for t in ("S", "FR", "FF"):
                assert mb[k][t] == (pytest.approx(ma[k][t], rel=1e-12, abs=1e-15)
                                    if ma[k][t] is not None else None), (k, t)
        # per-unit lists follow the renaming
        off = 0 if key == "muscle1" else 8
        local = perm[off:off + 8] - off
        for k in ("threshold_N", "n_bursts", "switches_per_s_unit", "min_c0_ratio_unit"):
            assert mb[k] == [ma[k][j] for j in local], k


# ------------------------------------------------------------------ reassignments

def test_size_order_assignment_by_hand():
    # muscle 1: units 0,1 (size 1), 2 (size 2), 3 (size 3); motoneuron thresholds 5, never,
    # 1, 3 -> by threshold: 2, 3, 0, 1 -> they drive units 0, 1, 2, 3. Muscle 2 (units 4, 5)
    # is reassigned within itself: thresholds 2, 1 -> 5 drives 4, 4 drives 5.
    thr = [5.0, None, 1.0, 3.0, 2.0, 1.0]
    c0 = [1.0, 1.0, 2.0, 3.0, 1.0, 2.0]
    mus = [1, 1, 1, 1, 2, 2]
    a = size_order_assignment(thr, c0, mus)
    assert a.tolist() == [2, 3, 0, 1, 5, 4]
    # a size-ordered controller keeps its assignment
    assert size_order_assignment([1, 1, 2, 3], [1, 1, 2, 3], [1] * 4).tolist() == [0, 1, 2, 3]


def test_size_order_assignment_makes_a_reversed_controller_size_ordered():
    on = [45, 40, 35, 30, 25, 20, 15, 10]
    tr = ramp_trace(on, [10, 50, 20, 30, 15, 40, 45, 25])
    m = metrics(tr)
    assert m["muscle1"]["concordance"] == 0.0
    a = size_order_assignment(m, C0_NOM, tr["unit_muscle"])
    assert sorted(a[:8]) == list(range(8)) and sorted(a[8:]) == list(range(8, 16))
    # motoneuron i now drives unit a[i]: its pulse train moves to column a[i]
    p2 = np.zeros_like(tr["pulses"])
    p2[:, a] = tr["pulses"]
    m2 = metrics(make_trace(p2, force=tr["force"]))
    for key in ("muscle1", "muscle2"):
        assert m2[key]["concordance"] == 1.0
        assert m2[key]["rho"] == pytest.approx(math.sqrt(0.75), abs=1e-12)


def test_random_assignment_stays_within_each_muscle():
    mus = np.array([1] * 8 + [2] * 8)
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(20):
        a = random_assignment(mus, rng)
        assert sorted(a[:8]) == list(range(8)) and sorted(a[8:]) == list(range(8, 16))
        seen.add(tuple(a))
    assert len(seen) > 1
    b = random_assignment(mus, np.random.default_rng(3))
    assert b.tolist() == list(random_assignment(mus, np.random.default_rng(3)))


# ------------------------------------------------------------------ the plant and real traces

def test_unit_sizes_of_the_reference_plant():
    from plant.params import PlantParams

    c0, f_max = unit_sizes(PlantParams())
    # seed (26), (24): 169 S fibres of 17 um: k_min = 8e5 / (pi 169 17^2) -> C0 = 4 / k_min
    assert c0[0] == pytest.approx(4.0 / (8e5 / (math.pi * 169 * 17.0**2)))
    assert c0.shape == (16,)
    # f = 40, 9.807e-3 N/gf, muscle 1 = units 0..7
    assert f_max == pytest.approx([40 * 9.807e-3 * c0[:8].sum(), 40 * 9.807e-3 * c0[8:].sum()])
    assert f_max[0] == pytest.approx(6.30, abs=0.01)


def test_on_a_normalised_synthetic_trace():
    from neuroevo.sim.episode_trace import episode_trace, synthetic_trace
    from plant.params import PlantParams

    tr = episode_trace(synthetic_trace(400, seed=1))
    c0, f_max = unit_sizes(PlantParams())
    m = recruitment_metrics(tr, c0_nominal=c0, f_max_N=f_max, hold_window=(1.0, 4.0))
    json.dumps(m, allow_nan=False)
    # synthetic_trace recruits in size order by construction
    for key in ("muscle1", "muscle2"):
        assert m[key]["concordance"] >= 0.9
        assert m[key]["rho"] > m[key]["rho_null_975"]
        assert m[key]["unit_names"][0] == f"m{key[-1]}_S0"
    assert m["settings"]["hold_steps"] == 300


def test_bad_arguments_raise_value_error():
    tr = ramp_trace([10] * 8)
    with pytest.raises(ValueError, match="c0_nominal"):
        recruitment_metrics(tr, c0_nominal=C0_NOM[:5], f_max_N=F_MAX)
    with pytest.raises(ValueError, match="burst_gap_s"):
        recruitment_metrics(tr, c0_nominal=C0_NOM, f_max_N=F_MAX, burst_gap_s=0)
    with pytest.raises(ValueError, match="hold_window"):
        recruitment_metrics(tr, c0_nominal=C0_NOM, f_max_N=F_MAX, hold_window=(1, 2, 3))
    with pytest.raises(ValueError, match="f_max_N"):
        recruitment_metrics(tr, c0_nominal=C0_NOM, f_max_N=0.0)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from([-1.5, 0.0, 0.25, 2.0, 7.0, math.inf]), min_size=1, max_size=12))
def test_ranks2_is_twice_scipy_average_ranks(values):
    """The written-out twice-average-ranks equal 2 x scipy.stats.rankdata (ties, inf)."""
    from neuroevo.metrics.recruitment import _ranks2
    x = np.asarray(values)
    got = _ranks2(x)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(got, np.rint(2.0 * stats.rankdata(x, method="average")).astype(np.int64))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from([-1.5, 0.0, 0.25, 2.0, 7.0, math.nan]), min_size=2, max_size=12),
       st.integers(0, 2**32 - 1))
def test_spearman_rho_is_scipys_spearmanr_rounded(thresholds, seed):
    """spearman_rho = round(scipy.stats.spearmanr(...).statistic, 12), NaN thresholds
    ranked above every finite one; NaN where scipy's is undefined (all tied)."""
    from neuroevo.metrics.recruitment import spearman_rho
    t = np.asarray(thresholds)
    sizes = np.random.default_rng(seed).choice([1.0, 2.0, 3.5, 10.0], size=t.size)
    got = spearman_rho(sizes, t)
    tt = np.where(np.isnan(t), np.inf, t)
    if np.all(sizes == sizes[0]) or np.all(tt == tt[0]):
        assert math.isnan(got)
        return
    ref = stats.spearmanr(sizes, tt).statistic
    assert got == pytest.approx(ref, abs=2e-12)
    assert got == round(got, 12)


def test_ranks2_by_hand():
    """[3, 1, 3, 2] -> ranks 3.5, 1, 3.5, 2 -> twice: 7, 2, 7, 4 (a hand computation)."""
    from neuroevo.metrics.recruitment import _ranks2
    np.testing.assert_array_equal(_ranks2(np.array([3.0, 1.0, 3.0, 2.0])), [7, 2, 7, 4])


def test_run_processes_do_not_import_scipy_stats():
    """The per-generation recruitment log must not pull scipy.stats (0.6 s) into every run."""
    import subprocess
    import sys
    code = ("import sys, neuroevo.runs.recruitment_log, neuroevo.runs.run; "
            "print('scipy.stats' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
