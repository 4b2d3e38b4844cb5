"""Per-level figures of the levels task on a hand-made trace: every value worked out by hand."""
import numpy as np
import pytest

from neuroevo.analysis.levels import episode_level_metrics, level_key

N, DT = 100, 0.01


def _trace():
    """Two levels: 0.1 on steps 0-49, 0.2 on steps 50-99; the first 10 steps of each are
    unscored, so each window is 40 steps = 0.4 s.  Units: m1 u0, u1; m2 u2, u3."""
    p = np.zeros((N, 4), dtype=np.uint8)
    p[[10, 20, 30, 40], 0] = 1          # level 0.1: 4 pulses -> 10 Hz, active
    p[15, 1] = 1                        # level 0.1: 1 pulse -> 2.5 Hz, not active
    p[60:100:2, 0] = 1                  # level 0.2: 20 pulses -> 50 Hz, one burst 60..98
    p[[70, 80], 1] = 1                  # level 0.2: 2 pulses -> 5 Hz, active
    p[5, 3] = 1                         # unscored step: counts nowhere
    level = np.where(np.arange(N) < 50, 0.1, 0.2)
    ref = level * 10.0                  # F1_max 10 N
    f1 = np.where(np.arange(N) < 50, 1.1 * ref, ref * (1 + 0.2 * (-1.0) ** np.arange(N)))
    tr = {"dt_s": DT, "time_s": np.arange(1, N + 1) * DT,
          "force": np.stack([f1, np.full(N, 1.0)], axis=1), "c0": np.full((N, 4), 10.0),
          "pulses": p, "unit_muscle": np.array([1, 1, 2, 2]),
          "unit_types": ["S", "FF", "S", "FF"], "unit_names": ["a", "b", "c", "d"]}
    within = np.arange(N) % 50
    win = {"level": level, "scored": within >= 10, "force_ref": ref, "f1_max_N": 10.0}
    return tr, win


def test_per_level_figures_by_hand():
    tr, win = _trace()
    out = episode_level_metrics(tr, win, [0.1, 0.2], np.array([10.0, 20.0, 10.0, 20.0]),
                                np.array([10.0, 10.0]))
    assert sorted(out) == ["10", "20"]
    lo, hi = out["10"], out["20"]
    assert lo["steps"] == 40 and hi["steps"] == 40
    # error: +10 % on every scored step of level 0.1; +-20 % alternating on level 0.2
    assert lo["error"] == pytest.approx(0.1) and hi["error"] == pytest.approx(0.2)
    assert lo["muscle1"]["active_units"] == 1 and hi["muscle1"]["active_units"] == 2
    assert lo["muscle1"]["rate_mean_Hz"] == pytest.approx(10.0)          # u0 alone
    assert lo["muscle1"]["rate_peak_Hz"] == pytest.approx(10.0)
    assert hi["muscle1"]["rate_mean_Hz"] == pytest.approx((50.0 + 5.0) / 2)
    assert hi["muscle1"]["rate_peak_Hz"] == pytest.approx(50.0)
    assert lo["muscle2"]["active_units"] == 0 and lo["muscle2"]["rate_mean_Hz"] is None
    assert lo["muscle2"]["rate_peak_Hz"] == 0.0
    # switches between consecutive window steps (bursts split by >= 5 silent steps):
    # level 0.1: u0 four one-step bursts, the first's on-switch from outside the window
    # -> 7, u1 -> 2: 9 / (2 units x 0.4 s) = 11.25; level 0.2: u0 one burst 60..98, only
    # its off-switch 98 -> 99 inside -> 1, u1 two bursts -> 4: 5 / 0.8 = 6.25
    assert lo["muscle1"]["switches_per_s"] == pytest.approx(11.25)
    assert hi["muscle1"]["switches_per_s"] == pytest.approx(6.25)
    assert lo["muscle2"]["switches_per_s"] == 0.0
    # substitutions (an off switch with another unit's on switch within 5 steps): level
    # 0.1: u0 off at 11 ~ u1 on at 15, u1 off at 16 ~ u0 on at 20 -> 2 / 0.4 s = 5;
    # level 0.2: u1's on switches 70, 80 are far from u0's only off switch (99) -> 0
    assert lo["muscle1"]["substitutions_per_s"] == pytest.approx(5.0)
    assert hi["muscle1"]["substitutions_per_s"] == 0.0


def test_a_level_without_scored_steps():
    tr, win = _trace()
    out = episode_level_metrics(tr, win, [0.1, 0.3], np.full(4, 10.0), np.full(2, 10.0))
    assert out["30"]["steps"] == 0 and out["30"]["error"] is None and out["30"]["muscle1"] is None


def test_level_keys():
    assert [level_key(x) for x in (0.02, 0.025, 0.05, 0.1, 0.2, 0.4)] == \
        ["2", "2.5", "5", "10", "20", "40"]
