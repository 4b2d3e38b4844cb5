"""Motor-unit Hill model and end-plate desensitization (seed sec. III and IV).

Seed: ``shared/seed/000_13617814f67c44b2.txt``.  Units are the seed's muscle
units: lengths [cm], velocities [cm/s], tensions [gf], stiffnesses [gf/cm],
times [s].  Every function is a scalar ``@njit`` law; ``plant.step`` composes
them.  Departures from the literal seed are numbered as in
``shared/docs/seed-notes.md`` and explained in ``docs/model.md``.
"""

import math

from plant.jit import inlined, law, law_inline
from plant.vecmath import exp_v

from plant.layout import (
    REGION_FAST,
    REGION_HILL,
    REGION_INACTIVE,
    REGION_SLACK,
    REGION_STRETCH,
)


@law
def unit_step(x):
    """u(x) of (2): 1 for x > 0, 0.5 at 0, 0 below."""
    if x > 0.0:
        return 1.0
    if x == 0.0:
        return 0.5
    return 0.0


@law
def force_length(lam):
    """Tension-length factor A(lam) (10b) and dA/dlam (54b), lam = l / l0.

    A is clamped at zero outside its positive range (seed-notes item 4); at the
    segment joints dA/dlam is the average of its neighbours, as (54b) prints.
    """
    if lam < 0.8:
        A = 4.0 * lam - 2.40  # seed (10b)
        dA = 4.0  # seed (54b)
    elif lam < 0.95:
        A = 4.0 / 3.0 * lam - 1.0 / 3.75  # seed (10b)
        dA = 4.0 / 3.0  # seed (54b): 0.8 l0 <= l < 0.95 l0
    elif lam <= 1.05:
        A = 1.0  # seed (10b)
        if lam == 0.95:
            dA = 2.0 / 3.0  # seed (54b) at l = 0.95 l0
        elif lam == 1.05:
            dA = -5.0 / 7.0  # seed (54b) at l = 1.05 l0
        else:
            dA = 0.0  # seed (54b)
    else:
        A = -10.0 / 7.0 * lam + 2.50  # seed (10b)
        dA = -10.0 / 7.0  # seed (54b)
    if A <= 0.0:
        return 0.0, 0.0  # seed-notes item 4: A >= 0
    return A, dA


@law
def tension_length(l, l0):
    """A(l/l0) (10b) and dA/dl (54b) [1/cm] for a muscle of length ``l`` [cm].

    A depends on the muscle only (seed-notes item 4: A(l(t - dt)/l0)), so the
    step computes it once per muscle, not once per unit.
    """
    A, dA_dlam = force_length(l / l0)  # seed (10b), (54b)
    return A, dA_dlam / l0


_SIXTH = 1.0 / 6.0
_THIRD = 1.0 / 3.0


@law_inline
def sec_stiffness(x2, K0, alpha_s):
    """SEC stiffness K_SEC(x2) (18a) and dK_SEC/dx2 [gf/cm^2], for x2 >= 0.

    ``K_SEC = K0 (e^{a x2} - 1)/(a x2)``, ``K_SEC = K0`` at x2 = 0 (seed IV.A).
    The derivative is (53)'s bracket ``K_0 = (K0 e^{a x2} - K_SEC)/x2``
    (seed-notes item 17), with its series near x2 = 0.  Branch-free (the exp
    is taken on both paths) so that the unit loop of ``plant_step`` vectorises;
    for x2 < 0 it returns some finite or non-finite number that callers
    discard.
    """
    ax = alpha_s * x2
    e = exp_v(ax)  # one exp serves both (the series covers small ax); exp_v: plant.vecmath
    r_ax = 1.0 / ax  # one division: 1/x2 = alpha_s / ax
    small = ax < 1e-4
    K = K0 * (1.0 + ax * (0.5 + ax * _SIXTH)) if small else K0 * (e - 1.0) * r_ax  # series of (18a); seed (18a)
    dK = K0 * alpha_s * (0.5 + ax * _THIRD) if small else (K0 * e - K) * alpha_s * r_ax  # series of (53)'s K_0; seed (53)
    return K, dK


@law
def pec_tension(l, l0, K_pec0, alpha):
    """Parallel elastic tension T_PEC (16) [gf] and dT_PEC/dl (49) [gf/cm]."""
    dlam = (l - l0) / l0
    if l > l0:
        em = math.expm1(alpha * dlam)  # e^{alpha dlam} - 1, one call for both
        T = K_pec0 * l0 / alpha * em  # seed (16) = (14)
        dT = K_pec0 * (1.0 + em)  # seed (49): K_PEC0 + K_PEC alpha dlam
        return T, dT
    if l == l0:
        return 0.0, 0.5 * K_pec0  # seed (49) at l = l0
    return 0.0, 0.0  # seed (14): u(l - l0) = 0


@law
def contractile_force(qc, decay, pulse, c0):
    """Contractile force Q_C after one step (38) [gf]; ``decay = e^{-dt/tau}``."""
    return qc * decay + pulse * c0 * (1.0 - decay)  # seed (38)


@law
def desens_first_block(y, p_prev, eps):
    """First desensitization block (39): returns ``(y_t, z_t)``.

    Resolved threshold ``z = 2 - eps - y`` (seed-notes item 1).
    """
    y_new = p_prev + 0.5 * y  # seed (39)
    z = 2.0 - eps - y_new  # seed (39), resolved (seed-notes item 1)
    return y_new, z


@law
def desens_second_block(zeta, h, c0_nom):
    """Decimated block (40a)/(40b), run every 10th step on every 10th z.

    Returns ``(zeta_j, C0)``; ``zeta_j = delta(h_j) + 0.95 zeta_{j-1}``
    (seed-notes item 2) and ``C0 = 0.05 zeta_j a / k_min`` with ``a / k_min`` the
    nominal C0 (24b).
    """
    delta = 1.0 if h > 0.0 else 0.0  # seed (40a)
    zeta_new = delta + 0.95 * zeta  # seed (40b), resolved (seed-notes item 2)
    return zeta_new, 0.05 * zeta_new * c0_nom  # seed (40b)


@law
def motor_unit_update(l, A, dA, qc, x1_old, x1dot_old, K0, alpha_s, a, b, dt,
                      force_region, force_cap):
    """One step of a motor unit's CE/damper/SEC at muscle length l = l(t - dt).

    Arguments: ``l`` [cm]; ``A``, ``dA`` = A(l/l0) and dA/dl [1/cm] from
    :func:`tension_length`; ``qc`` = Q_C(t) from (38) [gf]; ``x1_old`` [cm] and
    ``x1dot_old`` [cm/s] from the previous step; the unit's K_SEC0 ``K0``
    [gf/cm], ``alpha_s`` [1/cm], Hill ``a`` [gf] and ``b`` [cm/s]; ``dt`` [s].  ``force_region < 0`` selects the branch from the state as the
    seed does; otherwise the branch (``REGION_*``) and the cap flag
    ``force_cap`` of seed-notes item 14 are held (used by the finite-difference
    D', seed-notes item 18).

    Returns ``(T_SEC, dT_SEC/dl, x1, x1dot, region, capped)``: the SEC tension
    (37) [gf], its exact derivative with respect to l through the scheme
    (50)-(51), the new x1 [cm], the (32) velocity carried to the next step
    [cm/s], the branch taken, and 1.0 if x1dot was capped.
    """
    tc = qc * A  # seed (10a), A(l(t-dt)/l0): seed-notes item 4
    dtc = qc * dA
    held = force_region >= 0.0
    # Everything every branch needs, both exps included, is computed first and
    # on every path: plant_step's unit loop then has no call inside a branch
    # and LLVM vectorises it across units (docs/architecture.md).  The values
    # a branch does not use are discarded, non-finite or not.
    # Divisions are the slowest SIMD operation: the scheme as the seed writes
    # it has 18 a unit, here each quotient is a product with one of six
    # reciprocals (the same numbers to within an ulp or two; measured 6-7 %
    # faster).
    ba = b / a
    v = tc * ba  # seed (21)/(22): v = b / k, k = a / T_C
    x2_old = l - x1_old  # seed IV.A: x2 u(x2) = l - x1
    K, dK = sec_stiffness(x2_old, K0, alpha_s)  # seed (18a), (53)
    if held:
        capped = force_cap
    else:
        capped = 1.0 if x1dot_old > 0.1 * v else 0.0  # seed-notes item 14
    x1dot_b = 0.1 * v if capped > 0.0 else x1dot_old
    dx1dot_b = 0.1 * ba * dtc if capped > 0.0 else 0.0
    den = b - x1dot_b
    r_den = 1.0 / den
    r_tca = 1.0 / (tc + a)
    r_K = 1.0 / K
    B = (tc + a) * r_den  # seed (20): B = (T_C + a)/(b - x1dot)
    x1dot = (K * x2_old - tc) * den * r_tca  # seed (32): (K x2 - T_C) / B
    r_tau = K * den * r_tca  # 1 / tau_B, seed (33): tau_B = B / K
    E = exp_v(-dt * r_tau)  # seed (35)

    if (not held and tc <= 0.0) or (held and force_region == REGION_INACTIVE):
        # seed-notes item 8: T_C = 0 -> k infinite, v = 0, no force, x1 = l.
        return 0.0, 0.0, l, 0.0, REGION_INACTIVE, 0.0

    if (not held and x2_old < 0.0) or (held and force_region == REGION_SLACK):
        # seed-notes item 15: slack tendon, the unloaded CE shortens at v.
        return 0.0, 0.0, l - v * dt, -v, REGION_SLACK, 0.0

    if held:
        region = force_region
    elif x1dot <= -v:
        region = REGION_FAST  # seed (36a), condition x1dot <= -v: seed-notes item 3
    elif x1dot >= 0.1 * v:
        region = REGION_STRETCH  # seed (36b): x1dot > 0.1 v (29)
    else:
        region = REGION_HILL  # seed (29): -v <= x1dot < 0.1 v

    if region == REGION_FAST:
        return 0.0, 0.0, l, x1dot, region, capped  # seed (36a), (37): T_SEC = 0

    if region == REGION_STRETCH:
        # xi written without 1/T_C (seed-notes item 16)
        r_s = 1.0 / (a - 0.1 * tc)
        xi = 0.1 * (tc + a) * r_s  # seed (36b)/(29)
        dxi = 0.11 * a * r_s * r_s * dtc
        x1 = l - (1.0 + xi) * tc * r_K  # seed (36b)
        T = K * (l - x1)  # seed (37); equals (1 + xi) T_C
        dT = dxi * tc + (1.0 + xi) * dtc  # exact d/dl of (1 + xi) T_C
        return T, dT, x1, x1dot, region, capped

    # Hill region
    g = l - tc * r_K  # seed (35): l - (tau_B / B) Q_C A
    x1 = x1_old * E + g * (1.0 - E)  # seed (35)
    x2_new = l - x1
    # exact derivative of (35)-(37) with the state held (seed-notes item 17)
    dB = (dtc * den + (tc + a) * dx1dot_b) * r_den * r_den
    dtau = (dB * K - B * dK) * r_K * r_K
    dE = E * dt * r_tau * r_tau * dtau
    dg = 1.0 - (dtc * K - tc * dK) * r_K * r_K
    dx1 = x1_old * dE + dg * (1.0 - E) - g * dE
    if x2_new > 0.0:
        T = K * x2_new  # seed (37)
        dT = dK * x2_new + K * (1.0 - dx1)  # seed (50)-(51) form
    else:
        T = 0.0  # seed (37): u(l - x1)
        dT = 0.0
    return T, dT, x1, x1dot, region, capped


#: ``motor_unit_update`` inlined by numba into its caller: the build the step's
#: unit loop uses, so that loop has no call left and vectorises (plant.jit).
motor_unit_update_inline = inlined(motor_unit_update)
