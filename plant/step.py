"""The plant's per-step update: muscles (seed IV) then mechanics (seed V).

Seed: ``shared/seed/000_13617814f67c44b2.txt``.  ``plant_step`` is the
``@njit`` function every kernel calls (``plant.simulate`` and the fused
closed-loop kernel in ``neuroevo``); array layouts are in ``plant.layout``.

One step from t - dt to t, in the seed's order:

1. geometry at theta_0 = theta(t - dt): l(t - dt) for both muscles (3a)-(3d);
2. per motor unit: desensitization (39)-(40b), Q_C (38), the CE/SEC/damper
   update (32)-(37) at l(t - dt), and dT_SEC/dl;
3. muscle forces (30), (31), (41) with the PEC (16);
4. D(theta_0) (42) and D'(theta_0) (46)-(55) (or a finite difference);
5. the exact linearised step (45a)-(45c), then the hard range limits;
6. afferent drives at the new state.
"""

import math

from plant.jit import law, law_inline

from plant.geometry import geometry
from plant.layout import (
    JS_CONTACT_F, JS_DPRIME, JS_LIMIT, JS_OMEGA, JS_STEP, JS_THETA, JS_TORQUE_EXT,
    JS_TS, JS_SPHI, JS_CPHI, JS_SPSI, JS_CPSI, JS_L1, JS_L2, JS_DL1, JS_DL2, JS_DPHI,
    JS_DPSI, JS_STH, JS_CTH, MO_DFDL, MO_FORCE, MO_LENGTH, MO_VELOCITY, MS_C0, MS_P_PREV, MS_QC,
    MS_DTSEC, MS_REGION, MS_TSEC, MS_X1, MS_X1DOT, MS_Y, MS_ZETA, NJS, PJ_BS, PJ_CHI, PJ_DPRIME_FD, PJ_DT, PJ_FD_H,
    PJ_FMULT, PJ_G, PJ_GF_TO_N, PJ_IJ, PJ_KS, PJ_L1, PJ_L2, PJ_L3, PJ_LCOM,
    PJ_MASS, PJ_OBS_ANGLE, PJ_OBS_ARM, PJ_OBS_B, PJ_OBS_DIR, PJ_OBS_K, PJ_OBS_ON,
    PJ_RHO1, PJ_RHO3, PJ_STOP0, PM_ALPHA, PM_KPEC0, PM_L0, PMU_A, PMU_ALPHA_S,
    PMU_B, PMU_C0_NOM, PMU_DESENS_EPS, PMU_KSEC0, PMU_L0, PMU_MUSCLE, PMU_QDECAY, REGION_INACTIVE,
)
from plant.mechanics import (
    joint_spring_torque, linear_step, obstacle_torque, weight_torque,
    zero_stop_torque,
)
from plant.muscle import (
    contractile_force, desens_first_block, desens_second_block,
    motor_unit_update, motor_unit_update_inline, pec_tension, tension_length,
)
from plant.sensors import afferents

PI = math.pi
M_TO_CM = 100.0


@law
def net_torque(pj, theta, omega, F1, F2, sphi, spsi, sth, ext_torque):
    """Net counterclockwise torque on the limb [N m] and its parts.

    ``sphi``, ``spsi``, ``sth``: sin(phi), sin(psi), sin(theta) at ``theta``.

    Returns ``(T_L, T_s, T_stop, T_obstacle, dT_s, dT_stop, dT_obstacle,
    f_contact)``: (5) plus the additions (zero stop, obstacle, external torque).
    """
    Tw, _ = weight_torque(sth, 0.0, pj[PJ_MASS], pj[PJ_G], pj[PJ_LCOM])  # seed (4c)
    T1 = pj[PJ_L1] * F1 * sphi  # seed (4a), clockwise
    T2 = pj[PJ_L3] * F2 * spsi  # seed (4b), counterclockwise
    Ts, dTs = joint_spring_torque(theta, omega, pj[PJ_KS], pj[PJ_BS], pj[PJ_CHI])  # seed (1)
    Tz, dTz = zero_stop_torque(theta, omega, pj[PJ_KS], pj[PJ_BS], pj[PJ_CHI], pj[PJ_STOP0])
    To, dTo, fc = obstacle_torque(theta, omega, pj[PJ_OBS_ON], pj[PJ_OBS_ANGLE],
                                  pj[PJ_OBS_DIR], pj[PJ_OBS_K], pj[PJ_OBS_B], pj[PJ_OBS_ARM])
    TL = Tw + T2 - T1 - Ts + Tz + To + ext_torque  # seed (5) + additions (docs/model.md)
    return TL, Ts, Tz, To, dTs, dTz, dTo, fc


@law
def _store_geometry(js, sphi, cphi, spsi, cpsi, l1, l2, dl1, dl2, dphi, dpsi, sth, cth):
    js[JS_SPHI] = sphi
    js[JS_CPHI] = cphi
    js[JS_SPSI] = spsi
    js[JS_CPSI] = cpsi
    js[JS_L1] = l1
    js[JS_L2] = l2
    js[JS_DL1] = dl1
    js[JS_DL2] = dl2
    js[JS_DPHI] = dphi
    js[JS_DPSI] = dpsi
    js[JS_STH] = sth
    js[JS_CTH] = cth


@law
def _muscle_force(pj, pm, m, l_cm, sum_tsec, sum_dtsec):
    """Muscle force F (41) [N] and dF/dl (48) [N/m] from the summed SEC terms."""
    Tp, dTp = pec_tension(l_cm, pm[m, PM_L0], pm[m, PM_KPEC0], pm[m, PM_ALPHA])  # seed (16), (49)
    scale = pj[PJ_FMULT] * pj[PJ_GF_TO_N]
    F = scale * (sum_tsec + Tp)  # seed (30), (41)
    dF = scale * M_TO_CM * (sum_dtsec + dTp)  # seed (48), per metre
    return F, dF


@law_inline
def _drive_values(pmu, ms, u, pulse, decimate):
    """Desensitization (39)-(40b) and Q_C (38) of unit ``u`` for this step.

    Reads the unit's state, stores nothing.  Returns ``(p, y, zeta, C0, Q_C)``
    with ``p`` the pulse as 0.0/1.0.  Branch-free (the decimated block is
    evaluated every step and kept on every 10th) so the unit loop vectorises.
    """
    p = 1.0 if pulse != 0 else 0.0
    y, z = desens_first_block(ms[MS_Y, u], ms[MS_P_PREV, u], pmu[PMU_DESENS_EPS, u])  # seed (39)
    zeta_d, c0_d = desens_second_block(ms[MS_ZETA, u], z, pmu[PMU_C0_NOM, u])  # seed (40a), (40b)
    zeta = zeta_d if decimate else ms[MS_ZETA, u]
    c0 = c0_d if decimate else ms[MS_C0, u]
    qc = contractile_force(ms[MS_QC, u], pmu[PMU_QDECAY, u], p, c0)  # seed (38)
    return p, y, zeta, c0, qc


@law_inline
def _store_drive(pmu, ms, u, pulses, decimate):
    """Store unit ``u``'s desensitization state and Q_C for this step (38)-(40b)."""
    p, y, zeta, c0, qc = _drive_values(pmu, ms, u, pulses[u], decimate)
    ms[MS_Y, u] = y
    ms[MS_ZETA, u] = zeta
    ms[MS_C0, u] = c0
    ms[MS_QC, u] = qc
    ms[MS_P_PREV, u] = p


@law_inline
def _store_unit_update(pmu, ms, u, dt, l1, A1, dA1, l2, A2, dA2):
    """Store unit ``u``'s CE/SEC/damper update (32)-(37) at l(t - dt)."""
    first = pmu[PMU_MUSCLE, u] == 0.0
    l = l1 if first else l2
    A = A1 if first else A2
    dA = dA1 if first else dA2
    T, dT, x1, x1dot, region, capped = motor_unit_update_inline(
        l, A, dA, ms[MS_QC, u], ms[MS_X1, u], ms[MS_X1DOT, u], pmu[PMU_KSEC0, u],
        pmu[PMU_ALPHA_S, u], pmu[PMU_A, u], pmu[PMU_B, u], dt, -1.0, 0.0)  # seed (32)-(37)
    ms[MS_X1, u] = x1
    ms[MS_X1DOT, u] = x1dot
    ms[MS_TSEC, u] = T
    ms[MS_DTSEC, u] = dT
    ms[MS_REGION, u] = region


@law
def _fd_unit_sums(pmu, ms, pulses, decimate, dt, l1, A1, dA1, l2, A2, dA2,
                  l1p, A1p, dA1p, l2p, A2p, dA2p, l1n, A1n, dA1n, l2n, A2n, dA2n):
    """Summed SEC tensions at theta_0 + h and theta_0 - h for the finite-difference D'.

    Each unit's branch and cap flag are those it takes at theta_0 this step
    (seed-notes item 18).  Runs on the state before the step's update.
    Returns ``(sum T_p muscle 1, muscle 2, sum T_n muscle 1, muscle 2)`` [gf].
    """
    sTp1 = 0.0
    sTp2 = 0.0
    sTn1 = 0.0
    sTn2 = 0.0
    for u in range(pmu.shape[1]):
        first = pmu[PMU_MUSCLE, u] == 0.0
        _, _, _, _, qc = _drive_values(pmu, ms, u, pulses[u], decimate)
        x1o = ms[MS_X1, u]
        x1do = ms[MS_X1DOT, u]
        K0 = pmu[PMU_KSEC0, u]
        al = pmu[PMU_ALPHA_S, u]
        a = pmu[PMU_A, u]
        b = pmu[PMU_B, u]
        l, A, dA = (l1, A1, dA1) if first else (l2, A2, dA2)
        lp, Ap, dAp = (l1p, A1p, dA1p) if first else (l2p, A2p, dA2p)
        ln, An, dAn = (l1n, A1n, dA1n) if first else (l2n, A2n, dA2n)
        r = motor_unit_update(l, A, dA, qc, x1o, x1do, K0, al, a, b, dt, -1.0, 0.0)
        Tp = motor_unit_update(lp, Ap, dAp, qc, x1o, x1do, K0, al, a, b, dt, r[4], r[5])[0]
        Tn = motor_unit_update(ln, An, dAn, qc, x1o, x1do, K0, al, a, b, dt, r[4], r[5])[0]
        if first:
            sTp1 += Tp
            sTn1 += Tn
        else:
            sTp2 += Tp
            sTn2 += Tn
    return sTp1, sTp2, sTn1, sTn2


@law
def plant_init(pj, pmu, pm, theta0, omega0, js, ms, mo, sens):
    """Fill a fresh plant state at ``theta0`` [rad], ``omega0`` [rad/s].

    Every unit starts at rest: Q_C = 0, x1 = l(theta0) (computed with exactly
    the per-step arithmetic, so x2 = 0 and no unit starts slack), C0 nominal,
    zeta_0 = 20 (seed-notes item 2), y = 0.
    """
    for k in range(NJS):
        js[k] = 0.0
    js[JS_THETA] = theta0
    js[JS_OMEGA] = omega0
    sphi, cphi, spsi, cpsi, l1m, l2m, dl1, dl2, dphi, dpsi, sth, cth = geometry(
        theta0, pj[PJ_L1], pj[PJ_L2], pj[PJ_L3], pj[PJ_RHO1], pj[PJ_RHO3])
    _store_geometry(js, sphi, cphi, spsi, cpsi, l1m, l2m, dl1, dl2, dphi, dpsi, sth, cth)
    l1 = l1m * M_TO_CM
    l2 = l2m * M_TO_CM
    for u in range(pmu.shape[1]):
        l = l1 if pmu[PMU_MUSCLE, u] == 0.0 else l2
        ms[MS_QC, u] = 0.0
        ms[MS_X1, u] = l
        ms[MS_X1DOT, u] = 0.0
        ms[MS_C0, u] = pmu[PMU_C0_NOM, u]
        ms[MS_Y, u] = 0.0
        ms[MS_ZETA, u] = 20.0
        ms[MS_TSEC, u] = 0.0
        ms[MS_DTSEC, u] = 0.0
        ms[MS_P_PREV, u] = 0.0
        ms[MS_REGION, u] = REGION_INACTIVE
    F1, dF1 = _muscle_force(pj, pm, 0, l1, 0.0, 0.0)
    F2, dF2 = _muscle_force(pj, pm, 1, l2, 0.0, 0.0)
    mo[0, MO_LENGTH] = l1m
    mo[1, MO_LENGTH] = l2m
    mo[0, MO_VELOCITY] = dl1 * omega0
    mo[1, MO_VELOCITY] = dl2 * omega0
    mo[0, MO_FORCE] = F1
    mo[1, MO_FORCE] = F2
    mo[0, MO_DFDL] = dF1
    mo[1, MO_DFDL] = dF2
    TL, Ts, Tz, To, dTs, dTz, dTo, fc = net_torque(pj, theta0, omega0, F1, F2, sphi, spsi, sth, 0.0)
    js[JS_TS] = Ts
    js[JS_CONTACT_F] = fc
    b1 = max(pm[0, PM_L0] - l1, 0.0) / M_TO_CM
    b2 = max(pm[1, PM_L0] - l2, 0.0) / M_TO_CM
    afferents(pj, pm, sens, theta0, omega0, l1m, l2m, dl1 * omega0, dl2 * omega0,
              F1, F2, b1, b2, Ts, fc)


@law
def plant_step(pj, pmu, pm, js, ms, mo, sens, pulses, ext_torque):
    """Advance one plant step of ``pj[PJ_DT]`` seconds, in place.

    ``js (NJS,)``, ``ms (NMS, n_mu)``, ``mo (2, NMO)``, ``sens (N_SENS,)`` are
    the state; ``pulses (n_mu,)`` uint8 is p(t) of (11): 1 if the unit's
    motoneuron fired at least once in [t - dt, t] (seed IV.C);
    ``ext_torque`` [N m, counterclockwise].  Allocates nothing.
    """
    dt = pj[PJ_DT]
    L1 = pj[PJ_L1]
    L2 = pj[PJ_L2]
    L3 = pj[PJ_L3]
    rho1 = pj[PJ_RHO1]
    rho3 = pj[PJ_RHO3]
    theta0 = js[JS_THETA]
    omega0 = js[JS_OMEGA]
    step = js[JS_STEP]
    decimate = (int(step) % 10) == 9  # (40b) runs on every 10th z_t
    fd = pj[PJ_DPRIME_FD] != 0.0

    # 1. geometry at theta_0 (kept from the last step): l(t - dt), seed (3), (47)
    sphi = js[JS_SPHI]
    cphi = js[JS_CPHI]
    spsi = js[JS_SPSI]
    cpsi = js[JS_CPSI]
    l1m = js[JS_L1]
    l2m = js[JS_L2]
    dl1 = js[JS_DL1]
    dl2 = js[JS_DL2]
    dphi = js[JS_DPHI]
    dpsi = js[JS_DPSI]
    sth = js[JS_STH]
    cth = js[JS_CTH]
    l1 = l1m * M_TO_CM
    l2 = l2m * M_TO_CM
    # finite-difference D' evaluates D at theta_0 +- h with every unit's branch held
    th_p = theta0
    th_n = theta0
    l1p = l1
    l2p = l2
    l1n = l1
    l2n = l2
    sphip = sphi
    spsip = spsi
    sphin = sphi
    spsin = spsi
    sthp = sth
    sthn = sth
    if fd:
        h = pj[PJ_FD_H]
        th_p = min(theta0 + h, PI)
        th_n = max(theta0 - h, 0.0)
        sphip, _, spsip, _, a1, a2, _, _, _, _, sthp, _ = geometry(th_p, L1, L2, L3, rho1, rho3)
        l1p = a1 * M_TO_CM
        l2p = a2 * M_TO_CM
        sphin, _, spsin, _, a1, a2, _, _, _, _, sthn, _ = geometry(th_n, L1, L2, L3, rho1, rho3)
        l1n = a1 * M_TO_CM
        l2n = a2 * M_TO_CM

    # 2. motor units; A(l/l0) (10b) is per muscle
    A1, dA1 = tension_length(l1, pm[0, PM_L0])
    A2, dA2 = tension_length(l2, pm[1, PM_L0])
    A1p, dA1p, A2p, dA2p, A1n, dA1n, A2n, dA2n = A1, dA1, A2, dA2, A1, dA1, A2, dA2
    if fd:
        A1p, dA1p = tension_length(l1p, pm[0, PM_L0])
        A2p, dA2p = tension_length(l2p, pm[1, PM_L0])
        A1n, dA1n = tension_length(l1n, pm[0, PM_L0])
        A2n, dA2n = tension_length(l2n, pm[1, PM_L0])
    sTp1 = 0.0
    sTp2 = 0.0
    sTn1 = 0.0
    sTn2 = 0.0
    if fd:
        sTp1, sTp2, sTn1, sTn2 = _fd_unit_sums(
            pmu, ms, pulses, decimate, dt, l1, A1, dA1, l2, A2, dA2,
            l1p, A1p, dA1p, l2p, A2p, dA2p, l1n, A1n, dA1n, l2n, A2n, dA2n)
    n_mu = pmu.shape[1]
    # Two passes over the units, each a loop LLVM vectorises across units: no
    # call survives inlining, the ms/pmu rows are contiguous, and plant.jit
    # raises LLVM's limit on the runtime aliasing checks such loops need.
    for u in range(n_mu):
        _store_drive(pmu, ms, u, pulses, decimate)
    for u in range(n_mu):
        _store_unit_update(pmu, ms, u, dt, l1, A1, dA1, l2, A2, dA2)
    # the per-muscle sums, in unit order (a separate loop: a floating-point sum
    # would stop the loop above from vectorising)
    sT1 = 0.0
    sT2 = 0.0
    sdT1 = 0.0
    sdT2 = 0.0
    bulge1 = 0.0
    bulge2 = 0.0
    n1 = 0
    n2 = 0
    for u in range(n_mu):
        bulge = max(pmu[PMU_L0, u] - ms[MS_X1, u], 0.0)
        if pmu[PMU_MUSCLE, u] == 0.0:
            sT1 += ms[MS_TSEC, u]  # seed (30)
            sdT1 += ms[MS_DTSEC, u]  # seed (48)
            bulge1 += bulge
            n1 += 1
        else:
            sT2 += ms[MS_TSEC, u]
            sdT2 += ms[MS_DTSEC, u]
            bulge2 += bulge
            n2 += 1

    # 3. muscle forces
    F1, dF1 = _muscle_force(pj, pm, 0, l1, sT1, sdT1)  # seed (41), (48)
    F2, dF2 = _muscle_force(pj, pm, 1, l2, sT2, sdT2)

    # 4. D and D'
    Ij = pj[PJ_IJ]
    TL, Ts, Tz, To, dTs, dTz, dTo, fc = net_torque(pj, theta0, omega0, F1, F2, sphi, spsi, sth, ext_torque)
    D = TL / Ij  # seed (42)
    if fd:
        F1p, _ = _muscle_force(pj, pm, 0, l1p, sTp1, 0.0)
        F2p, _ = _muscle_force(pj, pm, 1, l2p, sTp2, 0.0)
        F1n, _ = _muscle_force(pj, pm, 0, l1n, sTn1, 0.0)
        F2n, _ = _muscle_force(pj, pm, 1, l2n, sTn2, 0.0)
        TLp = net_torque(pj, th_p, omega0, F1p, F2p, sphip, spsip, sthp, ext_torque)[0]
        TLn = net_torque(pj, th_n, omega0, F1n, F2n, sphin, spsin, sthn, ext_torque)[0]
        Dp = (TLp - TLn) / ((th_p - th_n) * Ij)
    else:
        _, dTw = weight_torque(sth, cth, pj[PJ_MASS], pj[PJ_G], pj[PJ_LCOM])
        Dp = (dTw
              + L3 * F2 * cpsi * dpsi + L3 * spsi * dF2 * dl2
              - L1 * F1 * cphi * dphi - L1 * sphi * dF1 * dl1
              - dTs + dTz + dTo) / Ij  # seed (46)

    # 5. mechanical step
    s1, s2 = linear_step(omega0, D, Dp, dt)  # seed (45a)-(45c)
    theta = theta0 + s1  # seed: theta = theta_0 + s1
    omega = s2
    limit = 0.0
    if not (math.isfinite(theta) and math.isfinite(omega)):
        pass  # a blown-up step stays visible to the caller (never clamped into range)
    elif theta < 0.0:  # hard range limit (addition, seed-notes item 11)
        theta = 0.0
        if omega < 0.0:
            omega = 0.0
        limit = 1.0
    elif theta > PI:
        theta = PI
        if omega > 0.0:
            omega = 0.0
        limit = 1.0
    js[JS_THETA] = theta
    js[JS_OMEGA] = omega
    js[JS_STEP] = step + 1.0
    js[JS_LIMIT] = limit
    js[JS_DPRIME] = Dp
    js[JS_TORQUE_EXT] = ext_torque

    # 6. outputs and afferents at the new state
    g = geometry(theta, L1, L2, L3, rho1, rho3)
    _store_geometry(js, g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8], g[9], g[10], g[11])
    e1 = g[4]
    e2 = g[5]
    de1 = g[6]
    de2 = g[7]
    v1 = de1 * omega
    v2 = de2 * omega
    mo[0, MO_LENGTH] = e1
    mo[1, MO_LENGTH] = e2
    mo[0, MO_VELOCITY] = v1
    mo[1, MO_VELOCITY] = v2
    mo[0, MO_FORCE] = F1
    mo[1, MO_FORCE] = F2
    mo[0, MO_DFDL] = dF1
    mo[1, MO_DFDL] = dF2
    Ts_e, _ = joint_spring_torque(theta, omega, pj[PJ_KS], pj[PJ_BS], pj[PJ_CHI])
    _, _, fc_e = obstacle_torque(theta, omega, pj[PJ_OBS_ON], pj[PJ_OBS_ANGLE],
                                 pj[PJ_OBS_DIR], pj[PJ_OBS_K], pj[PJ_OBS_B], pj[PJ_OBS_ARM])
    js[JS_TS] = Ts_e
    js[JS_CONTACT_F] = fc_e
    b1 = bulge1 / (M_TO_CM * n1) if n1 > 0 else 0.0
    b2 = bulge2 / (M_TO_CM * n2) if n2 > 0 else 0.0
    afferents(pj, pm, sens, theta, omega, e1, e2, v1, v2, F1, F2, b1, b2, Ts_e, fc_e)
