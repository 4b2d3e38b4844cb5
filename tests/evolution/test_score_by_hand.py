"""score_metrics against values computed by hand (issue 13): every term non-zero and
different, non-default weights, a diverged episode and a non-finite metric.

The expected numbers below were worked out on paper from the metric arrays (means over
three episodes, then the weighted sum); none of them comes from the code under test.
"""
from types import SimpleNamespace

import numpy as np
import pytest

from neuroevo.config import FITNESS_TERMS, parse_experiment
from neuroevo.evolution.fitness import DIVERGED_TERM, score_metrics

# individual 0: three clean episodes; individual 1: episode 2 diverged (flag);
# individual 2: episode 0 has an infinite pain (not flagged: counts as diverged too)
INF = float("inf")
M = SimpleNamespace(
    error_rms=np.array([[0.1, 0.2, 0.3], [0.4, 0.6, 9.0], [0.5, 0.5, 0.5]]),
    overshoot=np.array([[0.01, 0.02, 0.03], [0.05, 0.07, 9.0], [0.0, 0.3, 0.3]]),
    desens=np.array([[0.3, 0.6, 0.9], [0.2, 0.4, 9.0], [0.9, 0.0, 0.3]]),
    effort=np.array([[0.4, 0.5, 0.6], [0.1, 0.3, 9.0], [0.2, 0.2, 0.2]]),
    effort_energy=np.array([[0.8, 0.8, 0.8], [0.8, 0.8, 9.0], [0.8, 0.8, 0.8]]),
    pain=np.array([[0.05, 0.10, 0.15], [0.3, 0.1, 9.0], [INF, 0.6, 0.0]]),
    contact=np.array([[0.2, 0.0, 0.4], [0.0, 0.8, 9.0], [0.1, 0.1, 0.4]]),
    force_cv=np.array([[0.07, 0.08, 0.09], [0.02, 0.04, 9.0], [0.3, 0.0, 0.0]]),
    diverged=np.array([[False, False, False], [False, False, True], [False, False, False]]),
)

WEIGHTS = {"error": 1.5, "overshoot": 0.25, "desens": 0.75, "effort": 0.05, "pain": 2.0,
           "contact": 0.4, "steadiness": 0.3}

# per-term means, by hand: individual 0 = (a + b + c) / 3
HAND_0 = {"error": 0.2, "overshoot": 0.02, "desens": 0.6, "effort": 0.5, "pain": 0.1,
          "contact": 0.2, "steadiness": 0.08}
# individual 1: (a + b + 1e6) / 3, the third episode diverged
HAND_1 = {"error": (1.0 + 1e6) / 3, "overshoot": (0.12 + 1e6) / 3, "desens": (0.6 + 1e6) / 3,
          "effort": (0.4 + 1e6) / 3, "pain": (0.4 + 1e6) / 3, "contact": (0.8 + 1e6) / 3,
          "steadiness": (0.06 + 1e6) / 3}
# individual 2: episode 0 diverged (pain inf): (1e6 + b + c) / 3
HAND_2 = {"error": (1e6 + 1.0) / 3, "overshoot": (1e6 + 0.6) / 3, "desens": (1e6 + 0.3) / 3,
          "effort": (1e6 + 0.4) / 3, "pain": (1e6 + 0.6) / 3, "contact": (1e6 + 0.5) / 3,
          "steadiness": (1e6 + 0.0) / 3}
# weighted sums, by hand:
# 0: 1.5*0.2 + 0.25*0.02 + 0.75*0.6 + 0.05*0.5 + 2*0.1 + 0.4*0.2 + 0.3*0.08
#    = 0.3 + 0.005 + 0.45 + 0.025 + 0.2 + 0.08 + 0.024 = 1.084
# 1: (1.5*1.0 + 0.25*0.12 + 0.75*0.6 + 0.05*0.4 + 2*0.4 + 0.4*0.8 + 0.3*0.06) / 3 + 1e6*5.25/3
#    = (1.5 + 0.03 + 0.45 + 0.02 + 0.8 + 0.32 + 0.018) / 3 + 1750000 = 3.138/3 + 1750000
# 2: (1.5*1.0 + 0.25*0.6 + 0.75*0.3 + 0.05*0.4 + 2*0.6 + 0.4*0.5 + 0.3*0.0) / 3 + 1750000
#    = (1.5 + 0.15 + 0.225 + 0.02 + 1.2 + 0.2 + 0) / 3 + 1750000 = 3.295/3 + 1750000
HAND_SCORE = [1.084, 3.138 / 3 + 1750000.0, 3.295 / 3 + 1750000.0]


def _fitness(extra=""):
    w = ", ".join(f"{k}: {v}" for k, v in WEIGHTS.items() if k in FITNESS_TERMS)
    return parse_experiment(f"name: t\nfitness: {{weights: {{{w}}}{extra}}}\n" , "t.yaml").fitness


def test_the_seven_terms_are_these():
    assert set(FITNESS_TERMS) <= set(WEIGHTS)          # a new term needs a hand value here


def test_weighted_score_by_hand():
    fit = _fitness()
    for t in FITNESS_TERMS:
        assert getattr(fit.weights, t) == WEIGHTS[t]                       # not the defaults
    s = score_metrics(M, fit, 3)
    for i, hand in enumerate((HAND_0, HAND_1, HAND_2)):
        for j, t in enumerate(FITNESS_TERMS):
            assert s.terms[i, j] == pytest.approx(hand[t], rel=1e-13), (i, t)
    assert s.score.tolist() == pytest.approx(HAND_SCORE, rel=1e-13)
    assert s.fit[:, 0].tolist() == pytest.approx(HAND_SCORE, rel=1e-13)
    assert s.diverged.tolist() == [0, 1, 1]
    assert DIVERGED_TERM == 1e6


def test_multiobjective_columns_by_hand():
    fit = parse_experiment("name: t\nalgorithm: {name: nsga2}\npopulation: 8\n"
                           "fitness: {mode: multiobjective, objectives: [pain, desens, contact]}\n",
                           "t.yaml").fitness
    s = score_metrics(M, fit, 3)
    assert s.fit[0].tolist() == pytest.approx([0.1, 0.6, 0.2], rel=1e-13)
    assert s.fit[1].tolist() == pytest.approx([(0.4 + 1e6) / 3, (0.6 + 1e6) / 3, (0.8 + 1e6) / 3],
                                              rel=1e-13)


def test_effort_energy_mode_reads_the_energy_metric():
    if "effort_mode" not in type(_fitness()).model_fields:
        pytest.skip("no effort_mode in this tree")
    s = score_metrics(M, _fitness(", effort_mode: energy"), 3)
    assert s.terms[0, FITNESS_TERMS.index("effort")] == pytest.approx(0.8, rel=1e-13)
