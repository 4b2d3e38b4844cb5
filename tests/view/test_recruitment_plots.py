"""The recruitment plot's title (rho and concordance) and the run-log plots of rho and
pulse shares over generations."""

import numpy as np

from neuroevo.sim.episode_trace import episode_trace
from neuroevo.view.plots import (draw_pulse_shares, draw_recruitment, draw_recruitment_rho,
                                 make_plots, plot_pulse_shares, plot_recruitment,
                                 plot_recruitment_rho, recruitment_title)

C0 = np.array(([0.77] * 5 + [3.06] * 2 + [6.11]) * 2)


def _ordered_trace(n=400):
    """Muscle 1 recruits S (together), then FR, then FF; muscle 2 the reverse.
    The force rises with time, so the thresholds follow the onset order."""
    onset = np.zeros(16, dtype=int)
    onset[:8] = [50] * 5 + [150, 150, 250]          # size order, ties within a type
    onset[8:] = [250] * 5 + [150, 150, 50]          # reversed
    pulses = np.zeros((n, 16), np.uint8)
    for u in range(16):
        pulses[onset[u]:, u] = 1
    t = np.arange(n)
    force = np.stack([0.01 * t, 0.01 * t], axis=1)
    tr = {"dt_s": 0.01, "theta": np.full(n, 1.5), "omega": np.zeros(n), "force": force,
          "length": np.full((n, 2), 0.2), "q_c": np.zeros((n, 16)), "c0": np.tile(C0, (n, 1)),
          "t_sec": np.zeros((n, 16)), "pulses": pulses,
          "unit_types": (["S"] * 5 + ["FR"] * 2 + ["FF"]) * 2,
          "unit_muscle": np.array([1] * 8 + [2] * 8)}
    return episode_trace(tr)


def test_title_gives_rho_and_concordance():
    title = recruitment_title(_ordered_trace())
    # hand-computed: ties within a type and size order give rho 1; the reverse -1
    assert title == ("muscle 1: rho 1.00, concordance 1.00 | "
                     "muscle 2: rho -1.00, concordance 0.00")


def test_recruitment_plot_written(tmp_path):
    p = plot_recruitment(_ordered_trace(), tmp_path / "r.png")
    assert p.stat().st_size > 1000


def test_recruitment_plot_draws_each_units_onset_force():
    """Force rises 0.01 N a step and the plot takes the force of the step before a
    burst's first spike, so a unit with onset step k is drawn at 0.01 (k - 1) N (hand
    numbers from ``_ordered_trace``): S 0.49 N, FR 1.49 N, FF 2.49 N in muscle 1, the
    reverse in muscle 2; the probability panels have one line per unit."""
    from matplotlib.collections import PathCollection
    tr = _ordered_trace()
    top, m1, m2 = draw_recruitment(tr)
    got = sorted(round(float(y), 9) for c in top.collections if isinstance(c, PathCollection)
                 for y in np.asarray(c.get_offsets())[:, 1])
    assert got == sorted([0.49] * 5 + [1.49] * 2 + [2.49] + [2.49] * 5 + [1.49] * 2 + [0.49])
    assert len(m1.get_lines()) == 8 and len(m2.get_lines()) == 8


def test_run_log_plots_draw_rho_null_and_shares(recruitment_records):
    """rho 0.1 g and its null 0.73 per generation; pulse shares 0.5, 0.3, 0.2 (the
    records' hand-set numbers), in both muscles' panels."""
    recs = recruitment_records(5)
    for ax in draw_recruitment_rho(recs):
        rho, null = ax.get_lines()[:2]
        np.testing.assert_array_equal(rho.get_xdata(), np.arange(5))
        np.testing.assert_allclose(rho.get_ydata(), 0.1 * np.arange(5))
        np.testing.assert_array_equal(null.get_ydata(), np.full(5, 0.73))
    for ax in draw_pulse_shares(recs):
        ys = {ln.get_label(): ln.get_ydata() for ln in ax.get_lines()}
        np.testing.assert_array_equal(ys["S (probe)"], np.full(5, 0.5))
        np.testing.assert_array_equal(ys["FR (probe)"], np.full(5, 0.3))
        np.testing.assert_array_equal(ys["FF (probe)"], np.full(5, 0.2))


def test_run_log_plots(tmp_path, recruitment_records):
    assert plot_recruitment_rho(recruitment_records(with_rec=False), tmp_path / "a.png") is None
    assert plot_pulse_shares(recruitment_records(with_rec=False), tmp_path / "b.png") is None
    assert plot_recruitment_rho(recruitment_records(), tmp_path / "a.png").stat().st_size > 1000
    assert plot_pulse_shares(recruitment_records(), tmp_path / "b.png").stat().st_size > 1000
    names = {p.name for p in make_plots(None, recruitment_records(), tmp_path / "all")}
    assert names == {"fitness_terms.png", "recruitment_rho.png", "pulse_shares.png"}
    names = {p.name for p in make_plots(None, recruitment_records(with_rec=False), tmp_path / "none")}
    assert names == {"fitness_terms.png"}
