"""Every closed-loop metric recomputed in NumPy from the kernel's own trace (issue 13).

The episodes are chosen so that every metric is exercised: limbs driven into both
ends of the range (the hard limit acts, each of the two nociceptors fires), pressed
into the obstacle, and withdrawing from it after contact.  Each metric is computed
here from its definition (``neuroevo.sim.closed_loop`` docstring, seed (41)) over
the recorded per-step columns, never from the kernel's accumulators; for both kernels
(the per-pair reference and the lockstep kernel runs use by default).
"""
import math

import numpy as np
import pytest

from neuroevo.sim.closed_loop import METRIC_NAMES, OVERSHOOT_JUMP_RAD, trace_columns
from neuroevo.sim.tasks import HoldTask, WithdrawTask
from plant import PlantParams
from plant.layout import S_CUT, S_NOC_0, S_NOC_PI
from test_closed_loop import wired

KERNELS = ("pair", "lockstep")      # the per-pair reference and the default lockstep kernel


def _overshoot(theta, target, theta0):
    """Largest excursion past the target in each segment's approach direction (>= 0)."""
    n = len(target)
    starts = [0] + [k for k in range(1, n) if abs(target[k] - target[k - 1]) > OVERSHOOT_JUMP_RAD]
    ends = starts[1:] + [n]
    best = 0.0
    for a, b in zip(starts, ends):
        before = theta0 if a == 0 else theta[a - 1]       # the angle when the segment starts
        d = np.sign(target[a] - before)
        best = max(best, float(np.max(d * (theta[a:b] - target[a:b]), initial=0.0)))
    return best


def _recompute(row, cols, p, settle, theta0, dt):
    """The metrics of one (individual, episode) trace row ``(n_steps, n_cols)``."""
    col = lambda name: row[:, cols[name]]            # noqa: E731
    theta, target = col("theta")[:, 0], col("target")[:, 0]
    n = len(theta)
    err = theta[settle:] - target[settle:]
    c0, nominal = col("c0"), np.asarray(p.mu_c0_gf)
    aff = col("afferents")
    pulses = col("pulses")
    contact_f = col("contact_force")[:, 0]
    force = col("force")
    out = {
        "error_rms": math.sqrt(np.mean(err ** 2)),
        "overshoot": _overshoot(theta, target, theta0),
        "desens": float(np.sum(1.0 - c0 / nominal)) / (p.n_mu * n),
        "pain": float(np.mean(np.minimum(1.0, (aff[:, S_NOC_PI] + aff[:, S_NOC_0]) / p.rate_max_hz))),
        "effort": float(pulses.mean()),
        "contact": int(np.count_nonzero(contact_f > 0.0)) * dt,
        "limit": float(np.mean(col("limit")[:, 0] != 0.0)),
        "effort_energy": float(np.sum(pulses * nominal)) / (n * nominal.sum()),
    }
    # a pulse's metabolic cost: C0 x its type's heat rate (Umberger et al. 2003: S 25, FR 89
    # (50 % fast), FF 153 W/kg), normalised like effort_energy
    cost = nominal * np.array([25.0, 89.0, 153.0])[np.asarray(p.mu_type)]
    out["effort_metabolic"] = float(np.sum(pulses * cost)) / (n * cost.sum())
    touched = np.nonzero(contact_f > 0.0)[0]
    if p.obstacle_enabled and touched.size:
        side = -p.obstacle_dir * (theta[touched[0]:] - p.obstacle_angle_rad)
        out["withdrawal"] = float(np.mean(side))
    else:
        out["withdrawal"] = 0.0
    f = force[settle:]
    mean, sd = f.mean(axis=0), f.std(axis=0)          # population s.d. (ddof 0)
    out["force_cv"] = float(sd.sum() / mean.sum()) if mean.sum() > 0 else 0.0
    return out, aff


def _cases():
    """``[(label, params, episodes, net)]``: the obstacle, and both range ends without it."""
    base = PlantParams()
    task = WithdrawTask(obstacle_deg=110.0, theta0_deg=80.0, theta0_jitter_deg=3.0, beyond_deg=30.0,
                        episodes=2, duration_s=2.0, settle_s=0.5)
    pw = PlantParams.from_dict({**base.to_dict(), **task.plant_overrides()})
    ep_w = task.make_episodes(4, 0, pw.dt_s)

    def reflex(w, mus):                 # individual 2: cutaneous contact -> flex, extensors off
        w[2, S_CUT, mus == 0] = 300.0
        w[2, S_CUT, mus == 1] = -300.0

    # 0: extensors on (pressed into the obstacle); 1: flexors on (to the 0 end); 2: withdraws
    net_w = wired(pw, [1, 0, 1], n_pop=3, scale=60.0, extra=reflex)
    # no obstacle, no gravity: 0 flexes to the 0 end, 1 extends to the pi end, 2 at rest
    p0 = PlantParams.from_dict({**base.to_dict(), "g_m_per_s2": 0.0})
    ep_0 = HoldTask(episodes=2, duration_s=1.5, settle_s=0.3, target_deg=90.0, theta0_deg=90.0,
                    theta0_jitter_deg=15.0).make_episodes(2, 0, p0.dt_s)
    net_0 = wired(p0, [0, 1, None], n_pop=3, scale=150.0)
    return [("obstacle", pw, ep_w, net_w), ("range", p0, ep_0, net_0)]


@pytest.fixture(scope="module", params=KERNELS)
def recomputed(request, run_kernel):
    rows = []
    for label, p, ep, net in _cases():
        sc, _spk, div, tr = run_kernel(net, p, ep, request.param, record=True)
        assert not div.any(), label
        cols = trace_columns(p.n_mu, net.n_in)
        n_ep = ep.n_episodes
        for q in range(tr.shape[0]):
            k, e = divmod(q, n_ep)
            want, aff = _recompute(tr[q], cols, p, ep.settle_steps, ep.theta0[e], p.dt_s)
            got = {m: float(sc[m][k, e]) for m in METRIC_NAMES}
            rows.append((f"{label}[{k},{e}]", got, want, aff))
    return rows


def test_the_episodes_exercise_every_metric(recomputed):
    """Without this, a metric that is 0 everywhere would pass any recomputation."""
    for m in METRIC_NAMES:
        assert any(abs(want[m]) > 1e-6 for _l, _g, want, _a in recomputed), m
    assert any(w["withdrawal"] < 0 for _l, _g, w, _a in recomputed)    # pressed in
    assert any(w["withdrawal"] > 0 for _l, _g, w, _a in recomputed)    # touched, then away
    # both range ends and both nociceptors, each on its own somewhere
    assert any(a[:, S_NOC_0].max() > 0 and a[:, S_NOC_PI].max() == 0 for *_x, a in recomputed)
    assert any(a[:, S_NOC_PI].max() > 0 for *_x, a in recomputed)
    assert any(w["limit"] > 0 for _l, _g, w, _a in recomputed)


@pytest.mark.parametrize("metric", METRIC_NAMES)
def test_metric_equals_its_recomputation(recomputed, metric):
    for label, got, want, _aff in recomputed:
        assert got[metric] == pytest.approx(want[metric], rel=1e-11, abs=1e-14), (label, metric)
