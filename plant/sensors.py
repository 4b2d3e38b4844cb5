"""Afferent drives computed every step (seed VI, closing remarks).

Part II of the seed (the sensory neurons) was never written; the closing
remarks say what each afferent senses, and seed-notes "Afferents" fixes the
convention: rates are non-negative, a signed quantity needs a pair.  Every
drive is a rate [Hz], linear in its stimulus, clipped to ``[0, rate_max]``.
The gains are plant parameters (``docs/parameters.md``).
"""

from plant.jit import law

from plant.layout import (
    PJ_CHI, PJ_G_CUT, PJ_G_IA_L, PJ_G_IA_V, PJ_G_IB, PJ_G_II, PJ_G_III,
    PJ_G_JOINT, PJ_G_NOC_0, PJ_G_NOC_PI, PJ_RATE_MAX, PM_L0,
    S_CUT, S_IA1, S_IA2, S_IB1, S_IB2, S_II1, S_II2, S_III1, S_III2,
    S_JOINT_NEG, S_JOINT_POS, S_NOC_0, S_NOC_PI,
)


@law
def _rate(x, rmax):
    if x <= 0.0:
        return 0.0
    if x >= rmax:
        return rmax
    return x


@law
def afferents(pj, pm, sens, theta, omega, l1, l2, v1, v2, F1, F2,
              bulge1, bulge2, Ts, f_contact):
    """Fill ``sens`` ``(N_SENS,)`` [Hz] from the state at the end of a step.

    ``l1, l2`` muscle lengths [m]; ``v1, v2`` dl/dt [m/s] (lengthening > 0);
    ``F1, F2`` muscle forces [N]; ``bulge1, bulge2`` the mean over a muscle's
    units of (l0 - x1)+ [m]; ``Ts`` the joint-spring torque (1) [N m];
    ``f_contact`` the obstacle contact force [N].
    """
    rmax = pj[PJ_RATE_MAX]
    gv = pj[PJ_G_IA_V]
    gl = pj[PJ_G_IA_L]
    l01 = pm[0, PM_L0] * 0.01
    l02 = pm[1, PM_L0] * 0.01
    # Ia: velocity dl/dt with some admixture of stretch l - l0
    sens[S_IA1] = _rate(gv * v1 + gl * (l1 - l01), rmax)
    sens[S_IA2] = _rate(gv * v2 + gl * (l2 - l02), rmax)
    # Ib (Golgi tendon organs): muscle force
    sens[S_IB1] = _rate(pj[PJ_G_IB] * F1, rmax)
    sens[S_IB2] = _rate(pj[PJ_G_IB] * F2, rmax)
    # II: stretch only
    sens[S_II1] = _rate(pj[PJ_G_II] * (l1 - l01), rmax)
    sens[S_II2] = _rate(pj[PJ_G_II] * (l2 - l02), rmax)
    # III: bulging, the amount by which x1 < l0
    sens[S_III1] = _rate(pj[PJ_G_III] * bulge1, rmax)
    sens[S_III2] = _rate(pj[PJ_G_III] * bulge2, rmax)
    # joint receptors (types I and II): thetadot, as a pair
    sens[S_JOINT_POS] = _rate(pj[PJ_G_JOINT] * omega, rmax)
    sens[S_JOINT_NEG] = _rate(-pj[PJ_G_JOINT] * omega, rmax)
    # nociceptors: proportional to T_s of (1), and to (chi - theta) u(chi - theta)
    sens[S_NOC_PI] = _rate(pj[PJ_G_NOC_PI] * Ts, rmax)
    sens[S_NOC_0] = _rate(pj[PJ_G_NOC_0] * (pj[PJ_CHI] - theta), rmax)
    # cutaneous contact
    sens[S_CUT] = _rate(pj[PJ_G_CUT] * f_contact, rmax)
