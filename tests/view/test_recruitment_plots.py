"""The recruitment plot's title (rho and concordance) and the run-log plots of rho and
pulse shares over generations."""

import numpy as np

from neuroevo.sim.episode_trace import episode_trace
from neuroevo.view.plots import (make_plots, plot_pulse_shares, plot_recruitment,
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


def _records(n=5, with_rec=True):
    out = []
    for g in range(n):
        m = {"rho": 0.1 * g, "rho_null_975": 0.73, "concordance": 0.5,
             "pulse_share": {"S": 0.5, "FR": 0.3, "FF": 0.2}}
        rec = {"task": None, "probe": {"name": "ramp", "muscle1": m, "muscle2": m}}
        r = {"generation": g, "stats": {"terms": {"error": {"min": 0, "mean": 1, "max": 2}}},
             "best": {"fitness": 1.0 / (g + 1)}}
        if with_rec:
            r["recruitment"] = rec
        out.append(r)
    return out


def test_run_log_plots(tmp_path):
    assert plot_recruitment_rho(_records(with_rec=False), tmp_path / "a.png") is None
    assert plot_pulse_shares(_records(with_rec=False), tmp_path / "b.png") is None
    assert plot_recruitment_rho(_records(), tmp_path / "a.png").stat().st_size > 1000
    assert plot_pulse_shares(_records(), tmp_path / "b.png").stat().st_size > 1000
    names = {p.name for p in make_plots(None, _records(), tmp_path / "all")}
    assert names == {"fitness_terms.png", "recruitment_rho.png", "pulse_shares.png"}
    names = {p.name for p in make_plots(None, _records(with_rec=False), tmp_path / "none")}
    assert names == {"fitness_terms.png"}
