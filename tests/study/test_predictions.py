"""Verdicts of registered hypotheses on hand-made per-run values: every p worked out by
hand (exact signed-rank and binomial tails) or by an explicit scipy call on the raw
numbers, the Holm correction by hand, and one hypothesis crafted for each verdict."""
import json
import math

import numpy as np
import pytest
from scipy import stats as sps

from neuroevo.study.predictions import (INCONCLUSIVE, NOT_SUPPORTED, SUPPORTED, adjust,
                                        hodges_lehmann, verdict_of, verdicts)
from neuroevo.study.schema import PredictionsConfig

SEED = 20261215


def rows(data: dict) -> list:
    """``{condition: [cost per seed]}`` -> collect_runs-style rows (statistic ``cost``)."""
    out = []
    for c, vals in data.items():
        for s, v in enumerate(vals, 1):
            out.append({"condition": c, "seed": s, "generation": 2, "cost": v, "terms": {},
                        "final": {"task": {}}, "gen0": None})
    return out


def block(hyps, correction="holm", seeds=6, alpha=0.05):
    return PredictionsConfig.model_validate({"seeds": seeds, "alpha": alpha,
                                             "correction": correction, "hypotheses": hyps})


def hyp(id_, test, direction="greater", sesoi=0.1, **kw):
    return {"id": id_, "theory": "T", "statement": "S", "statistic": "cost", "test": test,
            "direction": direction, "sesoi": sesoi, **kw}


DATA = {
    "up": [0.3, 0.5, 0.7, 0.9, 1.1, 1.3],              # all > 0: exact one-sided p = 1/64
    "flat": [-0.03, -0.02, -0.01, 0.01, 0.02, 0.015],    # tight around 0
    "wide": [-1.0, 2.0, -0.5, 1.5, 0.2, -0.8],           # wide around 0
    "five": [0.3, 0.5, 0.7, 0.9, 1.1, None],             # one undefined: p = 1/32
}

FAMILY = [hyp("H1", "wilcoxon", condition="up"),
          hyp("H2", "wilcoxon", condition="flat"),
          hyp("H3", "wilcoxon", condition="wide")]


def test_three_verdicts_by_hand():
    sec = verdicts(block(FAMILY), rows(DATA), list(DATA), [])
    h1, h2, h3 = sec["hypotheses"]
    # H1: W+ = 21, every sign positive: P = 1/2^6 exactly
    assert h1["p"] == pytest.approx(1 / 64)
    # the raw p of H2, H3: scipy's wilcoxon on the raw numbers, called here
    p2 = sps.wilcoxon(DATA["flat"], alternative="greater").pvalue
    p3 = sps.wilcoxon(DATA["wide"], alternative="greater").pvalue
    assert h2["p"] == pytest.approx(p2) and h3["p"] == pytest.approx(p3)
    # Holm by hand over the three: sorted ascending, (m - i) p, running max, capped at 1
    ps = {"H1": 1 / 64, "H2": p2, "H3": p3}
    order = sorted(ps, key=ps.get)
    adj, run = {}, 0.0
    for i, k in enumerate(order):
        run = max(run, (3 - i) * ps[k])
        adj[k] = min(1.0, run)
    assert h1["p_corrected"] == pytest.approx(adj["H1"]) == pytest.approx(3 / 64)
    assert h2["p_corrected"] == pytest.approx(adj["H2"])
    # estimates: medians by hand
    assert h1["estimate"] == pytest.approx(0.8) and h2["estimate"] == pytest.approx(0.0)   # (-0.01 + 0.01) / 2
    # CI: scipy.stats.bootstrap, percentile, the stored seed, called here on the raw numbers
    ci = sps.bootstrap((np.array(DATA["flat"]),), np.median, n_resamples=9999,
                       method="percentile", rng=np.random.default_rng(SEED)).confidence_interval
    assert h2["ci95"] == pytest.approx([ci.low, ci.high])
    assert sec["bootstrap_seed"] == SEED
    # verdicts: H1 3/64 < 0.05 and median 0.8 > 0; H2's CI upper < 0 + 0.1; H3 neither
    assert h2["ci95"][1] < 0.1 and h3["ci95"][1] > 0.1
    assert [h["verdict"] for h in (h1, h2, h3)] == [SUPPORTED, NOT_SUPPORTED, INCONCLUSIVE]
    assert sec["complete"] and all(h["complete"] for h in (h1, h2, h3))
    json.dumps(sec, allow_nan=False)


def test_the_correction_decides():
    """Five positive values: p = 1/32 = 0.03125 < 0.05, but Holm over three makes it
    3/32 = 0.094 (the others larger): inconclusive (its CI reaches past 0.1); without the
    correction, supported; Bonferroni: 3/32 as well."""
    fam = [hyp("H1", "wilcoxon", condition="five")] + FAMILY[1:]
    holm = verdicts(block(fam), rows(DATA), list(DATA), [])["hypotheses"][0]
    assert holm["p"] == pytest.approx(1 / 32) and holm["p_corrected"] == pytest.approx(3 / 32)
    assert holm["n"] == 5 and holm["n_dropped"] == 1
    assert holm["verdict"] == INCONCLUSIVE
    none = verdicts(block(fam, "none"), rows(DATA), list(DATA), [])["hypotheses"][0]
    assert none["p_corrected"] == pytest.approx(1 / 32) and none["verdict"] == SUPPORTED
    bonf = verdicts(block(fam, "bonferroni"), rows(DATA), list(DATA), [])["hypotheses"][0]
    assert bonf["p_corrected"] == pytest.approx(3 / 32)


def test_the_direction_decides():
    """The same data predicted the other way: p = 1 - (all but the top) -> large; the
    estimate is not below 0; the CI lower bound 0.3ish > 0 - 0.1: not supported."""
    sec = verdicts(block([hyp("H1", "wilcoxon", direction="less", condition="up")]),
                   rows(DATA), list(DATA), [])
    h = sec["hypotheses"][0]
    assert h["p"] == pytest.approx(1.0)          # P(W+ <= 21) = 1
    assert h["verdict"] == NOT_SUPPORTED
    # the rule alone: a small p with the estimate on the wrong side is never support
    assert verdict_of(0.001, 0.05, -0.5, [-0.8, -0.2], 0.0, 0.1, "greater") == NOT_SUPPORTED
    assert verdict_of(0.001, 0.05, 0.5, [0.2, 0.8], 0.0, 0.1, "greater") == SUPPORTED
    assert verdict_of(0.001, 0.05, 0.5, [0.2, 0.8], 0.0, 0.1, "less") == NOT_SUPPORTED
    # two-sided: not supported only when the CI lies inside (ref - sesoi, ref + sesoi)
    assert verdict_of(0.5, 0.05, 0.01, [-0.05, 0.05], 0.0, 0.1, "two-sided") == NOT_SUPPORTED
    assert verdict_of(0.5, 0.05, 0.01, [-0.05, 0.15], 0.0, 0.1, "two-sided") == INCONCLUSIVE
    assert verdict_of(None, 0.05, 0.01, [-0.05, 0.05], 0.0, 0.1, "greater") == NOT_SUPPORTED


def test_mannwhitney_hodges_lehmann_by_hand():
    a, b = [3.0, 4.0, 5.0, 6.0], [0.0, 1.0, 2.0, 10.0]
    # the 16 differences a_i - b_j sorted: -7 -6 -5 -4 1 2 2 3 3 3 4 4 4 5 5 6: median 3
    assert float(hodges_lehmann(a, b)) == 3.0
    sec = verdicts(block([hyp("M", "mannwhitney", conditions=["A", "B"], sesoi=0.5)], seeds=4),
                   rows({"A": a, "B": b}), ["A", "B"], [])
    h = sec["hypotheses"][0]
    assert h["estimate"] == 3.0 and h["n"] == [4, 4]
    assert h["p"] == pytest.approx(sps.mannwhitneyu(a, b, alternative="greater").pvalue)
    # U = 12 of 16 pairs: exact P(U >= 12) = (1 + 1 + 2 + 3 + 5) / 70: the coefficients of q^0..q^4 of [8 choose 4]_q
    assert h["p"] == pytest.approx(12 / 70)
    assert h["verdict"] == INCONCLUSIVE


def test_binomial_share_by_hand():
    vals = [0.9, 0.8, 0.7] + [0.1] * 13                 # 3 of 16 above 0.5
    sec = verdicts(block([hyp("B", "binomial", condition="c", value=0.5, p0=0.025,
                              sesoi=0.05)], seeds=16), rows({"c": vals}), ["c"], [])
    h = sec["hypotheses"][0]
    tail = 1 - sum(math.comb(16, k) * 0.025 ** k * 0.975 ** (16 - k) for k in range(3))
    assert h["p"] == pytest.approx(tail)                # P(X >= 3), X ~ Bin(16, 0.025)
    assert h["estimate"] == pytest.approx(3 / 16) and h["k"] == 3
    assert h["verdict"] == SUPPORTED                    # 0.0070 < 0.05, 0.1875 > 0.025
    # none above: share 0, CI [0, 0] < 0.025 + 0.05: not supported
    sec = verdicts(block([hyp("B", "binomial", condition="c", value=5.0, p0=0.025,
                              sesoi=0.05)], seeds=16), rows({"c": vals}), ["c"], [])
    assert sec["hypotheses"][0]["verdict"] == NOT_SUPPORTED


def test_too_few_values_and_incomplete():
    data = {"c": [0.5, None, float("nan")]}
    sec = verdicts(block([hyp("H", "wilcoxon", condition="c")], seeds=3), rows(data), ["c"],
                   ["c/seed_4"])
    h = sec["hypotheses"][0]
    assert h["n"] == 1 and h["n_dropped"] == 2 and h["verdict"] == INCONCLUSIVE
    assert "too few" in h["note"] and h["p"] is None
    assert not sec["complete"] and not h["complete"] and sec["missing"] == ["c/seed_4"]


def test_adjust_counts_undefined_p_as_one():
    # m = 3 with one undefined: Holm of (0.01, 0.04, 1): 0.03, 0.08, -; Bonferroni 0.03, 0.12
    assert adjust([0.01, None, 0.04], "holm") == pytest.approx([0.03, None, 0.08])
    assert adjust([0.01, None, 0.04], "bonferroni") == pytest.approx([0.03, None, 0.12])
    assert adjust([0.01, None, 0.04], "none") == [0.01, None, 0.04]
