"""The lockstep kernel's per-lane parts of a plant step (:mod:`neuroevo.sim.lockstep`).

One lane is one (individual, episode) pair of a block.  Before a step's network
sub-steps, :func:`_lane_before_net` sets the lane's encoder increments from the
plant's sensors and the command table; after them, :func:`_lane_after_net` ORs the
motor pulses, steps the plant (``plant.step.plant_step``), accumulates the fitness
terms and the trace row, and parks a diverged lane (:func:`_park`);
:func:`_lane_outputs` writes a lane's metrics at the end.  Each does exactly the
per-pair kernel's operations (``neuroevo.sim.closed_loop``) in their order, so that
every metric and trace column is bit-identical (docs/architecture.md).
"""

from __future__ import annotations

import math

import numba

from plant.jit import law_inline  # first: the numba cache folder keyed by the code version
from genomes.encoders import encoder_increments
from neuroevo.sim.closed_loop import (
    OMEGA_MAX, OVERSHOOT_JUMP_RAD, RANGE_TOL, M_CONTACT, M_DESENS, M_EFFORT, M_EFFORT_ENERGY,
    M_EFFORT_METABOLIC, M_ERR, M_FORCE_CV, M_LIMIT, M_OVER, M_PAIN, M_WITHDRAW, _diverged_metrics,
)
from neuroevo.sim.block_network import _net_bad
from neuroevo.sim.lanes import (  # the bundles, their builders and the column indices
    F_ERR2, F_OVER, F_SEG_OVER, F_SEG_DIR, F_DESENS, F_PAIN, F_WITHDRAW, F_PREV_TGT, F_MU1, F_M21,
    F_MU2, F_M22, F_ENERGY, F_C0_TOTAL, F_METAB, F_COST_TOTAL, F_FERR2, I_ERR, I_PULSES, I_CONTACT,
    I_LIMIT, I_TOUCHED, I_WITHDRAW, I_ALIVE, I_BAD, I_FERR, TC_THETA, TC_OMEGA, TC_TARGET,
    TC_CONTACT_F, TC_EXT_TORQUE, TC_LIMIT, TC_LENGTH, TC_VELOCITY, TC_FORCE, TC_QC, TC_C0, TC_TSEC,
    TC_PULSES, TC_MN_SPIKES, TC_IN_SPIKES, TC_AFFERENTS,
)
from plant.layout import (
    JS_CONTACT_F, JS_LIMIT, JS_OMEGA, JS_THETA, JS_TORQUE_EXT, MO_FORCE, MO_LENGTH, MO_VELOCITY,
    MS_C0, MS_QC, MS_TSEC, PJ_OBS_ANGLE, PJ_OBS_DIR, PJ_OBS_ON, PJ_RATE_MAX, PMU_C0_NOM, PMU_COST,
    S_NOC_0, S_NOC_PI,
)
from plant.step import plant_step

__all__ = []


@law_inline
def _lane_before_net(step, ts, tg, q, net, ep, st, out, tr):
    """Pair ``q`` before the step's sub-steps: overshoot segments, encoder increments, pulses.

    ``ts``: the step's row in ``tr`` (``step`` minus the first step of the call's range)."""
    js, fa = st.js[q], st.facc[q]
    th_start = js[JS_THETA]
    if step == 0 or abs(tg - fa[F_PREV_TGT]) > OVERSHOOT_JUMP_RAD:
        if fa[F_SEG_OVER] > fa[F_OVER]:
            fa[F_OVER] = fa[F_SEG_OVER]
        fa[F_SEG_OVER] = 0.0
        d = tg - th_start
        fa[F_SEG_DIR] = 1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0)
    fa[F_PREV_TGT] = tg
    cmd = st.cmd[q]
    cmd_e = ep.cmd[q % ep.cmd.shape[0], step]  # the command rates depend on the episode only
    for c in range(cmd.shape[0]):
        cmd[c] = cmd_e[c]
    if ep.has_noise:
        encoder_increments(st.sens[q], cmd, net.dt_n, ep.noise[q, step], st.inc[q])
    else:
        encoder_increments(st.sens[q], cmd, net.dt_n, ep.noise[0, 0], st.inc[q])
    if out.record:
        tcol = out.tcol
        for m in range(st.pulses.shape[1]):
            tr[ts, tcol[TC_MN_SPIKES] + m] = 0.0
        for j in range(net.n_sens + net.n_cmd):
            tr[ts, tcol[TC_IN_SPIKES] + j] = 0.0


@law_inline
def _park(q, v_reset, st):
    """Stop lane ``q``: network at rest with no input (no spikes, no work for delivery)."""
    st.inc[q][:] = 0.0
    st.phase[q][:] = 0.0
    st.v[q][:] = v_reset
    st.i_e[q][:] = 0.0
    st.i_i[q][:] = 0.0
    st.refr[q][:] = 0
    for s in range(st.ring_e.shape[0]):
        st.ring_e[s, q][:] = 0.0
        st.ring_i[s, q][:] = 0.0
    st.iacc[q, I_ALIVE] = 0


@law_inline
def _lane_after_net(step, ts, tg, ext_torque, fr, q, plant, ep, st, out, tr):
    """Pair ``q`` after the step's sub-steps: network check, plant step, divergence, metrics.

    ``ts``: the step's row in ``tr``; ``fr``: the step's force reference [N] (a force
    task's; 0 when none); its normaliser is read from ``ep.fref`` plane 1
    (:func:`neuroevo.sim.closed_loop.force_ref_array`).
    Returns False when the pair diverged at this step (its accumulators then say so).
    """
    pj, pmu, pm = plant.pj, plant.pmu, plant.pm
    js, ms, mo, sens, pulses = st.js[q], st.ms[q], st.mo[q], st.sens[q], st.pulses[q]
    fa, ia = st.facc[q], st.iacc[q]
    n_mu = pmu.shape[1]
    ns = st.n_step[q]
    cq = st.count[q]
    n_inter = ns.shape[0] - n_mu
    for m in range(n_mu):  # p(t) = 1 if the unit's motoneuron fired in any sub-step of the step
        c = ns[n_inter + m]
        pulses[m] = 1 if c != 0 else 0
        cq[m] += c
    if _net_bad(st.v[q], st.i_e[q], st.i_i[q]):
        ia[I_BAD] = 1
        return False
    plant_step(pj, pmu, pm, js, ms, mo, sens, pulses, ext_torque)
    th = js[JS_THETA]
    om = js[JS_OMEGA]
    if (not (math.isfinite(th) and math.isfinite(om)) or abs(om) > OMEGA_MAX
            or th < -RANGE_TOL or th > math.pi + RANGE_TOL):
        ia[I_BAD] = 1
        return False
    bad = False
    for j in range(sens.shape[0]):
        if not math.isfinite(sens[j]):
            bad = True
    if bad:
        ia[I_BAD] = 1
        return False
    # metrics, in the per-pair kernel's order
    dth = th - tg
    if step >= ep.settle:
        fa[F_ERR2] += dth * dth
        ia[I_ERR] += 1
        n_err = ia[I_ERR]
        f1 = mo[0, MO_FORCE]
        d1 = f1 - fa[F_MU1]
        fa[F_MU1] += d1 / n_err
        fa[F_M21] += d1 * (f1 - fa[F_MU1])
        f2 = mo[1, MO_FORCE]
        d2 = f2 - fa[F_MU2]
        fa[F_MU2] += d2 / n_err
        fa[F_M22] += d2 * (f2 - fa[F_MU2])
    if fr > 0.0:
        rel = (mo[0, MO_FORCE] - fr) / ep.fref[q % ep.fref.shape[0], 1, step]
        fa[F_FERR2] += rel * rel
        ia[I_FERR] += 1
    x = fa[F_SEG_DIR] * dth
    if x > fa[F_SEG_OVER]:
        fa[F_SEG_OVER] = x
    desens = fa[F_DESENS]
    n_pulses = ia[I_PULSES]
    energy = fa[F_ENERGY]
    metab = fa[F_METAB]
    for u in range(n_mu):
        c0n = pmu[PMU_C0_NOM, u]
        if c0n > 0.0:
            desens += 1.0 - ms[MS_C0, u] / c0n
        n_pulses += pulses[u]
        if pulses[u] != 0:
            energy += c0n
            metab += pmu[PMU_COST, u]
    fa[F_DESENS] = desens
    ia[I_PULSES] = n_pulses
    fa[F_ENERGY] = energy
    fa[F_METAB] = metab
    rate_max = pj[PJ_RATE_MAX]
    if rate_max > 0.0:
        pn = (sens[S_NOC_PI] + sens[S_NOC_0]) / rate_max
        fa[F_PAIN] += pn if pn < 1.0 else 1.0
    if js[JS_CONTACT_F] > 0.0:
        ia[I_CONTACT] += 1
        ia[I_TOUCHED] = 1
    if js[JS_LIMIT] != 0.0:
        ia[I_LIMIT] += 1
    if ia[I_TOUCHED] != 0 and pj[PJ_OBS_ON] != 0.0:
        fa[F_WITHDRAW] += -pj[PJ_OBS_DIR] * (th - pj[PJ_OBS_ANGLE])
        ia[I_WITHDRAW] += 1
    if out.record:
        tcol = out.tcol
        tr[ts, tcol[TC_THETA]] = th
        tr[ts, tcol[TC_OMEGA]] = om
        tr[ts, tcol[TC_TARGET]] = tg
        tr[ts, tcol[TC_CONTACT_F]] = js[JS_CONTACT_F]
        tr[ts, tcol[TC_EXT_TORQUE]] = js[JS_TORQUE_EXT]
        tr[ts, tcol[TC_LIMIT]] = js[JS_LIMIT]
        for mm in range(2):
            tr[ts, tcol[TC_LENGTH] + mm] = mo[mm, MO_LENGTH]
            tr[ts, tcol[TC_VELOCITY] + mm] = mo[mm, MO_VELOCITY]
            tr[ts, tcol[TC_FORCE] + mm] = mo[mm, MO_FORCE]
        for u in range(n_mu):
            tr[ts, tcol[TC_QC] + u] = ms[MS_QC, u]
            tr[ts, tcol[TC_C0] + u] = ms[MS_C0, u]
            tr[ts, tcol[TC_TSEC] + u] = ms[MS_TSEC, u]
            tr[ts, tcol[TC_PULSES] + u] = pulses[u]
        for j in range(sens.shape[0]):
            tr[ts, tcol[TC_AFFERENTS] + j] = sens[j]
    return True


@law_inline
def _lane_outputs(q, n_ep, n_steps, n_mu, dt, ep, st, out):
    """Write pair ``q``'s metrics (the per-pair kernel's final formulas)."""
    k = q // n_ep
    e = q % n_ep
    fa, ia = st.facc[q], st.iacc[q]
    scal = out.scal
    over = fa[F_OVER]
    if fa[F_SEG_OVER] > over:
        over = fa[F_SEG_OVER]
    if ia[I_BAD] != 0:
        _diverged_metrics(scal, k, e, n_steps, dt)
        out.diverged[k, e] = True
        return
    n_err = ia[I_ERR]
    n_withdraw = ia[I_WITHDRAW]
    scal[k, e, M_ERR] = math.sqrt(fa[F_ERR2] / n_err) if n_err > 0 else 0.0
    if ep.has_fref:
        n_ferr = ia[I_FERR]
        scal[k, e, M_ERR] = math.sqrt(fa[F_FERR2] / n_ferr) if n_ferr > 0 else 0.0
    scal[k, e, M_OVER] = over
    norm = 1.0 / (n_mu * n_steps) if n_mu > 0 else 0.0
    scal[k, e, M_DESENS] = fa[F_DESENS] * norm
    scal[k, e, M_PAIN] = fa[F_PAIN] / n_steps
    scal[k, e, M_EFFORT] = ia[I_PULSES] * norm
    scal[k, e, M_CONTACT] = ia[I_CONTACT] * dt
    scal[k, e, M_WITHDRAW] = fa[F_WITHDRAW] / n_withdraw if n_withdraw > 0 else 0.0
    scal[k, e, M_LIMIT] = ia[I_LIMIT] / n_steps
    f_cv = 0.0
    f_den = fa[F_MU1] + fa[F_MU2]
    if n_err > 0 and f_den != 0.0:
        f_cv = (math.sqrt(fa[F_M21] / n_err) + math.sqrt(fa[F_M22] / n_err)) / f_den
    scal[k, e, M_FORCE_CV] = f_cv
    c0_total = fa[F_C0_TOTAL]
    scal[k, e, M_EFFORT_ENERGY] = fa[F_ENERGY] / (c0_total * n_steps) if c0_total > 0.0 else 0.0
    cost_total = fa[F_COST_TOTAL]
    scal[k, e, M_EFFORT_METABOLIC] = (fa[F_METAB] / (cost_total * n_steps)
                                      if cost_total > 0.0 else 0.0)
    out.diverged[k, e] = False
