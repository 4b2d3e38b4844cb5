"""The fused closed-loop kernel: a population of spiking networks driving the plant.

For every (individual, episode) pair (a ``prange`` over the flattened pairs,
``q = individual * n_episodes + episode``), each plant step of ``dt`` seconds:

1. the command neurons' rates from the target angle
   (:func:`genomes.encoders.command_rates`) and the plant's afferent drive of
   the previous step (``sens``) -> encoder increments;
2. ``substeps`` network sub-steps (:func:`genomes.network.network_substep`);
   a motoneuron that fires at least once sets its motor unit's pulse (seed IV.C);
3. :func:`plant.step.plant_step` with those pulses and the step's external torque;
4. divergence test and metric accumulation.

The state of every pair lives in rows of arrays allocated once in Python
(:func:`run_closed_loop`); the kernel allocates nothing per step, does no I/O
and draws no random numbers from a generator: encoder noise, if any, is pre-drawn per
pair, and motoneuron noise (``genomes.mn_noise``) is a pure function of (key, episode,
sub-step, motoneuron), evaluated where it is added.

Metrics per pair (the state after step ``k``, i.e. at ``t = (k + 1) dt``, is
compared with ``target[k]``):

- ``error_rms`` [rad]: RMS of ``theta - target`` over steps ``k >= settle``.
  For a force task (``force_ref`` given: the ``levels`` task), instead the RMS of
  the relative force error ``(F_1 - F_ref) / F_norm`` of muscle 1 (seed (41), the
  trace's ``force`` column) over the steps ``k`` with ``F_ref[k] > 0`` (the task
  sets 0 where a step is not scored), in step order [-]; 0 when no step counts.
  ``F_norm`` is ``force_norm`` (a cyclic level's mean force) or, by default,
  ``F_ref`` itself.
  The steps of every level counted alike, each level weighs the same however
  small its force (Senn et al. 1997: precision is error relative to the force).
- ``overshoot`` [rad]: the target is cut into segments at step 0 and at every
  jump larger than :data:`OVERSHOOT_JUMP_RAD`; in each segment the approach
  direction is ``sign(target - theta)`` at its start, and the overshoot is the
  largest excursion past the target in that direction (>= 0); the maximum over
  segments.  A segment that starts on target (track) contributes 0.
- ``spikes_per_mu`` ``(n_mu,)``: motoneuron spikes (all sub-steps) per unit.
- ``desens`` [-]: ``sum_{k,u} (1 - C0/C0_nominal) / (n_mu n_steps)``, in [0, 1].
- ``pain`` [-]: mean over steps of ``min(1, (noci_pi + noci_0) / rate_max)``.
- ``effort`` [-]: mean motor-unit pulses per unit-step (fraction of
  (unit, step) pairs with p = 1), in [0, 1].
- ``effort_energy`` [-]: the pulses weighted by their unit's size,
  ``sum_{k,u} p_u(k) C0_nom,u / (n_steps sum_u C0_nom,u)``, in [0, 1]: each
  pulse costs in proportion to its unit's nominal C0 (a stand-in for the
  metabolic cost of a twitch, which scales with the unit's size), normalised
  so that every unit pulsing every step gives 1, as in ``effort``; a
  controller using every unit equally scores the same in both.  Accumulated as
  a float sum in step order, units in index order within a step.
- ``effort_metabolic`` [-]: the pulses weighted by their unit's metabolic
  cost, ``sum_{k,u} p_u(k) w_u / (n_steps sum_u w_u)`` with
  ``w_u = C0_nom,u h_type(u)`` (the plant's ``PMU_COST`` row: size times the
  type's activation-maintenance heat rate, Umberger, Gerritsen & Martin 2003;
  ``plant.PlantParams.metabolic_rate_*``), in [0, 1]: per unit of force an S
  pulse costs less than an FF pulse.  Summed like ``effort_energy``.
- ``contact`` [s]: time with obstacle contact force > 0.
- ``withdrawal`` [rad]: mean over the steps from the first contact to the end
  of the distance from the obstacle on its free side (negative while pressed
  into it); 0 when the limb never touches it.
- ``limit`` [-]: fraction of steps where the plant's hard range limit acted.
- ``force_cv`` [-]: steadiness, the force variability of the two muscles over
  the post-settle window (steps ``k >= settle``, the window of ``error_rms``):
  ``(sd_1 + sd_2) / (mean_1 + mean_2)``, with ``mean_m`` and ``sd_m`` the mean
  and the population s.d. (``ddof = 0``) of muscle ``m``'s force ``F_m`` [N]
  (seed (41), passive tension included; the trace's ``force`` column) over the
  window.  That is the mean-weighted average of the two muscles' CVs
  ``sd_m / mean_m``: the muscle carrying the load dominates, and an idle
  muscle's small s.d. over a small mean cannot blow the figure up.  Senn,
  Wyler, Clamann et al. (1997, Biol Cybern 76:11-22) measure a motor pool's
  precision as the force error relative to the force produced; the force s.d.
  over its mean is that relative error for a hold.  0 when the window is empty
  or both means are 0 (then every force in it is 0).  Accumulated with
  Welford's update per muscle in step order (``n += 1; d = F - mu;
  mu += d / n; M2 += d * (F - mu)``, ``sd = sqrt(M2 / n)``): one pass, exact
  0 for a constant force, and a fixed summation order (bit-reproducible).
- ``diverged`` (bool): theta or omega not finite, ``|omega| >`` :data:`OMEGA_MAX`,
  theta outside ``[0, pi]`` by more than :data:`RANGE_TOL` (beyond the plant's
  hard limit), a non-finite afferent drive, or a non-finite membrane potential
  or synaptic current.  The pair stops
  integrating and gets the worst score: error_rms = overshoot = pi,
  desens = pain = effort = effort_energy = effort_metabolic = limit = force_cv = 1, contact = the episode length,
  withdrawal = -pi (spike counts up to the divergence are kept).  No NaN ever
  reaches the outputs.

With ``record`` the kernel also writes one row per pair of a per-step trace
(columns named by :func:`trace_columns`); that build is the same function, so
metrics of a recorded run are bit-identical to an unrecorded one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from plant.jit import parallel_and_serial  # first: the numba cache folder keyed by the code version
from genomes.encoders import command_rates, encoder_increments
from genomes.mn_noise import no_mn_noise, noise_bias, noise_start
from genomes.network import network_reset, network_substep
from plant.layout import (
    JS_CONTACT_F, JS_LIMIT, JS_OMEGA, JS_THETA, JS_TORQUE_EXT, MO_FORCE, MO_LENGTH, MO_VELOCITY,
    MS_C0, MS_QC, MS_TSEC, N_SENS, NJS, NMO, NMS, PJ_DT, PJ_OBS_ANGLE, PJ_OBS_DIR, PJ_OBS_ON,
    PJ_RATE_MAX, PMU_C0_NOM, PMU_COST, S_NOC_0, S_NOC_PI,
)
from plant.step import plant_init, plant_step

__all__ = [
    "OMEGA_MAX", "OVERSHOOT_JUMP_RAD", "METRIC_NAMES", "TRACE_SCALARS",
    "trace_columns", "run_closed_loop", "force_ref_array",
]

#: |omega| above this [rad/s] counts as divergence (the limb's natural speeds are < 100 rad/s).
OMEGA_MAX = 1.0e4
#: theta outside [-RANGE_TOL, pi + RANGE_TOL] [rad] is a range violation beyond the hard limit.
RANGE_TOL = 1.0e-9
#: A target change larger than this [rad] between two steps starts a new overshoot segment.
OVERSHOOT_JUMP_RAD = 0.05

#: Scalar metrics (each ``(n_pop, n_episodes)`` float64), in the order of the kernel's ``scal`` columns.
METRIC_NAMES = ("error_rms", "overshoot", "desens", "pain", "effort", "contact", "withdrawal", "limit",
                "force_cv", "effort_energy", "effort_metabolic")
(M_ERR, M_OVER, M_DESENS, M_PAIN, M_EFFORT, M_CONTACT, M_WITHDRAW, M_LIMIT, M_FORCE_CV,
 M_EFFORT_ENERGY, M_EFFORT_METABOLIC) = range(11)
N_METRICS = 11

#: Per-step scalar trace columns (the first columns of a trace row).
TRACE_SCALARS = ("theta", "omega", "target", "contact_force", "ext_torque", "limit")


def trace_columns(n_mu: int, n_in: int) -> dict[str, slice]:
    """Column slices of a trace row ``(n_steps, n_cols)``.

    Scalars (units): ``theta`` [rad], ``omega`` [rad/s], ``target`` [rad],
    ``contact_force`` [N], ``ext_torque`` [N m], ``limit`` [0/1]; then
    ``length``, ``velocity``, ``force`` ``(2,)`` [m, m/s, N]; per unit ``q_c``,
    ``c0``, ``t_sec`` ``(n_mu,)`` [gf]; ``pulses`` ``(n_mu,)`` [0/1];
    ``mn_spikes`` ``(n_mu,)`` motoneuron spikes in the step; ``in_spikes``
    ``(n_in,)`` input-neuron (sensory then command) spikes in the step;
    ``afferents`` ``(N_SENS,)`` the plant's afferent drive after the step [Hz].
    """
    cols: dict[str, slice] = {}
    c = 0
    for name in TRACE_SCALARS:
        cols[name] = slice(c, c + 1)
        c += 1
    for name, n in (("length", 2), ("velocity", 2), ("force", 2), ("q_c", n_mu), ("c0", n_mu),
                    ("t_sec", n_mu), ("pulses", n_mu), ("mn_spikes", n_mu), ("in_spikes", n_in),
                    ("afferents", N_SENS)):
        cols[name] = slice(c, c + n)
        c += n
    return cols


@njit(cache=True, error_model="numpy")
def _finite_net(v, i_e, i_i):
    """True when every membrane potential and synaptic current is finite."""
    for i in range(v.shape[0]):
        if not (math.isfinite(v[i]) and math.isfinite(i_e[i]) and math.isfinite(i_i[i])):
            return False
    return True


@njit(cache=True, error_model="numpy")
def _diverged_metrics(scal, k, e, n_steps, dt):
    """The metrics of a diverged episode ``(k, e)`` of ``scal (n_pop, n_ep, N_METRICS)``:
    each term at its worst (error and overshoot pi [rad], the contact the whole episode
    ``n_steps * dt`` [s], the rest 1 or -pi).  Shared by both kernels (``lane_step``)."""
    scal[k, e, M_ERR] = math.pi
    scal[k, e, M_OVER] = math.pi
    scal[k, e, M_DESENS] = 1.0
    scal[k, e, M_PAIN] = 1.0
    scal[k, e, M_EFFORT] = 1.0
    scal[k, e, M_CONTACT] = n_steps * dt
    scal[k, e, M_WITHDRAW] = -math.pi
    scal[k, e, M_LIMIT] = 1.0
    scal[k, e, M_FORCE_CV] = 1.0
    scal[k, e, M_EFFORT_ENERGY] = 1.0
    scal[k, e, M_EFFORT_METABOLIC] = 1.0


@njit(cache=True, error_model="numpy")
def _run_pair(q, n_ep, pj, pmu, pm, theta0, omega0, target, ext, settle,
              noise, has_noise, fref, has_fref, substeps, dt_n,
              w, delay, decay_m, bias_term, prop_e, prop_i, theta_n,
              decay_e, decay_i, v_reset, n_ref, mn0,
              cmd_centers, cmd_width, cmd_rate_max, cmd_rate_base,
              js_a, ms_a, mo_a, sens_a, pulses_a,
              phase_a, v_a, ie_a, ii_a, refr_a, ring_e_a, ring_i_a, spk_a, inc_a, cmd_a,
              scal, spikes_mu, diverged, record, trace, nz):
    """Simulate pair ``q`` (individual ``q // n_ep``, episode ``q % n_ep``) to its end."""
    k = q // n_ep
    e = q % n_ep
    n_steps = target.shape[1]
    n_mu = pmu.shape[1]
    n_in = inc_a.shape[1]
    n_sens = sens_a.shape[1]
    dt = pj[PJ_DT]
    rate_max = pj[PJ_RATE_MAX]
    obs_on = pj[PJ_OBS_ON] != 0.0
    obs_angle = pj[PJ_OBS_ANGLE]
    obs_dir = pj[PJ_OBS_DIR]
    # row views, hoisted
    wk, dk = w[k], delay[k]
    dmk, btk, pek, pik, thk = decay_m[k], bias_term[k], prop_e[k], prop_i[k], theta_n[k]
    js, ms, mo, sens, pulses = js_a[q], ms_a[q], mo_a[q], sens_a[q], pulses_a[q]
    phase, v, i_e, i_i, refr = phase_a[q], v_a[q], ie_a[q], ii_a[q], refr_a[q]
    ring_e, ring_i, spk, inc, cmd = ring_e_a[q], ring_i_a[q], spk_a[q], inc_a[q], cmd_a[q]
    smu = spikes_mu[k, e]
    tgt_e = target[e]
    ext_e = ext[e]
    fref_e = fref[e] if has_fref else fref[0]
    tr = trace[q] if record else trace[0]
    # motoneuron noise (genomes.mn_noise): the sub-step's bias_term + noise in a scratch row
    n_inter = v.shape[0] - n_mu
    btx = nz.bte[q] if nz.on else btk
    if nz.on:
        btx[:] = btk
        noise_start(q, e, nz)

    plant_init(pj, pmu, pm, theta0[e], omega0[e], js, ms, mo, sens)
    network_reset(phase, v, i_e, i_i, refr, ring_e, ring_i, spk, v_reset)
    for m in range(n_mu):
        smu[m] = 0

    err2 = 0.0
    n_err = 0
    over = 0.0
    seg_over = 0.0
    seg_dir = 0.0
    desens = 0.0
    pain = 0.0
    n_pulses = 0
    n_contact = 0
    n_limit = 0
    touched = False
    withdraw_sum = 0.0
    n_withdraw = 0
    # force_cv: Welford accumulators of each muscle's force over steps >= settle
    f_mu1 = 0.0
    f_m21 = 0.0
    f_mu2 = 0.0
    f_m22 = 0.0
    # force tasks (levels): relative error of muscle 1's force where the reference is > 0
    ferr2 = 0.0
    n_ferr = 0
    # effort_energy: pulses weighted by nominal C0, normalised by sum_u C0_nom
    energy = 0.0
    c0_total = 0.0
    for u in range(n_mu):
        c0_total += pmu[PMU_C0_NOM, u]
    # effort_metabolic: pulses weighted by PMU_COST, normalised by sum_u cost
    metab = 0.0
    cost_total = 0.0
    for u in range(n_mu):
        cost_total += pmu[PMU_COST, u]
    bad = False
    t_sub = 0
    prev_tgt = 0.0
    base_mn = 12 + 4 * n_mu  # trace columns of mn_spikes, in_spikes, afferents (trace_columns)
    base_in = base_mn + n_mu
    base_af = base_in + n_in
    for step in range(n_steps):
        tg = tgt_e[step]
        th_start = js[JS_THETA]
        # overshoot segments
        if step == 0 or abs(tg - prev_tgt) > OVERSHOOT_JUMP_RAD:
            if seg_over > over:
                over = seg_over
            seg_over = 0.0
            d = tg - th_start
            seg_dir = 1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0)
        prev_tgt = tg
        # encoders
        command_rates(tg, cmd_centers, cmd_width, cmd_rate_max, cmd_rate_base, cmd)
        if has_noise:
            encoder_increments(sens, cmd, dt_n, noise[q, step], inc)
        else:
            encoder_increments(sens, cmd, dt_n, noise[0, 0], inc)
        for m in range(n_mu):
            pulses[m] = 0
        # network sub-steps
        if record:
            for m in range(n_mu):
                tr[step, base_mn + m] = 0.0
            for j in range(n_in):
                tr[step, base_in + j] = 0.0
        for s in range(substeps):
            if nz.on:
                noise_bias(t_sub, q, k, e, nz, btk, n_inter, btx)
            network_substep(t_sub, inc, phase, v, i_e, i_i, refr, ring_e, ring_i, spk,
                            wk, dk, dmk, btx, pek, pik, thk,
                            decay_e, decay_i, v_reset, n_ref)
            for m in range(n_mu):
                if spk[mn0 + m] != 0:
                    pulses[m] = 1  # seed IV.C: any spike in the step sets p(t) = 1
                    smu[m] += 1
            if record:
                for m in range(n_mu):
                    tr[step, base_mn + m] += spk[mn0 + m]
                for j in range(n_in):
                    tr[step, base_in + j] += spk[j]
            t_sub += 1
        if not _finite_net(v, i_e, i_i):
            bad = True
            break
        # plant
        plant_step(pj, pmu, pm, js, ms, mo, sens, pulses, ext_e[step])
        th = js[JS_THETA]
        om = js[JS_OMEGA]
        if (not (math.isfinite(th) and math.isfinite(om)) or abs(om) > OMEGA_MAX
                or th < -RANGE_TOL or th > math.pi + RANGE_TOL):
            bad = True
            break
        for j in range(n_sens):
            if not math.isfinite(sens[j]):
                bad = True
        if bad:
            break
        # metrics
        dth = th - tg
        if step >= settle:
            err2 += dth * dth
            n_err += 1
            f1 = mo[0, MO_FORCE]
            d1 = f1 - f_mu1
            f_mu1 += d1 / n_err
            f_m21 += d1 * (f1 - f_mu1)
            f2 = mo[1, MO_FORCE]
            d2 = f2 - f_mu2
            f_mu2 += d2 / n_err
            f_m22 += d2 * (f2 - f_mu2)
        if has_fref:
            fr = fref_e[0, step]
            if fr > 0.0:
                rel = (mo[0, MO_FORCE] - fr) / fref_e[1, step]
                ferr2 += rel * rel
                n_ferr += 1
        x = seg_dir * dth
        if x > seg_over:
            seg_over = x
        for u in range(n_mu):
            c0n = pmu[PMU_C0_NOM, u]
            if c0n > 0.0:
                desens += 1.0 - ms[MS_C0, u] / c0n
            n_pulses += pulses[u]
            if pulses[u] != 0:
                energy += c0n
                metab += pmu[PMU_COST, u]
        if rate_max > 0.0:
            pn = (sens[S_NOC_PI] + sens[S_NOC_0]) / rate_max
            pain += pn if pn < 1.0 else 1.0
        if js[JS_CONTACT_F] > 0.0:
            n_contact += 1
            touched = True
        if js[JS_LIMIT] != 0.0:
            n_limit += 1
        if touched and obs_on:
            withdraw_sum += -obs_dir * (th - obs_angle)
            n_withdraw += 1
        if record:
            tr[step, 0] = th
            tr[step, 1] = om
            tr[step, 2] = tg
            tr[step, 3] = js[JS_CONTACT_F]
            tr[step, 4] = js[JS_TORQUE_EXT]
            tr[step, 5] = js[JS_LIMIT]
            for mm in range(2):
                tr[step, 6 + mm] = mo[mm, MO_LENGTH]
                tr[step, 8 + mm] = mo[mm, MO_VELOCITY]
                tr[step, 10 + mm] = mo[mm, MO_FORCE]
            for u in range(n_mu):
                tr[step, 12 + u] = ms[MS_QC, u]
                tr[step, 12 + n_mu + u] = ms[MS_C0, u]
                tr[step, 12 + 2 * n_mu + u] = ms[MS_TSEC, u]
                tr[step, 12 + 3 * n_mu + u] = pulses[u]
            for j in range(n_sens):
                tr[step, base_af + j] = sens[j]
    if seg_over > over:
        over = seg_over
    if bad:
        _diverged_metrics(scal, k, e, n_steps, dt)
        diverged[k, e] = True
        return
    scal[k, e, M_ERR] = math.sqrt(err2 / n_err) if n_err > 0 else 0.0
    if has_fref:
        scal[k, e, M_ERR] = math.sqrt(ferr2 / n_ferr) if n_ferr > 0 else 0.0
    scal[k, e, M_OVER] = over
    norm = 1.0 / (n_mu * n_steps) if n_mu > 0 else 0.0
    scal[k, e, M_DESENS] = desens * norm
    scal[k, e, M_PAIN] = pain / n_steps
    scal[k, e, M_EFFORT] = n_pulses * norm
    scal[k, e, M_CONTACT] = n_contact * dt
    scal[k, e, M_WITHDRAW] = withdraw_sum / n_withdraw if n_withdraw > 0 else 0.0
    scal[k, e, M_LIMIT] = n_limit / n_steps
    f_cv = 0.0
    f_den = f_mu1 + f_mu2
    if n_err > 0 and f_den != 0.0:
        f_cv = (math.sqrt(f_m21 / n_err) + math.sqrt(f_m22 / n_err)) / f_den
    scal[k, e, M_FORCE_CV] = f_cv
    scal[k, e, M_EFFORT_ENERGY] = energy / (c0_total * n_steps) if c0_total > 0.0 else 0.0
    scal[k, e, M_EFFORT_METABOLIC] = metab / (cost_total * n_steps) if cost_total > 0.0 else 0.0
    diverged[k, e] = False


def _closed_loop_impl(pj, pmu, pm, theta0, omega0, target, ext, settle,
                      noise, has_noise, fref, has_fref, substeps, dt_n,
                      w, delay, decay_m, bias_term, prop_e, prop_i, theta_n,
                      decay_e, decay_i, v_reset, n_ref, mn0,
                      cmd_centers, cmd_width, cmd_rate_max, cmd_rate_base,
                      js_a, ms_a, mo_a, sens_a, pulses_a,
                      phase_a, v_a, ie_a, ii_a, refr_a, ring_e_a, ring_i_a, spk_a, inc_a, cmd_a,
                      scal, spikes_mu, diverged, record, trace, nz):
    """``prange`` over the flattened (individual, episode) pairs; see :func:`_run_pair`."""
    n_ep = target.shape[0]
    n_pairs = w.shape[0] * n_ep
    for q in prange(n_pairs):
        _run_pair(q, n_ep, pj, pmu, pm, theta0, omega0, target, ext, settle,
                  noise, has_noise, fref, has_fref, substeps, dt_n,
                  w, delay, decay_m, bias_term, prop_e, prop_i, theta_n,
                  decay_e, decay_i, v_reset, n_ref, mn0,
                  cmd_centers, cmd_width, cmd_rate_max, cmd_rate_base,
                  js_a, ms_a, mo_a, sens_a, pulses_a,
                  phase_a, v_a, ie_a, ii_a, refr_a, ring_e_a, ring_i_a, spk_a, inc_a, cmd_a,
                  scal, spikes_mu, diverged, record, trace, nz)


# the parallel build and the serial one (tests compare the two), both cached
_closed_loop_kernel, _closed_loop_kernel_serial = parallel_and_serial(_closed_loop_impl)


def _c(a, dtype):
    return np.ascontiguousarray(a, dtype=dtype)


def force_ref_array(force_ref, n_ep: int, n_steps: int, force_norm=None):
    """``(array, has_fref)`` for the kernels: ``(n_ep, 2, n_steps)`` [N], plane 0 the
    reference ``force_ref`` ``(n_ep, n_steps)``, plane 1 the relative error's normaliser
    ``force_norm`` ``(n_ep, n_steps)`` (None: ``force_ref`` again, the same values, so the
    error is bit for bit ``(F - F_ref) / F_ref``), checked and contiguous; or a
    ``(1, 2, 1)`` zero placeholder and False when ``force_ref`` is None."""
    if force_ref is None:
        if force_norm is not None:
            raise ValueError("force_norm: given without force_ref")
        return np.zeros((1, 2, 1)), False
    a = _c(force_ref, np.float64)
    if a.shape != (n_ep, n_steps):
        raise ValueError(f"force_ref has shape {a.shape}, expected {(n_ep, n_steps)}")
    if not np.all(np.isfinite(a)):
        raise ValueError("force_ref: expected finite values [N] (<= 0: step not counted)")
    b = a if force_norm is None else _c(force_norm, np.float64)
    if b.shape != (n_ep, n_steps):
        raise ValueError(f"force_norm has shape {b.shape}, expected {(n_ep, n_steps)}")
    if not np.all(b[a > 0.0] > 0.0) or not np.all(np.isfinite(b)):
        raise ValueError("force_norm: expected finite values [N], > 0 wherever force_ref is > 0")
    return np.ascontiguousarray(np.stack([a, b], axis=1)), True


def _check_mn_noise(mn_noise, net, n_pairs):
    """``mn_noise`` checked against ``net`` and ``n_pairs`` (None: the off bundle)."""
    if mn_noise is None or not mn_noise.on:
        return no_mn_noise(net.n_post)
    if (mn_noise.bte.shape != (n_pairs, net.n_post) or mn_noise.mn_gain.shape != (net.n_pop, net.n_mu)
            or mn_noise.state.shape[0] != n_pairs):
        raise ValueError(f"mn_noise was built for other shapes (bte {mn_noise.bte.shape}, gains "
                         f"{mn_noise.mn_gain.shape}); expected {(n_pairs, net.n_post)} and "
                         f"{(net.n_pop, net.n_mu)}")
    return mn_noise


def run_closed_loop(net, pj, pmu, pm, theta0, omega0, target, ext_torque, settle_steps,
                    noise=None, *, record=False, parallel=True, force_ref=None, mn_noise=None,
                    force_norm=None):
    """Run every network of ``net`` on every episode against the plant.

    Parameters
    ----------
    net : ``genomes.NetworkArrays`` of ``n_pop`` networks; ``net.n_mu`` must
        equal the plant's ``pmu.shape[1]``.
    pj, pmu, pm : plant kernel arrays (``PlantParams.kernel_arrays()``).
    theta0, omega0 : ``(n_ep,)`` start angle [rad] / velocity [rad/s].
    target, ext_torque : ``(n_ep, n_steps)`` target angle [rad] / external torque [N m].
    settle_steps : first step in the error-RMS window.
    noise : optional ``(n_pop * n_ep, n_steps, n_in)`` relative encoder noise,
        row ``individual * n_ep + episode``.
    record : also return the per-step trace ``(n_pop * n_ep, n_steps, n_cols)``
        (columns: :func:`trace_columns`).
    parallel : the ``prange`` build (default) or the serial one; both give the same bits.
    force_ref : optional ``(n_ep, n_steps)`` muscle-1 force reference [N] of a force task
        (``levels``); then ``error_rms`` is the relative force error over the steps whose
        reference is > 0 (module docstring).  None (the default): the angle error.
    force_norm : optional ``(n_ep, n_steps)`` normaliser of that relative error [N], > 0
        where ``force_ref`` is (the cyclic ``levels`` task's mean level force); None:
        ``force_ref`` itself.
    mn_noise : optional ``genomes.mn_noise.MnNoise`` for ``n_pop * n_ep`` pairs
        (:func:`genomes.mn_noise.make_mn_noise`); None: no motoneuron noise.

    Returns
    -------
    ``(scalars, spikes_per_mu, diverged, trace)``: ``scalars`` a dict of
    ``(n_pop, n_ep)`` float64 arrays named :data:`METRIC_NAMES`;
    ``spikes_per_mu`` ``(n_pop, n_ep, n_mu)`` int64; ``diverged``
    ``(n_pop, n_ep)`` bool; ``trace`` or ``None``.
    """
    pj, pmu, pm = _c(pj, np.float64), _c(pmu, np.float64), _c(pm, np.float64)
    theta0, omega0 = _c(theta0, np.float64), _c(omega0, np.float64)
    target, ext = _c(target, np.float64), _c(ext_torque, np.float64)
    n_ep, n_steps = target.shape
    if theta0.shape != (n_ep,) or omega0.shape != (n_ep,) or ext.shape != target.shape:
        raise ValueError("theta0, omega0 must be (n_ep,) and ext_torque (n_ep, n_steps) like target")
    n_pop, n_mu, n_in = net.n_pop, pmu.shape[1], net.n_in
    if net.n_mu != n_mu:
        raise ValueError(f"network has {net.n_mu} motoneurons but the plant has {n_mu} motor units")
    if net.n_sens != N_SENS:
        raise ValueError(f"network has {net.n_sens} sensory neurons, the plant gives {N_SENS}")
    n_pairs = n_pop * n_ep
    if noise is None:
        noise_a, has_noise = np.zeros((1, 1, n_in)), False
    else:
        noise_a = _c(noise, np.float64)
        if noise_a.shape != (n_pairs, n_steps, n_in):
            raise ValueError(f"noise has shape {noise_a.shape}, expected {(n_pairs, n_steps, n_in)}")
        has_noise = True
    fref_a, has_fref = force_ref_array(force_ref, n_ep, n_steps, force_norm)
    # per-pair state rows, allocated once
    L = net.ring_len
    n_post = net.n_post
    js = np.zeros((n_pairs, NJS))
    ms = np.zeros((n_pairs, NMS, n_mu))
    mo = np.zeros((n_pairs, 2, NMO))
    sens = np.zeros((n_pairs, N_SENS))
    pulses = np.zeros((n_pairs, n_mu), dtype=np.uint8)
    phase = np.zeros((n_pairs, n_in))
    v = np.zeros((n_pairs, n_post))
    i_e = np.zeros((n_pairs, n_post))
    i_i = np.zeros((n_pairs, n_post))
    refr = np.zeros((n_pairs, n_post), dtype=np.int32)
    ring_e = np.zeros((n_pairs, n_post, L))
    ring_i = np.zeros((n_pairs, n_post, L))
    spk = np.zeros((n_pairs, net.n_neurons), dtype=np.uint8)
    inc = np.zeros((n_pairs, n_in))
    cmd = np.zeros((n_pairs, net.n_cmd))
    scal = np.zeros((n_pop, n_ep, N_METRICS))
    spikes_mu = np.zeros((n_pop, n_ep, n_mu), dtype=np.int64)
    diverged = np.zeros((n_pop, n_ep), dtype=np.bool_)
    n_cols = trace_columns(n_mu, n_in)["afferents"].stop
    trace = np.zeros((n_pairs if record else 1, n_steps if record else 1, n_cols))
    # unpack the NamedTuple into locals (numba 0.68 parallel trap)
    w, delay = _c(net.w, np.float64), _c(net.delay, np.int32)
    decay_m, bias_term = _c(net.decay_m, np.float64), _c(net.bias_term, np.float64)
    prop_e, prop_i, theta_n = _c(net.prop_e, np.float64), _c(net.prop_i, np.float64), _c(net.theta, np.float64)
    cmd_centers = _c(net.cmd_centers, np.float64)
    nz = _check_mn_noise(mn_noise, net, n_pairs)
    kernel = _closed_loop_kernel if parallel else _closed_loop_kernel_serial
    kernel(pj, pmu, pm, theta0, omega0, target, ext, int(settle_steps),
           noise_a, has_noise, fref_a, has_fref, int(net.substeps), float(net.dt_n),
           w, delay, decay_m, bias_term, prop_e, prop_i, theta_n,
           float(net.decay_e), float(net.decay_i), float(net.v_reset), int(net.n_ref),
           int(net.mn0), cmd_centers, float(net.cmd_width), float(net.cmd_rate_max),
           float(net.cmd_rate_base),
           js, ms, mo, sens, pulses, phase, v, i_e, i_i, refr, ring_e, ring_i, spk, inc, cmd,
           scal, spikes_mu, diverged, bool(record), trace, nz)
    scalars = {name: np.ascontiguousarray(scal[:, :, i]) for i, name in enumerate(METRIC_NAMES)}
    return scalars, spikes_mu, diverged, (trace if record else None)
