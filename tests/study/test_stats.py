"""The study statistics against hand-computed values, and NaN safety."""
import math

import numpy as np
import pytest

from neuroevo.study import stats as st

Z = 1.959963984540054


# ---------------------------------------------------------------- Wilson
def _wilson_by_hand(k, n, z=Z):
    """The Wilson interval written the other textbook way:
    (2k + z^2 -/+ z sqrt(z^2 + 4k(n-k)/n)) / (2(n + z^2))."""
    root = z * math.sqrt(z * z + 4.0 * k * (n - k) / n)
    return ((2 * k + z * z - root) / (2 * (n + z * z)), (2 * k + z * z + root) / (2 * (n + z * z)))


@pytest.mark.parametrize("k,n", [(0, 8), (1, 8), (3, 8), (8, 8), (5, 20), (13, 40)])
def test_wilson_matches_the_formula(k, n):
    w = st.wilson(k, n)
    lo, hi = _wilson_by_hand(k, n)
    assert w["value"] == k / n
    assert w["ci95"][0] == pytest.approx(max(lo, 0.0), abs=1e-12)
    assert w["ci95"][1] == pytest.approx(min(hi, 1.0), abs=1e-12)


def test_wilson_known_numbers():
    # 0 of 8: the upper end is z^2 / (n + z^2) = 3.84146 / 11.84146
    assert st.wilson(0, 8)["ci95"] == [0.0, pytest.approx(3.841458820694124 / 11.841458820694124)]
    # 8 of 8: mirror image
    assert st.wilson(8, 8)["ci95"] == [pytest.approx(8 / 11.841458820694124), 1.0]
    # 4 of 8 is symmetric about 0.5
    lo, hi = st.wilson(4, 8)["ci95"]
    assert lo + hi == pytest.approx(1.0)
    assert st.wilson(0, 0)["ci95"] == [None, None]


# ---------------------------------------------------------------- Holm
def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04 -> 3*0.01 = 0.03, 2*0.03 = 0.06, max(0.06, 1*0.04) = 0.06
    assert st.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    # capped at 1, None entries ignored (m = 2)
    out = st.holm([0.6, None, 0.2])
    assert out[1] is None
    assert out == [pytest.approx(0.6), None, pytest.approx(0.4)]
    assert st.holm([0.7, 0.8]) == [1.0, 1.0]
    assert st.holm([]) == []
    assert st.holm([None]) == [None]


# ---------------------------------------------------------------- rank tests
def test_wilcoxon_exact_small_sample():
    # 8 positive values: the exact two-sided p is 2 / 2^8 (science-notes: 0.0078)
    assert st.wilcoxon_p([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]) == pytest.approx(2 / 256)
    # 4 positive values: 2 / 16
    assert st.wilcoxon_p([1.0, 2.0, 3.0, 4.0]) == pytest.approx(0.125)
    # signed ranks 1..4 with rank 1 negative: W- = 1; P(W- <= 1) = 2/16, two-sided 4/16
    assert st.wilcoxon_p([-1.0, 2.0, 3.0, 4.0]) == pytest.approx(0.25)
    # against mu: shift
    assert st.wilcoxon_p([0.6, 0.7, 0.8, 0.9], mu=0.5) == pytest.approx(0.125)


def test_mannwhitney_exact_small_sample():
    # complete separation of 3 vs 3: one of C(6,3) = 20 orderings each way -> 2/20
    assert st.mannwhitney_p([1, 2, 3], [4, 5, 6]) == pytest.approx(0.1)
    # 2 vs 2 separated: 2 / C(4,2) = 1/3
    assert st.mannwhitney_p([1, 2], [3, 4]) == pytest.approx(1 / 3)
    # 4 vs 4 separated: 2 / 70
    assert st.mannwhitney_p([1, 2, 3, 4], [5, 6, 7, 8]) == pytest.approx(2 / 70)


def test_nan_safety():
    nan = float("nan")
    assert st.wilcoxon_p([]) is None
    assert st.wilcoxon_p([0.0, 0.0, 0.0]) is None              # no value differs from 0
    assert st.wilcoxon_p([None, nan, 0.5]) is not None          # one value left: p = 1
    assert st.wilcoxon_p([None, nan, 0.5]) == pytest.approx(1.0)
    assert st.mannwhitney_p([], [1.0]) is None
    assert st.mannwhitney_p([None, nan], [1.0]) is None
    assert st.mannwhitney_p([2.0, 2.0], [2.0, 2.0, 2.0]) == 1.0
    assert st.median_ci([]) == {"median": None, "ci95": [None, None], "n": 0}
    assert st.median_ci([None, nan]) == {"median": None, "ci95": [None, None], "n": 0}
    assert st.median_ci([0.25]) == {"median": 0.25, "ci95": [0.25, 0.25], "n": 1}
    assert st.median_ci([0.3] * 8) == {"median": 0.3, "ci95": [0.3, 0.3], "n": 8}
    assert st.median_ci([1.0, nan, None, 3.0])["median"] == 2.0


# ---------------------------------------------------------------- bootstrap
def test_median_ci_bootstrap():
    x = [0.9, -0.2, 0.4, 0.1, 0.7, 0.3, 0.5, -0.1]
    a = st.median_ci(x)
    assert a["median"] == pytest.approx(0.35)                  # (0.3 + 0.4) / 2 by hand
    lo, hi = a["ci95"]
    assert min(x) <= lo <= a["median"] <= hi <= max(x)
    assert a == st.median_ci(x)                                  # fixed seed: reproducible
    assert st.median_ci(list(reversed(x)))["ci95"] != [None, None]


def test_median_ci_width_matches_asymptotics():
    # median of 0..99: asymptotic SE = sqrt(pi/2) * sd / sqrt(n) = 1.2533 * 29.01 / 10 = 3.64;
    # a 95 % CI of about +/- 1.96 * 3.64 = 7.1 around 49.5 (independent of the code)
    x = np.arange(100, dtype=float)
    lo, hi = st.median_ci(x)["ci95"]
    assert 49.5 - 7.1 - 2.5 < lo < 49.5 - 7.1 + 2.5
    assert 49.5 + 7.1 - 2.5 < hi < 49.5 + 7.1 + 2.5


def test_wilcoxon_ties_fast_path_same_bits_as_scipy():
    """Tied samples (the recruitment metrics' usual case: rho of one late unit) take the
    vectorised permutation test; its p is scipy.stats.wilcoxon's to the bit."""
    from scipy import stats as sps
    from neuroevo.study.stats import _wilcoxon_ties_p
    rng = np.random.default_rng(7)
    levels = np.array([-0.79, -0.43, -0.29, -0.12, 0.38, 0.67, 0.2, 0.05])
    n_fast = 0
    for trial in range(60):
        n = 13 if trial < 2 else int(rng.integers(2, 11))
        x = rng.choice(levels[: int(rng.integers(2, levels.size + 1))], size=n)
        if trial % 3 == 0:
            x = np.concatenate([x, -x[:2]])[:13]          # +-a pairs: ties of |d|
        d = x[x != 0.0]
        want = sps.wilcoxon(d, alternative="two-sided").pvalue
        got = st.wilcoxon_p(list(x), 0.0)
        assert np.float64(got).tobytes() == np.float64(want).tobytes(), (x, got, want)
        if np.unique(np.abs(d)).size < d.size:
            n_fast += 1
            assert np.float64(_wilcoxon_ties_p(d)).tobytes() == np.float64(want).tobytes()
    assert n_fast > 40


def test_bootstrap_by_its_steps_same_bits_as_scipy():
    """median_ci's CI is scipy.stats.bootstrap's (percentile, fixed seed) to the bit, for
    sizes 2-40, with and without ties (the resample indices of a size are drawn once)."""
    import warnings
    from scipy.stats import bootstrap
    rng = np.random.default_rng(5)
    checked = 0
    for trial in range(60):
        n = int(rng.integers(2, 41))
        x = (rng.choice(np.round(rng.normal(size=4), 2), size=n) if trial % 2
             else rng.normal(size=n))
        if np.all(x == x[0]):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = bootstrap((x,), np.median, confidence_level=0.95, n_resamples=st.N_RESAMPLES,
                          method="percentile", vectorized=True, axis=-1,
                          random_state=np.random.default_rng(st.BOOTSTRAP_SEED))
        want = np.float64([r.confidence_interval.low, r.confidence_interval.high])
        got = st.median_ci(list(x))
        assert np.float64(got["ci95"]).tobytes() == want.tobytes(), (x, got, want)
        checked += 1
    assert checked > 50


def test_row_medians_same_bits_as_numpy_median():
    """The bootstrap's row medians (a sort) are ``np.median``'s to the bit: odd and even
    row lengths, ties, infinities, and signed zeros (which go to ``np.median``)."""
    import warnings
    rng = np.random.default_rng(11)
    pool = np.array([-0.0, 0.0, 1.0, -1.0, np.inf, -np.inf, 0.5, 2.0, -3.0])
    for trial in range(400):
        n = int(rng.integers(1, 14))
        a = rng.normal(size=(64, n)) if trial % 3 == 0 else rng.choice(pool, size=(64, n))
        if trial % 5 == 1:
            a = a[~(a == 0).any(axis=1)]    # no zeros: the sort path itself
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")            # inf - inf in both
            want, got = np.median(a, axis=-1), st._row_medians(a)
        assert got.tobytes() == want.tobytes(), a
